//! The `sinew` command line: parses the arguments, runs the subcommand, and on failure prints
//! `sinew COMMAND: CAUSE` on stderr and exits with the code of [`sinew_cli::CliError`]
//! (1: the run failed, 2: bad command line, 3: bad input file).

use std::process::ExitCode;

use clap::Parser;
use sinew_cli::commands::Cli;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command.run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sinew {}: {e}", cli.command.name());
            e.into()
        }
    }
}
