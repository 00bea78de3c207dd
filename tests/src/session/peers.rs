//! The run's start as hil watches it: a peer of the plant (the controller, a relay, viz) that
//! exits before a controller has answered the plant's handshake is the run's failure, named at
//! once in its own last words, and the plant is stopped. After that the run goes on (the plant
//! holds its safe torque; the summaries say what happened).

use std::path::PathBuf;
use std::process::ExitStatus;

use anyhow::anyhow;
use bridge_runtime::cli::bad_input;

use crate::launch::Proc;

/// The largest plant log read for [`plant::realtime::RUN_BEGAN`] (it is short before the run).
const MAX_START_LOG_BYTES: u64 = 1 << 20;

/// Whether the run began: the plant's log says a controller answered its handshake.
pub(super) struct Began {
    log: PathBuf,
    began: bool,
}

impl Began {
    /// Watches the plant's log `log`.
    pub fn new(log: PathBuf) -> Self {
        Self { log, began: false }
    }

    /// Whether the run has begun (the log read until it has).
    pub fn now(&mut self) -> bool {
        if !self.began {
            let text = bridge_runtime::files::read_capped(&self.log, MAX_START_LOG_BYTES);
            self.began = text.is_ok_and(|t| t.contains(plant::realtime::RUN_BEGAN));
        }
        self.began
    }
}

/// A peer (`who`: "the controller", "viz") that exited before the run began, as the run's
/// error, in its log's last line: bad
/// input when its command could not start at all (the shell's 126 and 127: not executable, not
/// found).
pub(super) fn gone_before_start(who: &str, p: &Proc, status: ExitStatus) -> anyhow::Error {
    let said = p.last_words().map_or_else(|| " (its log is empty)".to_string(), |l| format!(": {l}"));
    let how = status.code().map_or_else(|| format!("({status})"), |c| c.to_string());
    let e = anyhow!("{who} exited {how} before joining the run{said}");
    // 2: its arguments were refused (a controller's FMU, a bad flag): the user's input, as 126
    // and 127 (a command that cannot run) are.
    if matches!(status.code(), Some(2 | 126 | 127)) { bad_input(e) } else { e }
}

/// How a failed process is named with what it said last: `(status): last line; see LOG`.
pub(super) fn failed(p: &Proc, status: ExitStatus, log: &str) -> String {
    match p.last_words() {
        Some(l) => format!("({status}): {l}; see {log}"),
        None => format!("({status}); see {log}"),
    }
}
