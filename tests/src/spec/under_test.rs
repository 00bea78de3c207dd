//! [`UnderTest`]: the controller a command tests when it is not ours in one of its modes, one
//! flag set beside every command that runs the loop (`hil run`, `test`, `experiment`, `stress`,
//! `chaos`, `margin`, `replay`) and a key set of a spec or scenario file's run.

use std::path::PathBuf;

use anyhow::Result;
use bridge_runtime::cli::bad_input;
use controller::cli::FmuOptions;
use serde::{Deserialize, Serialize};

use crate::session::ControllerSpec;

/// A user's controller: a program of theirs, or an FMU run inside our runner. Neither: ours.
///
/// The flags are global, so that a command with subcommands (`hil experiment`) takes them after
/// its subcommand too.
#[derive(Debug, Clone, Default, PartialEq, clap::Args, Serialize, Deserialize, schemars::JsonSchema)]
pub struct UnderTest {
    /// Test this controller instead of ours: a command line, run as `sh -c 'exec CMD'` with what
    /// it needs to join the run in its environment: `HIL_NAMESPACE`, `HIL_DOMAIN`, `HIL_WAIT`,
    /// `HIL_ON_PLANT_END` (`exit`; `wait` under `hil chaos`, which ends it with SIGTERM),
    /// `HIL_CONTROLLER_SUMMARY`, `HIL_OUT`, `HIL_RATE_HZ` and `HIL_EXCITATION_HZ`.
    #[arg(long, global = true, value_name = "CMD ARGS", conflicts_with = "controller_fmu")]
    #[serde(default)]
    pub controller_cmd: Option<String>,
    /// Test this co-simulation FMU (FMI 2.0 or 3.0) instead of ours, run inside our runner
    /// (`controller run --fmu`): the sample's fields are its inputs, its `torque_demand_nm`
    /// output the answer (`--fmu-map` where its ports are named otherwise).
    #[arg(long, global = true, value_name = "F.fmu")]
    #[serde(default)]
    pub controller_fmu: Option<PathBuf>,
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub fmu: FmuOptions,
}

impl UnderTest {
    /// A user's program.
    pub fn command(cmd: &str) -> Self {
        Self { controller_cmd: Some(cmd.to_string()), ..Self::default() }
    }

    /// The controller these flags name, `None` for ours; `cpu`: the CPU to pin an FMU's runner
    /// to (a program pins itself). Options of an FMU without one are bad input.
    pub fn controller(&self, cpu: Option<usize>) -> Result<Option<ControllerSpec>> {
        if self.controller_fmu.is_none() && self.fmu.is_given() {
            return Err(bad_input(anyhow::anyhow!("--fmu-map and --fmu-param need --controller-fmu")));
        }
        Ok(match (&self.controller_cmd, &self.controller_fmu) {
            (Some(cmd), _) => Some(ControllerSpec::Command(cmd.clone())),
            (None, Some(fmu)) => Some(ControllerSpec::Fmu { fmu: fmu.clone(), options: self.fmu.clone(), cpu }),
            (None, None) => None,
        })
    }

    /// The controller these flags name, or `ours` where they name none.
    pub fn or(&self, ours: ControllerSpec) -> Result<ControllerSpec> {
        Ok(self.controller(ours.cpu())?.unwrap_or(ours))
    }

    /// Whether these flags name no controller: ours in its mode is tested.
    pub fn is_ours(&self) -> bool {
        self.controller_cmd.is_none() && self.controller_fmu.is_none()
    }

    /// Whether the runner is ours (our law or an FMU in it): it writes our summary and refuses
    /// what ours refuses.
    pub fn our_runner(&self) -> bool {
        self.controller_cmd.is_none()
    }

    /// These flags over `base`: the controller they name, where they name one, replaces
    /// `base`'s.
    pub fn over(&self, base: &Self) -> Self {
        if self.is_ours() && !self.fmu.is_given() { base.clone() } else { self.clone() }
    }

    /// The method name of the controller's records: `controller-cmd`, `controller-fmu`, or
    /// `ours` (our controller's own name for what it does).
    pub fn method(&self, ours: &'static str) -> &'static str {
        match (&self.controller_cmd, &self.controller_fmu) {
            (Some(_), _) => "controller-cmd",
            (None, Some(_)) => "controller-fmu",
            (None, None) => ours,
        }
    }

    /// The controller in words, for a printout: `ours`, or the user's command or FMU.
    pub fn label(&self, ours: &str) -> String {
        match (&self.controller_cmd, &self.controller_fmu) {
            (Some(cmd), _) => format!("the controller under test `{cmd}`"),
            (None, Some(fmu)) => format!("the FMU under test {}", fmu.display()),
            (None, None) => ours.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        under_test: UnderTest,
    }

    fn parse(args: &[&str]) -> Result<UnderTest, clap::Error> {
        Flags::try_parse_from(std::iter::once("t").chain(args.iter().copied())).map(|f| f.under_test)
    }

    #[test]
    fn names_one_controller_or_none() -> Result<()> {
        let ours = ControllerSpec::ours(&controller::Mode::Passive { torque_nm: 1.0 });
        assert!(matches!(parse(&[])?.or(ours.clone())?, ControllerSpec::Ours { .. }));
        let fmu = parse(&["--controller-fmu", "c.fmu", "--fmu-param", "k=2", "--fmu-map", "m.toml"])?;
        match fmu.or(ours.clone())? {
            ControllerSpec::Fmu { fmu, options, .. } => {
                assert_eq!(fmu, PathBuf::from("c.fmu"));
                assert_eq!(options.fmu_param.len(), 1);
            }
            other => panic!("not the FMU: {other:?}"),
        }
        assert_eq!(fmu.method("adaptive"), "controller-fmu");
        assert!(parse(&["--controller-fmu", "c.fmu", "--controller-cmd", "x"]).is_err());
        let stray = parse(&["--fmu-param", "k=2"])?;
        assert!(stray.or(ours).is_err(), "an FMU's options without one");
        Ok(())
    }

    #[test]
    fn over_keeps_the_base_unless_one_is_named() -> Result<()> {
        let base = UnderTest::command("mine");
        assert_eq!(parse(&[])?.over(&base), base);
        let fmu = parse(&["--controller-fmu", "c.fmu"])?;
        assert_eq!(fmu.over(&base), fmu);
        Ok(())
    }
}
