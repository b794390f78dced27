//! The `ccmt` binary: parses the command line and hands over to the library.

use clap::Parser;

fn main() {
    let cli = ccmt::cli::Cli::parse();
    ccmt::cli::catch_interrupts();
    if let Err(e) = ccmt::cli::run(cli) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
