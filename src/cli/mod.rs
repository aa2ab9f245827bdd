//! Subcommands of `redres`. Each parses its arguments, calls the library, and prints text
//! or (with `--json`) JSON; failures are one line `error: …` and exit code 2.

mod args;
mod output;
mod view;

use args::{Cli, Command};
use clap::Parser;
use std::process::ExitCode;

/// A CLI failure: a library error or a usage error, printed as one line.
#[derive(Debug)]
pub enum CliError {
    /// An error from the library.
    Lib(redres::Error),
    /// Bad command-line usage.
    Usage(String),
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CliError::Lib(e) => write!(f, "{e}"),
            CliError::Usage(s) => write!(f, "{s}"),
        }
    }
}

impl From<redres::Error> for CliError {
    fn from(e: redres::Error) -> Self {
        CliError::Lib(e)
    }
}

impl From<redres::KinematicsError> for CliError {
    fn from(e: redres::KinematicsError) -> Self {
        CliError::Lib(e.into())
    }
}

/// Parse the command line and run the subcommand.
pub fn run() -> Result<ExitCode, CliError> {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return Ok(ExitCode::SUCCESS);
            }
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                // `redres` alone: the help, on stderr, and a usage-error exit code.
                eprint!("{}", e.render());
                return Ok(ExitCode::from(2));
            }
            return Err(CliError::Usage(args::one_line_clap_error(&e)));
        }
    };
    let out = match &cli.command {
        Command::Fk(a) => output::fk(a)?,
        Command::Ik(a) => {
            let (out, fail) = output::ik(a)?;
            print_out(&out)?;
            if let Some(e) = fail {
                return Err(e);
            }
            return Ok(ExitCode::SUCCESS);
        }
        Command::Singular(a) => output::singular(a)?,
        Command::Plan(a) => output::plan(a)?,
        Command::Urdf(a) => output::urdf(a)?,
        Command::ImportUrdf(a) => output::import_urdf(a)?,
        Command::Sweep(a) => output::sweep(a)?,
        Command::View(a) => view::run(a)?,
    };
    print_out(&out)?;
    Ok(ExitCode::SUCCESS)
}

/// Write the command's output and a newline to stdout. A reader that closed the pipe early
/// (`redres ik … | head -1`) is not an error: the output is simply cut there, as with any
/// Unix filter. Any other write failure is one error line (`println!` would panic).
fn print_out(out: &str) -> Result<(), CliError> {
    use std::io::Write as _;
    let mut stdout = std::io::stdout().lock();
    match writeln!(stdout, "{out}").and_then(|()| stdout.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(CliError::Lib(redres::Error::Io {
                path: "<stdout>".into(),
                source: e,
            }))
        }
        _ => Ok(()),
    }
}
