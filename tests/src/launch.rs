//! Starting the plant and controller binaries as OS processes and collecting them.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

/// The folder that holds the workspace's binaries: `HIL_BIN_DIR` when set (the `hil` library in
/// another crate's tests), else the one `hil` itself runs from.
pub fn binary(name: &str) -> Result<PathBuf> {
    if let Some(dir) = std::env::var_os(bridge::env::BIN_DIR) {
        let path = Path::new(&dir).join(name);
        if path.is_file() {
            return Ok(path);
        }
        bail!("the `{name}` binary is not in {}={}", bridge::env::BIN_DIR, path.display());
    }
    let exe = std::env::current_exe().context("locating the hil executable")?;
    let dir = exe.parent().context("the hil executable has no folder")?;
    // `cargo test` runs test executables from target/<profile>/deps.
    for candidate in [dir.join(name), dir.join("..").join(name)] {
        if candidate.is_file() {
            return Ok(candidate);
        }
    }
    bail!(
        "the `{name}` binary is not next to hil in {} (build all binaries: cargo build --release --bins)",
        dir.display()
    )
}

/// How much of a log's end [`Proc::last_words`] reads, bytes.
const LAST_WORDS_BYTES: u64 = 4096;

/// A child process that is stopped when dropped (nothing is left spinning, not even by a failed
/// test).
pub struct Proc {
    /// What it is, for messages.
    pub name: String,
    /// The process.
    pub child: Child,
    /// Where its output goes, when it was started here.
    log: Option<PathBuf>,
}

impl std::ops::Deref for Proc {
    type Target = Child;
    fn deref(&self) -> &Child {
        &self.child
    }
}

impl std::ops::DerefMut for Proc {
    fn deref_mut(&mut self) -> &mut Child {
        &mut self.child
    }
}

impl Proc {
    /// A child started elsewhere.
    pub fn from_child(name: &str, child: Child) -> Self {
        Self { name: name.to_string(), child, log: None }
    }

    /// Starts `program args`, its output written to `log`.
    pub fn spawn(name: &str, program: &Path, args: &[impl AsRef<std::ffi::OsStr>], log: &Path) -> Result<Self> {
        Self::spawn_env(name, program, args, &[], log)
    }

    /// Starts `program args` with `env` added to its environment, its output written to `log`.
    pub fn spawn_env(
        name: &str,
        program: &Path,
        args: &[impl AsRef<std::ffi::OsStr>],
        env: &[(&str, String)],
        log: &Path,
    ) -> Result<Self> {
        let mut command = Command::new(program);
        command.args(args).envs(env.iter().map(|(k, v)| (k, v)));
        Self::start(name, command, log).with_context(|| format!("starting {}", program.display()))
    }

    /// Starts a command line of the user's as `sh -c 'exec CMD'` (so that signals reach the
    /// program itself), with `env` added to its environment and its output written to `log`.
    pub fn spawn_shell(name: &str, cmd: &str, env: &[(&str, String)], log: &Path) -> Result<Self> {
        let mut command = Command::new("sh");
        command.arg("-c").arg(format!("exec {cmd}")).envs(env.iter().map(|(k, v)| (k, v)));
        Self::start(name, command, log).with_context(|| format!("starting `{cmd}`"))
    }

    /// Every child lives in hil's domain unless its environment names another.
    fn start(name: &str, mut command: Command, log: &Path) -> Result<Self> {
        use std::os::unix::process::CommandExt as _;
        let domain_env = std::ffi::OsStr::new(bridge::env::DOMAIN);
        if !command.get_envs().any(|(k, _)| k == domain_env) {
            command.env(domain_env, bridge::service::domain().as_str());
        }
        let out = std::fs::File::create(log).with_context(|| format!("creating {}", log.display()))?;
        let err = out.try_clone().context("duplicating the log file")?;
        // SAFETY: runs in the child between fork and exec; prctl(PR_SET_PDEATHSIG) is a plain
        // system call (async-signal-safe), touching no memory of the parent.
        unsafe {
            command.pre_exec(|| {
                // If hil dies (kill -9 included), the kernel stops its children: none is left spinning.
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM as libc::c_ulong, 0, 0, 0) == 0 {
                    Ok(())
                } else {
                    Err(std::io::Error::last_os_error())
                }
            });
        }
        let child = command.stdin(Stdio::null()).stdout(out).stderr(err).spawn()?;
        Ok(Self { name: name.to_string(), child, log: Some(log.to_path_buf()) })
    }

    /// The last line of its log (what a process that failed says last), if it wrote one.
    pub fn last_words(&self) -> Option<String> {
        use std::io::{Read as _, Seek as _};
        let mut f = std::fs::File::open(self.log.as_ref()?).ok()?;
        let len = f.metadata().ok()?.len();
        // The tail is enough for a last line; a log may be long.
        f.seek(std::io::SeekFrom::Start(len.saturating_sub(LAST_WORDS_BYTES))).ok()?;
        let mut tail = Vec::new();
        f.read_to_end(&mut tail).ok()?;
        let text = String::from_utf8_lossy(&tail);
        text.lines().rev().map(str::trim).find(|l| !l.is_empty()).map(str::to_string)
    }

    /// Process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Waits up to `timeout` for the process to exit by itself.
    pub fn wait_timeout(&mut self, timeout: Duration) -> Result<Option<ExitStatus>> {
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().with_context(|| format!("waiting for the {}", self.name))? {
                return Ok(Some(status));
            }
            if start.elapsed() >= timeout {
                return Ok(None);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Sends SIGTERM (a clean stop with summary).
    pub fn terminate(&self) {
        self.signal(libc::SIGTERM);
    }

    /// Sends it a signal (`libc::SIGSTOP`, `libc::SIGKILL`, ...).
    pub fn signal(&self, sig: libc::c_int) {
        // SAFETY: kill(2) on our own child's pid with a signal number from libc.
        unsafe { libc::kill(self.child.id() as libc::pid_t, sig) };
    }

    /// Stops it: SIGTERM, then SIGKILL after `grace`. Returns its exit status.
    pub fn stop(&mut self, grace: Duration) -> Result<ExitStatus> {
        if let Some(s) = self.child.try_wait()? {
            return Ok(s);
        }
        self.terminate();
        if let Some(s) = self.wait_timeout(grace)? {
            return Ok(s);
        }
        self.child.kill().ok();
        self.child.wait().with_context(|| format!("waiting for the {}", self.name))
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        // Never leave a spinning child behind.
        if let Ok(None) = self.child.try_wait() {
            self.child.kill().ok();
            self.child.wait().ok();
        }
    }
}

/// A new run folder `<root>/<prefix><UTC time>`, made now; `-1`, `-2`, ... is added to its name
/// if another run (started in the same second) has it already, so two runs never share one.
pub fn fresh_run_dir(root: &Path, prefix: &str) -> Result<PathBuf> {
    let base = root.join(format!("{prefix}{}", utc_stamp()));
    std::fs::create_dir_all(root).with_context(|| format!("creating {}", root.display()))?;
    for n in 0..1000 {
        let dir = if n == 0 { base.clone() } else { PathBuf::from(format!("{}-{n}", base.display())) };
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e).with_context(|| format!("creating {}", dir.display())),
        }
    }
    bail!("no free run folder beside {}", base.display())
}

