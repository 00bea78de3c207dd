//! Helpers of the integration tests: the real binaries, unique namespaces, scratch folders.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used, clippy::panic)] // shared by several test crates

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A built binary of the workspace (cargo builds them before running integration tests).
pub fn bin(name: &str) -> PathBuf {
    if name == "hil" {
        return PathBuf::from(env!("CARGO_BIN_EXE_hil"));
    }
    let hil = PathBuf::from(env!("CARGO_BIN_EXE_hil"));
    let path = hil.parent().unwrap().join(name);
    assert!(path.is_file(), "{} is not built (cargo test --workspace builds it)", path.display());
    path
}

/// A namespace no other test uses.
pub fn namespace(test: &str) -> String {
    format!("t-{}-{}", std::process::id(), test)
}

/// A fresh scratch folder.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hil-test-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A child process that is killed if the test ends first (a failed test leaves nothing spinning).
pub struct Proc(pub Child);

impl std::ops::Deref for Proc {
    type Target = Child;
    fn deref(&self) -> &Child {
        &self.0
    }
}

impl std::ops::DerefMut for Proc {
    fn deref_mut(&mut self) -> &mut Child {
        &mut self.0
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            self.0.kill().ok();
            self.0.wait().ok();
        }
    }
}

/// Starts a binary with its output into `log`.
pub fn spawn(name: &str, args: &[&str], log: &Path) -> Proc {
    let out = std::fs::File::create(log).unwrap();
    let err = out.try_clone().unwrap();
    Proc(Command::new(bin(name)).args(args).stdin(Stdio::null()).stdout(out).stderr(err).spawn().unwrap())
}

/// Waits for a child to exit, at most `timeout`; kills it after that and fails.
pub fn wait(child: &mut Child, timeout: Duration, log: &Path) -> i32 {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s.code().unwrap_or(-1);
        }
        if start.elapsed() > timeout {
            child.kill().ok();
            child.wait().ok();
            panic!("timed out; log:\n{}", std::fs::read_to_string(log).unwrap_or_default());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Sends a signal to a child.
pub fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) on our own child with a valid signal.
    unsafe { libc::kill(child.id() as i32, sig) };
}

/// Reads a JSON file.
pub fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// Checks a plant summary and a controller summary against each other: every sample and every
/// command accounted for.
pub fn assert_accounted(plant: &serde_json::Value, controller: &serde_json::Value) {
    let p = |k: &str| plant[k].as_u64().unwrap_or_else(|| panic!("plant.{k} in {plant}"));
    let c = |k: &str| controller[k].as_u64().unwrap_or_else(|| panic!("controller.{k} in {controller}"));
    assert_eq!(p("cycles"), p("on_time_commands") + p("deadline_misses"), "{plant}");
    assert_eq!(p("commands_received"), p("on_time_commands") + p("late_commands") + p("rejected_commands"), "{plant}");
    assert_eq!(
        p("samples_sent"),
        c("samples_received") + c("samples_lost") + c("samples_before_join"),
        "{plant}\n{controller}"
    );
    assert_eq!(c("commands_sent"), p("commands_received") + p("lost_commands"), "{plant}\n{controller}");
}
