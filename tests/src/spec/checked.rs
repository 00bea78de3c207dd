//! [`CheckedSpec`]: a run spec whose every value is within its flag's range, made once where the
//! spec enters: from `hil run`'s flags as clap parsed them, or, for a spec that came another way
//! (a file's keys, a test scenario's run, a spec built in code), by putting it through the same
//! parser once.

use std::ops::Deref;

use anyhow::{Result, bail};
use bridge_runtime::cli::bad_input;

use super::{Prepared, RunSpec};

/// A run spec checked as `hil run`'s flags are; [`CheckedSpec::prepare`] turns it into the
/// processes' arguments without checking it again.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedSpec(RunSpec);

/// A spec parsed from flags alone, for [`CheckedSpec::check`].
#[derive(clap::Parser)]
struct Flags {
    #[command(flatten)]
    spec: RunSpec,
}

impl CheckedSpec {
    /// The spec clap parsed from `hil run`'s flags: each value went through its flag's parser.
    pub fn parsed(spec: RunSpec) -> Self {
        Self(spec)
    }

    /// A spec that did not come from the flags, through the flags' own parser: every value
    /// checked against its flag's range, whichever front door built it (a file, an experiment).
    pub fn check(spec: &RunSpec) -> Result<Self> {
        let args = bridge_runtime::cli::to_args(spec)?;
        let parsed = <Flags as clap::Parser>::try_parse_from(std::iter::once("hil run".to_string()).chain(args))
            .map_err(|e| bad_input(anyhow::anyhow!("{}", bridge_runtime::cli::one_line(&e.render().to_string()))))?;
        measurable(&parsed.spec)?;
        Ok(Self(parsed.spec))
    }

    /// The spec.
    pub fn into_inner(self) -> RunSpec {
        self.0
    }

    /// Turns the spec into the processes' arguments: what the plant would refuse is refused
    /// here, by the same check, before anything starts (bad input, exit 2).
    pub fn prepare(&self) -> Result<Prepared> {
        measurable(&self.0)?;
        self.0.prepare_checked()
    }
}

impl Deref for CheckedSpec {
    type Target = RunSpec;

    fn deref(&self) -> &RunSpec {
        &self.0
    }
}

/// hil's measures are relative to the excitation (the plant alone may stand still).
fn measurable(spec: &RunSpec) -> Result<()> {
    let a = spec.excitation.amplitude_mm;
    if a <= 0.0 {
        bail!(bad_input(anyhow::anyhow!("--amplitude-mm must be positive for hil's measures, got {a}")));
    }
    Ok(())
}
