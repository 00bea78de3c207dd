//! Scratch folders of the workspace's tests: each a fresh folder in the system's temporary
//! folder, removed with all it holds when dropped, whether its test passed or failed (a panic
//! unwinds through the drop). `HIL_KEEP_SCRATCH=1` ([`bridge::env::KEEP_SCRATCH`]) keeps them
//! for a look; the folder's name says whose it was.

use std::path::{Path, PathBuf};

/// A test's scratch folder, `<temp>/hil-test-<pid>-<name>`, removed when dropped.
#[derive(Debug)]
pub struct Scratch {
    path: PathBuf,
}

impl Scratch {
    /// A fresh, empty folder for `name` (one left by an earlier process of this pid is removed
    /// first).
    pub fn new(name: &str) -> std::io::Result<Self> {
        let path = std::env::temp_dir().join(format!("hil-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path)?;
        Ok(Self { path })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.path.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::env::var_os(bridge::env::KEEP_SCRATCH).is_none_or(|v| v.is_empty() || v == "0") {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scratch_folder_is_gone_when_dropped_even_by_a_panic() {
        let kept = std::env::var_os(bridge::env::KEEP_SCRATCH).is_some();
        let s = Scratch::new("scratch-drop").unwrap_or_else(|e| panic!("{e}"));
        let path = s.path().to_path_buf();
        std::fs::write(path.join("f"), "x").unwrap_or_else(|e| panic!("{e}"));
        drop(s);
        assert_eq!(path.exists(), kept);
        let inner = path.clone();
        let r = std::panic::catch_unwind(move || {
            let _s = Scratch::new("scratch-drop").unwrap_or_else(|e| panic!("{e}"));
            assert!(inner.is_dir());
            panic!("a failing test");
        });
        assert!(r.is_err() && path.exists() == kept);
    }
}
