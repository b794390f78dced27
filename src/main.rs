//! The `ccmt` binary: parses the command line and hands over to the library.

use clap::Parser;

fn main() {
    let cli = ccmt::cli::Cli::parse();
    ccmt::cli::catch_interrupts();
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = ccmt::cli::run(cli, &mut stdout) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