/// `body` run in `out`, or in a fresh run folder `runs/<prefix><UTC time>` where `out` is none.
/// A fresh folder does not outlive a command that never ran: a refusal (bad input, exit 2)
/// removes it with what it holds, a failure removes it where it is still empty.
pub fn in_run_dir<T>(out: Option<&Path>, prefix: &str, body: impl FnOnce(PathBuf) -> Result<T>) -> Result<T> {
    match out {
        Some(d) => body(d.to_path_buf()),
        None => in_fresh_dir(Path::new("runs"), prefix, body),
    }
}

/// [`in_run_dir`] with a fresh folder under `root`.
fn in_fresh_dir<T>(root: &Path, prefix: &str, body: impl FnOnce(PathBuf) -> Result<T>) -> Result<T> {
    let fresh = fresh_run_dir(root, prefix)?;
    let result = body(fresh.clone());
    if let Err(e) = &result {
        let _ = if bridge_runtime::cli::status(e) == 2 {
            std::fs::remove_dir_all(&fresh)
        } else {
            std::fs::remove_dir(&fresh)
        };
        let _ = std::fs::remove_dir(root); // only where it is empty now
    }
    result
}

/// UTC now as `YYYYMMDDTHHMMSSZ`, for run folders.
pub fn utc_stamp() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z", rem / 3600, (rem % 3600) / 60, rem % 60)
}

#[cfg(test)]
mod tests {
    #[test]
    fn two_runs_started_in_one_second_get_two_folders() {
        let here = std::env::temp_dir().join(format!("hil-fresh-{}", std::process::id()));
        let (a, b) = (super::fresh_run_dir(&here, "t-").unwrap(), super::fresh_run_dir(&here, "t-").unwrap());
        assert_ne!(a, b);
        assert!(a.is_dir() && b.is_dir());
        let _ = std::fs::remove_dir_all(&here);
    }

    #[test]
    fn a_fresh_folder_outlives_a_failure_only_with_something_in_it_and_never_a_refusal() {
        let scratch = bridge_runtime::scratch::Scratch::new("in-fresh-dir").unwrap();
        let runs = scratch.join("runs");
        let folders = || std::fs::read_dir(&runs).map_or(0, Iterator::count);
        let refused = super::in_fresh_dir(&runs, "r-", |d| -> anyhow::Result<()> {
            std::fs::write(d.join("restored.toml"), "x").unwrap();
            Err(bridge_runtime::cli::bad_input(anyhow::anyhow!("a bad flag")))
        });
        assert!(refused.is_err() && folders() == 0, "a refusal left its folder");
        assert!(!runs.exists(), "a refusal left the empty runs/ it made");
        let failed = super::in_fresh_dir(&runs, "f-", |_| -> anyhow::Result<()> { anyhow::bail!("the plant") });
        assert!(failed.is_err() && folders() == 0, "an empty failed run left its folder");
        let logged = super::in_fresh_dir(&runs, "l-", |d| -> anyhow::Result<()> {
            std::fs::write(d.join("plant.log"), "x").unwrap();
            anyhow::bail!("the plant")
        });
        assert!(logged.is_err() && folders() == 1, "a failed run's logs are gone");
        assert!(super::in_fresh_dir(&runs, "ok-", |_| Ok(())).is_ok() && folders() == 2);
    }

    #[test]
    fn stamp_has_the_right_shape() {
        let s = super::utc_stamp();
        assert_eq!(s.len(), 16, "{s}");
        assert!(s.starts_with("20") && s.ends_with('Z') && s.as_bytes()[8] == b'T', "{s}");
    }
}
