//! The `doorsim` binary. Exit status: 0 ran, 2 bad input or usage, 1 any other error.

mod cli;

use clap::Parser as _;
use cli::{Cli, execute};

fn main() {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => {
            let code = if err.use_stderr() { 2 } else { 0 };
            // Printing clap's message can only fail if stderr is gone.
            let _ = err.print();
            std::process::exit(code);
        }
    };
    if let Err(err) = execute(cli) {
        eprintln!("error: {err}");
        std::process::exit(err.exit_code());
    }
}
