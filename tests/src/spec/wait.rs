//! `--wait` of a run: one wait mode for both processes, or `auto`, which chooses from the CPUs
//! the run may use and the processes that need one ([`choose`]).

use std::collections::BTreeSet;
use std::fmt;

use bridge::pacing::WaitMode;
use serde::{Deserialize, Serialize};

/// `--wait` of `hil run` and a scenario's `[run]`: a wait mode for both processes, or `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Wait {
    /// Spin where every process of the run (plant, controller, viz, relays) has a CPU of its
    /// own, block otherwise (but spin above 5 kHz where only viz lacks one); the choice is
    /// printed and is summary.json's `wait_choice`.
    #[default]
    Auto,
    /// Busy-poll: lowest latency, one core per process.
    Spin,
    /// Block on iceoryx2 events and absolute sleeps: no CPU, wake-up latency of the OS.
    Block,
    /// Sleep until shortly before the deadline, then spin.
    Hybrid,
}

impl From<WaitMode> for Wait {
    fn from(m: WaitMode) -> Self {
        match m {
            WaitMode::Spin => Self::Spin,
            WaitMode::Block => Self::Block,
            WaitMode::Hybrid => Self::Hybrid,
        }
    }
}

impl Wait {
    /// The mode asked for, none for `auto`.
    pub fn mode(self) -> Option<WaitMode> {
        match self {
            Self::Auto => None,
            Self::Spin => Some(WaitMode::Spin),
            Self::Block => Some(WaitMode::Block),
            Self::Hybrid => Some(WaitMode::Hybrid),
        }
    }
}

impl fmt::Display for Wait {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.mode() {
            Some(m) => m.fmt(f),
            None => f.write_str("auto"),
        }
    }
}

/// Below this tick rate, Hz, a run whose viz has no CPU of its own blocks; above it spin costs
/// less: block's wake-ups take more of the period than sharing the CPUs with viz does
/// (tests/MEASUREMENTS.md, "--wait auto").
pub const VIZ_BLOCK_MAX_RATE_HZ: f64 = 5_000.0;

/// What a process of the run is to the choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The plant or the controller: spins in `spin`.
    Loop,
    /// viz: works in bursts beside the loop.
    Viz,
    /// A relay: starved by spinning processes, it delays every sample it carries.
    Relay,
}

/// A process of the run that needs a CPU, and the CPU it is pinned to, if any.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Need {
    /// Its name (`plant`, `viz`, ...).
    pub name: &'static str,
    /// What it is.
    pub role: Role,
    /// `--plant-cpu` and the like.
    pub cpu: Option<usize>,
}

/// What `--wait auto` chose, and why (summary.json's `wait_choice`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct WaitChoice {
    /// The mode both processes ran in.
    pub chosen: WaitMode,
    /// The CPUs the run may use (hil's affinity, which its processes inherit).
    pub cpus: Vec<usize>,
    /// The processes that need a CPU: the plant and the controller (which spin in `spin`), and
    /// viz and the relays when the run has them.
    pub processes: Vec<String>,
    /// Why, in a line.
    pub reason: String,
}

/// Whether `needs` each have a CPU of their own among `cpus` (a pinned one takes its CPU, the
/// others share what is left), or why not.
fn own_cpus(cpus: &[usize], needs: &[&Need]) -> Result<(), String> {
    let mut taken = BTreeSet::new();
    for n in needs {
        let Some(c) = n.cpu else { continue };
        if !cpus.contains(&c) {
            return Err(format!("{} is pinned to CPU {c}, which the run may not use", n.name));
        }
        if !taken.insert(c) {
            return Err(format!("{} is pinned to CPU {c}, which another process of the run takes", n.name));
        }
    }
    let unpinned = needs.iter().filter(|n| n.cpu.is_none()).count();
    if unpinned > cpus.len().saturating_sub(taken.len()) {
        let names: Vec<&str> = needs.iter().map(|n| n.name).collect();
        return Err(format!("{} need {} CPUs; the run may use {}", list(&names), needs.len(), cpus.len()));
    }
    Ok(())
}

