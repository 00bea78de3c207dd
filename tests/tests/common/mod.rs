//! Helpers of the integration tests: the real binaries, unique namespaces, scratch folders.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used, clippy::panic)] // shared by several test crates

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::sync::OnceLock;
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

/// A turn of this test binary: the tests that take one run one at a time. Each loop spins on
/// both cores of a small machine, and a real-time run's verdict is timed: another loop, a pip
/// install or a compile beside it delays the kill it times, or starves a controller.
pub fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());
    TURN.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A namespace no other test uses.
pub fn namespace(test: &str) -> String {
    format!("t-{}-{}", std::process::id(), test)
}

/// A fresh scratch folder, removed when the test ends (pass or fail; `HIL_KEEP_SCRATCH=1` keeps
/// it).
pub fn scratch(test: &str) -> bridge_runtime::scratch::Scratch {
    bridge_runtime::scratch::Scratch::new(test).unwrap()
}

pub use hil::launch::Proc;

/// Starts a binary with its output into `log`.
pub fn spawn(name: &str, args: &[&str], log: &Path) -> Proc {
    Proc::spawn(name, &bin(name), args, log).unwrap()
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

/// Waits until `log` holds `needle` at byte `from` or later, at most `timeout`; returns where it
/// starts. Fails with the log after that.
pub fn wait_for_text(log: &Path, needle: &str, from: usize, timeout: Duration) -> usize {
    let start = Instant::now();
    loop {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        if let Some(i) = text.get(from..).and_then(|t| t.find(needle)) {
            return from + i;
        }
        assert!(start.elapsed() < timeout, "`{needle}` not in {} after {timeout:?}:\n{text}", log.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `hil ARGS`, its exit code and output (stdout, then stderr).
pub fn hil(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(bin("hil")).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.code().unwrap_or(-1), text)
}

/// `hil run --lockstep --duration-s SECONDS --viz none --out OUT` and `extra`: a short
/// lock-step run of ours in folder `out`, its exit code and output.
pub fn hil_lockstep(seconds: &str, out: &Path, extra: &[&str]) -> (i32, String) {
    let out = out.to_str().unwrap();
    hil(&[&["run", "--lockstep", "--duration-s", seconds, "--viz", "none", "--out", out][..], extra].concat())
}

/// Reads a JSON file.
pub fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// Checks a plant summary and a controller summary against each other with the bench's one
/// accounting check: every sample and every command accounted for.
pub fn assert_accounted(plant: &serde_json::Value, controller: &serde_json::Value) {
    let p: bridge::summary::PlantSummary = serde_json::from_value(plant.clone()).unwrap();
    let c: bridge::summary::ControllerSummary = serde_json::from_value(controller.clone()).unwrap();
    let broken: Vec<String> =
        bridge_runtime::accounting::Accounting::imbalances(&p, &c).iter().map(ToString::to_string).collect();
    assert!(broken.is_empty(), "{broken:?}\n{plant}\n{controller}");
}

/// The Python package installed the README's way (`pip install ./controller/python`, which
/// brings the official `iceoryx2` bindings from PyPI) into a venv made once under target/tmp,
/// and reinstalled whenever its sources differ from those last installed (a digest beside the
/// venv; several test binaries share it): from a copy under target/tmp, so that pip's `build/`
/// and `egg-info` folders are not written into the source tree. Its `pytest` extra comes with
/// it (the bench's plugin).
pub fn python() -> PathBuf {
    static PYTHON: OnceLock<PathBuf> = OnceLock::new();
    PYTHON
        .get_or_init(|| {
            let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("python-venv");
            let python = venv.join("bin").join("python");
            if !python.is_file() {
                let out = Command::new("python3").args(["-m", "venv"]).arg(&venv).output().expect("python3");
                assert!(out.status.success(), "python3 -m venv: {}", String::from_utf8_lossy(&out.stderr));
            }
            let copy = Path::new(env!("CARGO_TARGET_TMPDIR")).join("python-src");
            let _ = std::fs::remove_dir_all(&copy);
            copy_sources(&repo().join("controller/python"), &copy);
            let (digest, installed) = (tree_digest(&copy), venv.join("controller-python.sha256"));
            if std::fs::read_to_string(&installed).is_ok_and(|d| d == digest) {
                let _ = std::fs::remove_dir_all(&copy);
                return python;
            }
            let _ = std::fs::remove_file(&installed);
            // With its `pytest` extra (the bench's plugin); pytest itself is installed once.
            let out = Command::new(&python)
                .args(["-m", "pip", "install", "--quiet", "--force-reinstall", "--no-deps"])
                .arg(&copy)
                .output()
                .unwrap();
            assert!(out.status.success(), "pip install ./controller/python: {}", String::from_utf8_lossy(&out.stderr));
            let spec = format!("{}[pytest]", copy.display());
            let out = Command::new(&python).args(["-m", "pip", "install", "--quiet"]).arg(&spec).output().unwrap();
            assert!(out.status.success(), "pip install ./controller/python: {}", String::from_utf8_lossy(&out.stderr));
            // Installed: the copy is not needed any more (the venv is the one cache kept).
            let _ = std::fs::remove_dir_all(&copy);
            std::fs::write(&installed, digest).unwrap();
            python
        })
        .clone()
}

/// The test venv's Python with FMPy (PyPI `fmpy`), an independent FMI importer, installed once.
pub fn fmpy() -> PathBuf {
    static FMPY: OnceLock<PathBuf> = OnceLock::new();
    FMPY.get_or_init(|| {
        let python = python();
        let out = Command::new(&python).args(["-m", "pip", "install", "--quiet", "fmpy==0.3.32"]).output().unwrap();
        assert!(out.status.success(), "pip install fmpy: {}", String::from_utf8_lossy(&out.stderr));
        python
    })
    .clone()
}

/// Copies a source folder (without pip's and Python's own output) to `to`.
pub fn copy_sources(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name();
        let name_text = name.to_string_lossy();
        if name_text == "build" || name_text == "__pycache__" || name_text.ends_with(".egg-info") {
            continue;
        }
        if entry.file_type().unwrap().is_dir() {
            copy_sources(&entry.path(), &to.join(&name));
        } else {
            std::fs::copy(entry.path(), to.join(&name)).unwrap();
        }
    }
}

/// The SHA-256 of a folder's files, their paths relative to it and their contents, in order.
fn tree_digest(root: &Path) -> String {
    use sha2::{Digest, Sha256};
    fn walk(root: &Path, dir: &Path, hash: &mut Sha256) {
        let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                walk(root, &path, hash);
            } else {
                let name = path.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                let contents = std::fs::read(&path).unwrap();
                for part in [name.as_bytes(), &contents] {
                    hash.update((part.len() as u64).to_le_bytes());
                    hash.update(part);
                }
            }
        }
    }
    let mut hash = Sha256::new();
    walk(root, root, &mut hash);
    hash.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// The test as the controller of a lock-step plant, on `end` (opened before the plant starts):
/// answers each handshake, hands every other sample to `answer` and sends the commands it
/// returns, until the plant's end of run (or `timeout`, which fails).
pub fn serve_lockstep(
    end: &bridge::ControllerEnd,
    timeout: Duration,
    mut answer: impl FnMut(&bridge::sample::SensorSample) -> Vec<bridge::sample::Command>,
) {
    use bridge::sample::{Command, command_flags, sensor_flags};
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        while let Some(s) = end.receive_sample().unwrap() {
            if s.flags & sensor_flags::END_OF_RUN != 0 {
                return;
            }
            if s.flags & sensor_flags::HANDSHAKE != 0 {
                end.send(&Command { flags: command_flags::HANDSHAKE, ..Command::default() }).unwrap();
                continue;
            }
            for c in answer(&s) {
                end.send(&c).unwrap();
            }
        }
        std::hint::spin_loop();
    }
    panic!("the plant did not end its run within {timeout:?}");
}

