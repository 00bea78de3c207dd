//! `hil tune`'s flags: list, read or change the parameters of a running loop.

use bridge::Namespace;
use bridge_runtime::cli::{namespace, positive};

/// The longest `--timeout-s`, s.
const MAX_TIMEOUT_S: f64 = 3600.0;

/// `hil tune`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct TuneArgs {
    /// The loop's namespace (`hil run` prints it; its default is hil-<pid>).
    #[arg(long, global = true, env = bridge::env::NAMESPACE, default_value = bridge::service::DEFAULT_NAMESPACE, value_parser = namespace)]
    pub namespace: Namespace,
    /// How long to wait for the owners' replies, s (at most 3600: a change `--at-tick` far
    /// ahead is answered when its tick comes).
    #[arg(long, global = true, default_value_t = 2.0, value_parser = timeout_s)]
    pub timeout_s: f64,
    /// Print JSON instead of text: a list of parameters (`owner`, `name`, `value`, `unit`,
    /// `range`), or of changes (`owner`, `name`, `value`, `previous`, `tick`).
    #[arg(long, global = true)]
    pub json: bool,
    /// What to do.
    #[command(subcommand)]
    pub what: TuneCommand,
}

/// `hil tune list|get|set`.
#[derive(Debug, Clone, PartialEq, clap::Subcommand)]
pub enum TuneCommand {
    /// Every parameter of both ends (the controller's law, the plant's excitation): its unit,
    /// range and value.
    List,
    /// Parameters' values.
    Get {
        /// Their names.
        #[arg(required = true)]
        names: Vec<String>,
    },
    /// New values, each applied at the next tick boundary (or at `--at-tick`) and answered
    /// with the tick it took effect at. Any name unknown or value out of range: nothing changes.
    Set {
        /// `NAME=VALUE`, in the parameter's unit.
        #[arg(required = true, value_name = "NAME=VALUE", value_parser = assignment)]
        changes: Vec<(String, f64)>,
        /// Apply from this tick on (lock-step: a tuned run then repeats bit for bit).
        #[arg(long)]
        at_tick: Option<u64>,
    },
}

/// `NAME=VALUE`.
fn assignment(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s.split_once('=').ok_or_else(|| format!("`{s}` is not NAME=VALUE"))?;
    let v = bridge_runtime::cli::finite(value)?;
    if name.is_empty() || name.len() > bridge::params::NAME_LEN || !name.is_ascii() {
        return Err(format!("`{name}` is not a parameter name"));
    }
    Ok((name.to_string(), v))
}

/// A positive timeout of at most [`MAX_TIMEOUT_S`].
fn timeout_s(s: &str) -> Result<f64, String> {
    let v = positive(s)?;
    if v <= MAX_TIMEOUT_S { Ok(v) } else { Err(format!("must be at most {MAX_TIMEOUT_S} s")) }
}
