//! The `HIL_*` environment contract in one place: every variable a process of the bench reads,
//! and the one function that writes them. The binaries read them through their clap flags
//! (`env = ...`, so a flag given wins); `hil` hands them to a controller it starts by command
//! (`--controller-cmd`, [`ForController`]); the Python package reads the same names. The
//! list in controller/README.md is [`ALL`].

use std::path::Path;

use crate::pacing::WaitMode;
use crate::service::{Domain, Namespace};

/// The namespace of the run's services (`--namespace`).
pub const NAMESPACE: &str = "HIL_NAMESPACE";
/// The iceoryx2 domain (`--domain`); empty: iceoryx2's default.
pub const DOMAIN: &str = "HIL_DOMAIN";
/// The wait mode (`--wait`): spin, block or hybrid.
pub const WAIT: &str = "HIL_WAIT";
/// What a controller does at the plant's end-of-run marker (`--on-plant-end`): exit or wait.
pub const ON_PLANT_END: &str = "HIL_ON_PLANT_END";
/// Where a controller writes its summary JSON (`--summary` of the runner).
pub const CONTROLLER_SUMMARY: &str = "HIL_CONTROLLER_SUMMARY";
/// The run folder, for a controller's histograms (`--out` of the runner).
pub const OUT: &str = "HIL_OUT";
/// The run's tick rate, Hz (information for a controller started by command).
pub const RATE_HZ: &str = "HIL_RATE_HZ";
/// The run's excitation frequency, Hz (the first of a frequency step), for the same.
pub const EXCITATION_HZ: &str = "HIL_EXCITATION_HZ";

/// The folder of the bench's binaries (`hil`, `plant`, `controller`, `viz`), for a program
/// that drives the bench without being one of them: the `hil` library in a user's `cargo test`,
/// the Python bench (`resonant_eha.bench`). Not handed to controllers.
pub const BIN_DIR: &str = "HIL_BIN_DIR";

/// Keep the tests' scratch folders (`1`) instead of removing them when each test ends
/// ([`crate::scratch`]), for a look at a failed test's files. Not handed to controllers.
pub const KEEP_SCRATCH: &str = "HIL_KEEP_SCRATCH";

/// Every variable a controller is handed, with what it holds, in the order controller/README.md
/// lists them.
pub const ALL: [(&str, &str); 8] = [
    (NAMESPACE, "the run's services"),
    (DOMAIN, "its domain"),
    (WAIT, "the wait mode"),
    (ON_PLANT_END, "stop (exit) or wait after the plant's end-of-run marker"),
    (CONTROLLER_SUMMARY, "where to write the controller's summary JSON"),
    (OUT, "the run folder"),
    (RATE_HZ, "the tick rate, Hz"),
    (EXCITATION_HZ, "the excitation frequency, Hz"),
];

/// What a controller started by command is handed: everything it needs to join a run.
#[derive(Debug, Clone)]
pub struct ForController<'a> {
    /// The run's namespace.
    pub namespace: &'a Namespace,
    /// The controller's domain.
    pub domain: &'a Domain,
    /// The wait mode.
    pub wait: WaitMode,
    /// `exit` or `wait`.
    pub on_plant_end: &'a str,
    /// Where its summary goes.
    pub summary: &'a Path,
    /// The run folder.
    pub out: &'a Path,
    /// The tick rate, Hz.
    pub rate_hz: f64,
    /// The excitation frequency, Hz.
    pub excitation_hz: f64,
}

impl ForController<'_> {
    /// The variables, every one of [`ALL`].
    pub fn vars(&self) -> [(&'static str, String); 8] {
        [
            (NAMESPACE, self.namespace.to_string()),
            (DOMAIN, self.domain.as_str().to_string()),
            (WAIT, self.wait.to_string()),
            (ON_PLANT_END, self.on_plant_end.to_string()),
            (CONTROLLER_SUMMARY, self.summary.display().to_string()),
            (OUT, self.out.display().to_string()),
            (RATE_HZ, self.rate_hz.to_string()),
            (EXCITATION_HZ, self.excitation_hz.to_string()),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_controller_is_handed_every_variable_once() {
        let (ns, domain) = (Namespace::new("n").unwrap(), Domain::new("d").unwrap());
        let e = ForController {
            namespace: &ns,
            domain: &domain,
            wait: WaitMode::Block,
            on_plant_end: "exit",
            summary: Path::new("s.json"),
            out: Path::new("o"),
            rate_hz: 1000.0,
            excitation_hz: 20.0,
        };
        let names: Vec<&str> = e.vars().iter().map(|(n, _)| *n).collect();
        assert_eq!(names, ALL.map(|(n, _)| n));
        assert!(e.vars().contains(&(WAIT, "block".to_string())));
    }
}
