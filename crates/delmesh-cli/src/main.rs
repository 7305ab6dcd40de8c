//! The `delmesh` command: a thin front end over the `delmesh` library.
//!
//! Every failure is one line on standard error naming the file and the problem, and a non-zero
//! exit status: 1 for bad input or a failed job, 2 for bad arguments (clap's own convention).

mod commands;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = commands::Cli::parse();
    match commands::run(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("delmesh: {err}");
            ExitCode::FAILURE
        }
    }
}
