//! `t2grid`: the command line. A thin layer over the library: parse flags, call the library,
//! report errors with their chain of causes.
//!
//! Exit codes: 0 success, 1 a run that started and then failed (diverged, tripped, lost its
//! link; what was recorded is written), 2 any other error (bad input ...), 130 stopped by
//! Ctrl-C or SIGTERM (what was recorded is written); the message names what was wrong.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = match cli::ros_args(std::env::args().collect()) {
        Ok(args) => args,
        Err(e) => {
            eprintln!("t2grid: error: {e:#}");
            return ExitCode::from(2);
        }
    };
    let args = cli::Cli::parse_from(args);
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(io) = e.downcast_ref::<std::io::Error>() {
                if io.kind() == std::io::ErrorKind::BrokenPipe {
                    return ExitCode::SUCCESS;
                }
            }
            eprintln!("t2grid: error: {e:#}");
            if e.chain().any(|c| c.is::<cli::Interrupted>()) {
                return ExitCode::from(130);
            }
            let run_failed = e.chain().any(|c| {
                c.is::<cli::RunFailed>() || c.downcast_ref::<t2grid::sim::SimError>().is_some_and(|s| !s.is_bad_input())
            });
            ExitCode::from(if run_failed { 1 } else { 2 })
        }
    }
}
