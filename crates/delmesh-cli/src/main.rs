//! The `delmesh` command: a thin front end over the `delmesh` library.
//!
//! Every failure is one line on standard error naming the file and the problem, and a non-zero
//! exit status: 1 for bad input or a failed job, 2 for bad arguments (clap's own convention,
//! also for values out of range that the commands check themselves). Interrupted (Ctrl-C,
//! SIGTERM, SIGHUP), it removes the temporary files of outputs not yet in place, says so in
//! one line and exits with status 130.

mod commands;

use std::process::ExitCode;

use clap::error::ErrorKind;
use clap::Parser;
use delmesh::io::WriteError;
use delmesh::Error;

fn main() -> ExitCode {
    // Without a handler the signal ends the process mid-write and leaves the temporary file of
    // an output being staged next to it. If one cannot be set, the default behaviour stays.
    let handled = ctrlc::set_handler(|| {
        delmesh::io::remove_staged_temporaries();
        eprintln!("delmesh: interrupted; outputs not yet in place were not written");
        std::process::exit(130);
    });
    drop(handled);
    let cli = match commands::Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => return argument_error(err),
    };
    match commands::run(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("delmesh: {}", message(&err));
            // A message that starts with an option names an argument out of range: the same
            // status as the ones clap refuses.
            match &err {
                Error::Usage(m) if m.starts_with("--") => ExitCode::from(2),
                _ => ExitCode::FAILURE,
            }
        }
    }
}

/// Help and version requests as clap prints them; an argument error as one line (clap's
/// message without its usage block) and exit status 2.
fn argument_error(err: clap::Error) -> ExitCode {
    if matches!(
        err.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        err.exit();
    }
    let text = err.render().to_string();
    let problem: Vec<&str> = text
        .lines()
        .take_while(|line| !line.starts_with("Usage:"))
        .map(str::trim)
        .filter(|line| !line.is_empty())
        .collect();
    let problem = problem.join(" ");
    eprintln!(
        "delmesh: {} (--help lists the options)",
        problem.trim_start_matches("error: ")
    );
    ExitCode::from(2)
}

/// The error's line, in the command's terms where the library's are generic.
fn message(err: &Error) -> String {
    match err {
        Error::Write(WriteError::Exists { path }) => format!(
            "{}: refusing to overwrite an existing file (--force replaces it)",
            path.display()
        ),
        other => other.to_string(),
    }
}