/// `hil ARGS` run in folder `dir`, its exit code and output (stdout, then stderr).
pub fn hil_in(dir: &Path, args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(bin("hil")).args(args).current_dir(dir).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.code().unwrap_or(-1), text)
}

/// The pid of a running process of the workspace's binary `name` with `arg` among its arguments
/// (its namespace, say), found in /proc within `timeout`; fails after that.
pub fn pid_of(name: &str, arg: &str, timeout: Duration) -> i32 {
    let start = Instant::now();
    while start.elapsed() < timeout {
        for entry in std::fs::read_dir("/proc").unwrap().flatten() {
            let Ok(pid) = entry.file_name().to_string_lossy().parse::<i32>() else { continue };
            let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else { continue };
            let words: Vec<&[u8]> = cmdline.split(|b| *b == 0).collect();
            let program = words.first().map(|w| Path::new(std::ffi::OsStr::new(std::str::from_utf8(w).unwrap_or(""))));
            let ours = program.is_some_and(|p| p.file_name().is_some_and(|n| n == name));
            if ours && words.contains(&arg.as_bytes()) {
                return pid;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("no {name} with argument {arg} within {timeout:?}");
}

/// An iceoryx2 domain of a test's own, removed when the test ends (pass or fail), its processes
/// gone by then ([`bridge_runtime::machine::remove_domain`]).
pub struct TestDomain(pub String);

impl TestDomain {
    /// The domain `name` (letters, digits, `-`).
    pub fn new(name: &str) -> Self {
        Self(name.to_string())
    }
}

impl Drop for TestDomain {
    fn drop(&mut self) {
        if let Ok(domain) = bridge::service::Domain::new(&self.0) {
            let _ = bridge_runtime::machine::remove_domain(&domain);
        }
    }
}
