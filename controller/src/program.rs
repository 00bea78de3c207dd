//! A whole controller program around a control law: the runner's flags parsed ([`cli::RunnerArgs`],
//! also from the environment `hil --controller-cmd` sets), the law run behind the bridge until a
//! signal or the plant's end of run, the summary written. [`serve`] is a Rust program's `main`;
//! [`serve_args`] the same for a caller with its own arguments (the C ABI) that wants the exit
//! status back instead of an exit.

use std::ffi::OsString;
use std::process::ExitCode;

use clap::Parser;
use clap::error::ErrorKind;

use crate::cli;
use crate::law::ControlLaw;

#[derive(clap::Parser)]
#[command(about = "A controller under test behind the Resonant EHA HIL bridge")]
struct Cli {
    #[command(flatten)]
    runner: cli::RunnerArgs,
}

/// How a controller program ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Served {
    /// Its exit status: 0 clean (or help printed), 1 a failed run, 2 bad flags or files.
    pub status: u8,
    /// Why it failed, on one line (already printed on stderr).
    pub error: Option<String>,
}

/// Runs `law` as the program `bin` with the command line `args` (the program's name first, as
/// `std::env::args_os` gives it). Help and version print on stdout; an error prints on stderr as
/// `bin: error: ...` and comes back in [`Served::error`].
pub fn serve_args(bin: &str, args: Vec<OsString>, law: impl ControlLaw) -> Served {
    let failed = |status: u8, message: String| {
        eprintln!("{bin}: error: {message}");
        Served { status, error: Some(message) }
    };
    match Cli::try_parse_from(args) {
        Ok(cli) => match cli.runner.run(bin, law) {
            Ok(()) => Served { status: 0, error: None },
            Err(e) => failed(bridge_runtime::cli::status(&e), format!("{e:#}")),
        },
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            let _ = e.print();
            Served { status: 0, error: None }
        }
        Err(e) => failed(2, bridge_runtime::cli::one_line(&e.render().to_string())),
    }
}

/// A Rust controller's `main`: `fn main() -> ExitCode { serve("name", law) }`, the runner's flags
/// from the process's command line and environment.
pub fn serve(bin: &str, law: impl ControlLaw) -> ExitCode {
    ExitCode::from(serve_args(bin, std::env::args_os().collect(), law).status)
}
