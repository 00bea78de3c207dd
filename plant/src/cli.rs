//! The plant's command-line pieces that `hil` shares: the fault flags of `plant run` and `hil run`.

use std::path::PathBuf;

use bridge::cli::{fraction_or_zero, non_negative};

use crate::faults::{CommandFaults, FaultError, Scenario};

/// A fault scenario file, and the common cases as flags: each flag sets its key of the scenario
/// (of an empty one without `--faults`).
#[derive(Debug, Clone, Default, PartialEq, clap::Args)]
pub struct FaultArgs {
    /// Inject the faults of this scenario file (TOML; README, "Injected faults"): delays, jitter
    /// and drops of the commands, faulty sensors, stalls of the controller's input.
    #[arg(long)]
    pub faults: Option<PathBuf>,
    /// Add this delay to every command, ms (the scenario's `command.delay_ms`).
    #[arg(long, value_parser = non_negative)]
    pub fault_delay_ms: Option<f64>,
    /// Jitter on top of it, uniform in [0, MS] (`command.jitter_ms`).
    #[arg(long, value_parser = non_negative)]
    pub fault_jitter_ms: Option<f64>,
    /// Drop each command with this probability (`command.drop`).
    #[arg(long, value_parser = fraction_or_zero)]
    pub fault_drop: Option<f64>,
    /// Gaussian noise on the load cell, its standard deviation, N
    /// (`sensors.load_cell_force_n.noise`).
    #[arg(long, value_parser = non_negative)]
    pub fault_load_cell_noise_n: Option<f64>,
    /// Seed of the faults' draws (`seed`).
    #[arg(long)]
    pub fault_seed: Option<u64>,
}

impl FaultArgs {
    /// The scenario and where it came from; `None` when no fault was asked for.
    pub fn scenario(&self) -> Result<Option<(Scenario, String)>, FaultError> {
        let flagged = self.fault_delay_ms.is_some()
            || self.fault_jitter_ms.is_some()
            || self.fault_drop.is_some()
            || self.fault_load_cell_noise_n.is_some()
            || self.fault_seed.is_some();
        let (mut s, mut origin) = match &self.faults {
            Some(path) => (Scenario::load(path)?, path.display().to_string()),
            None if flagged => (Scenario::default(), String::new()),
            None => return Ok(None),
        };
        if self.fault_delay_ms.is_some() || self.fault_jitter_ms.is_some() || self.fault_drop.is_some() {
            let c = s.command.get_or_insert_with(CommandFaults::default);
            if let Some(d) = self.fault_delay_ms {
                (c.delay_ms, c.delay_ticks) = (d, None);
            }
            if let Some(j) = self.fault_jitter_ms {
                (c.jitter_ms, c.jitter_hgrm) = (j, None);
                c.jitter_table.clear();
            }
            c.drop = self.fault_drop.unwrap_or(c.drop);
        }
        if let Some(n) = self.fault_load_cell_noise_n {
            s.sensors.entry("load_cell_force_n".to_string()).or_default().noise = n;
        }
        s.seed = self.fault_seed.unwrap_or(s.seed);
        s.validate()?;
        if flagged {
            origin = if origin.is_empty() { "flags".into() } else { format!("{origin} and flags") };
        }
        Ok(Some((s, origin)))
    }

    /// The flags that give these values to `plant run`.
    pub fn to_args(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(p) = &self.faults {
            v.extend(["--faults".to_string(), p.display().to_string()]);
        }
        for (flag, value) in [
            ("--fault-delay-ms", self.fault_delay_ms),
            ("--fault-jitter-ms", self.fault_jitter_ms),
            ("--fault-drop", self.fault_drop),
            ("--fault-load-cell-noise-n", self.fault_load_cell_noise_n),
        ] {
            if let Some(x) = value {
                v.extend([flag.to_string(), x.to_string()]);
            }
        }
        if let Some(seed) = self.fault_seed {
            v.extend(["--fault-seed".to_string(), seed.to_string()]);
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        faults: FaultArgs,
    }

    #[test]
    fn flags_set_their_keys_and_round_trip_as_arguments() {
        let parse =
            |args: &[String]| Cli::try_parse_from(std::iter::once("plant".to_string()).chain(args.iter().cloned()));
        let a = parse(&["--fault-delay-ms", "4.5", "--fault-drop", "0.01", "--fault-seed", "7"].map(String::from))
            .unwrap()
            .faults;
        let (s, origin) = a.scenario().unwrap().unwrap();
        let c = s.command.as_ref().unwrap();
        assert_eq!((c.delay_ms, c.drop, s.seed, origin.as_str()), (4.5, 0.01, 7, "flags"));
        assert_eq!(parse(&a.to_args()).unwrap().faults, a);
        assert_eq!(FaultArgs::default().scenario().unwrap(), None);
        assert!(parse(&["--fault-drop".to_string(), "1.5".to_string()]).is_err());
    }
}
