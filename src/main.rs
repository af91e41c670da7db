//! `t2grid`: the command line. A thin layer over the library: parse flags, call the library,
//! report errors with their chain of causes.
//!
//! Exit codes: 0 success, 2 error (bad input, failed run); the message names what was wrong.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(io) = e.downcast_ref::<std::io::Error>() {
                if io.kind() == std::io::ErrorKind::BrokenPipe {
                    return ExitCode::SUCCESS;
                }
            }
            eprintln!("t2grid: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