/// `auto`'s choice for `needs` on `cpus` at `rate_hz`: spin where each process has a CPU of its
/// own. Block where the plant and the controller would share one (two spinners take turns at
/// the scheduler's pace, every tick), or a relay has none (a starved relay delays every
/// sample); where only viz has none, block up to [`VIZ_BLOCK_MAX_RATE_HZ`], spin above it.
pub fn choose(cpus: &[usize], needs: &[Need], rate_hz: f64) -> WaitChoice {
    let names: Vec<&str> = needs.iter().map(|n| n.name).collect();
    let all: Vec<&Need> = needs.iter().collect();
    let looped: Vec<&Need> = needs.iter().filter(|n| n.role == Role::Loop).collect();
    let relayed = needs.iter().any(|n| n.role == Role::Relay);
    let (chosen, reason) = match (own_cpus(cpus, &all), own_cpus(cpus, &looped)) {
        (Ok(()), _) => {
            (WaitMode::Spin, format!("{} have a CPU each ({} of {})", list(&names), needs.len(), cpus.len()))
        }
        (Err(why), Err(_)) => (WaitMode::Block, why),
        (Err(why), Ok(())) if relayed || rate_hz <= VIZ_BLOCK_MAX_RATE_HZ => (WaitMode::Block, why),
        (Err(why), Ok(())) => (
            WaitMode::Spin,
            format!("{why}, but above {VIZ_BLOCK_MAX_RATE_HZ} Hz block's wake-ups cost more than sharing with viz"),
        ),
    };
    WaitChoice { chosen, cpus: cpus.to_vec(), processes: names.iter().map(|s| s.to_string()).collect(), reason }
}

/// `a, b and c`.
fn list(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => one.to_string(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn need(name: &'static str, cpu: Option<usize>) -> Need {
        let role = match name {
            "viz" => Role::Viz,
            "relay" => Role::Relay,
            _ => Role::Loop,
        };
        Need { name, role, cpu }
    }

    #[test]
    fn auto_spins_only_where_each_process_has_a_cpu_of_its_own() {
        let (plant, controller, viz) = (need("plant", None), need("controller", None), need("viz", None));
        let two = choose(&[0, 1], &[plant, controller], 10_000.0);
        assert_eq!(
            (two.chosen, two.reason.as_str()),
            (WaitMode::Spin, "plant and controller have a CPU each (2 of 2)")
        );
        let one = choose(&[0], &[plant, controller], 100_000.0);
        assert_eq!(one.chosen, WaitMode::Block, "{one:?}");
        assert_eq!(one.reason, "plant and controller need 2 CPUs; the run may use 1");
        // viz without a CPU of its own: block at 5 kHz and below, spin above.
        assert_eq!(choose(&[0, 1], &[plant, controller, viz], 5_000.0).chosen, WaitMode::Block);
        let fast = choose(&[0, 1], &[plant, controller, viz], 10_000.0);
        assert_eq!(fast.chosen, WaitMode::Spin, "{fast:?}");
        assert!(fast.reason.starts_with("plant, controller and viz need 3 CPUs; the run may use 2, but"), "{fast:?}");
        assert_eq!(choose(&[0, 1, 2], &[plant, controller, viz], 1_000.0).chosen, WaitMode::Spin);
        // A relay without a CPU blocks at any rate.
        let relays = [plant, controller, need("relay", None), need("relay", None)];
        assert_eq!(choose(&[0, 1, 2], &relays, 10_000.0).chosen, WaitMode::Block);
        // Pinned: a CPU taken twice, or one outside the run's, is a clash.
        let same = choose(&[0, 1, 2], &[need("plant", Some(1)), need("controller", Some(1))], 1_000.0);
        assert_eq!(same.chosen, WaitMode::Block, "{same:?}");
        assert!(same.reason.contains("controller is pinned to CPU 1"), "{}", same.reason);
        assert_eq!(choose(&[0, 1], &[need("plant", Some(5)), controller], 1_000.0).chosen, WaitMode::Block);
        // One pinned, two others on the one CPU left: they would share it.
        assert_eq!(choose(&[0, 1], &[need("plant", Some(0)), controller, viz], 1_000.0).chosen, WaitMode::Block);
        assert_eq!(choose(&[0, 1, 2], &[need("plant", Some(0)), controller, viz], 1_000.0).chosen, WaitMode::Spin);
    }

    #[test]
    fn a_mode_asked_for_is_that_mode_and_auto_is_none() {
        assert_eq!(Wait::Auto.mode(), None);
        for m in [WaitMode::Spin, WaitMode::Block, WaitMode::Hybrid] {
            assert_eq!(Wait::from(m).mode(), Some(m));
            assert_eq!(Wait::from(m).to_string(), m.to_string());
        }
    }
}
