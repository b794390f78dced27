//! The `ccmt` binary: parses the command line and hands over to the explorer or to a headless
//! command.

use clap::Parser;

use ccmt::cli::{Cli, Command};
use ccmt::exit::ExitError;

fn main() {
    let cli = Cli::parse();
    ccmt::interrupt::catch_interrupts();
    if let Err(e) = dispatch(cli) {
        if matches!(e, ExitError::Interrupted) {
            ccmt::interrupt::end_interrupted();
        }
        eprintln!("error: {}", ccmt::printable::printable(&e.to_string()));
        std::process::exit(e.exit_code());
    }
}

fn dispatch(cli: Cli) -> Result<(), ExitError> {
    let globals = cli.globals()?;
    match cli.command {
        None => ccmt::tui::run(None, None, globals.cache),
        Some(Command::Tui { scenario, keymap }) => {
            // The explorer's jobs run on their own threads and use the global pool, so the
            // thread count is set there.
            if let Some(n) = cli.threads {
                let _ = rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build_global();
            }
            ccmt::tui::run(scenario.as_deref(), keymap.as_deref(), globals.cache)
        }
        Some(Command::Headless(command)) => ccmt::cli::run(command, &globals, cli.threads),
    }
}
