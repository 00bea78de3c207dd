//! Result files: written whole or not at all (to a temporary name in the same folder, then
//! renamed over the target), their folders created, and JSON read back into its typed form;
//! and disk blocks reserved ahead of a stream's writes ([`reserve`]).

use std::path::Path;

/// A result file that could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// Reading, writing or creating failed.
    #[error("{action} {path}")]
    Io {
        /// What was being done: `writing`, `reading`, `creating`.
        action: &'static str,
        /// The file or folder.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file is larger than its reader takes.
    #[error("{path} is larger than {max_bytes} bytes: not a file of this kind")]
    TooLarge {
        /// The file.
        path: String,
        /// The largest size read.
        max_bytes: u64,
    },
    /// The file's text is not what its reader expects.
    #[error("parsing {path}")]
    Parse {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl FileError {
    /// An I/O error on `path`.
    pub fn io(action: &'static str, path: &Path, source: std::io::Error) -> Self {
        Self::Io { action, path: path.display().to_string(), source }
    }

    /// A parse error in `path`.
    pub fn parse(path: &Path, source: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        Self::Parse { path: path.display().to_string(), source: source.into() }
    }
}

/// Creates the folder of a file if it is missing.
pub fn ensure_parent(path: &Path) -> Result<(), FileError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => {
            std::fs::create_dir_all(dir).map_err(|e| FileError::io("creating", dir, e))
        }
        _ => Ok(()),
    }
}

/// Writes `bytes` to `path` whole: to `<path>.tmp-<pid>` first, then renamed over `path`, so a
/// crash mid-write never leaves a truncated file under the real name.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    ensure_parent(path)?;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp-{}", std::process::id()));
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| {
        // A full disk: no half-written temporary file is left behind.
        let _ = std::fs::remove_file(&tmp);
        FileError::io("writing", path, e)
    })?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        FileError::io("writing", path, e)
    })
}

/// Writes a process's summary as [`write_json`] does; when it cannot be written, the summary
/// goes to stderr instead (what the run counted is not lost), and the error is returned.
pub fn write_summary(path: &Path, value: &impl serde::Serialize) -> Result<(), FileError> {
    write_json(path, value).inspect_err(|e| {
        let text = serde_json::to_string_pretty(value).unwrap_or_default();
        eprintln!("the summary could not be written ({e}); here it is:\n{text}");
    })
}

/// Checks, before a run, that its results can be written: `dir` (created if need be) takes a
/// file, and so does the folder of each of `files`.
pub fn check_writable(dir: Option<&Path>, files: &[&Path]) -> Result<(), FileError> {
    let folders = dir.into_iter().chain(files.iter().map(|f| f.parent().unwrap_or(Path::new(""))));
    for folder in folders {
        let folder = if folder.as_os_str().is_empty() { Path::new(".") } else { folder };
        std::fs::create_dir_all(folder).map_err(|e| FileError::io("creating", folder, e))?;
        let probe = folder.join(format!(".hil-probe-{}", std::process::id()));
        std::fs::write(&probe, b"").map_err(|e| FileError::io("writing into", folder, e))?;
        let _ = std::fs::remove_file(&probe);
    }
    Ok(())
}

/// Writes a value as pretty JSON (with a final newline), whole.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), FileError> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| FileError::parse(path, e))?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// The largest JSON file [`read_json`] reads (a run's summary is a few tens of kB).
pub const MAX_JSON_BYTES: u64 = 64 << 20;

/// The text of a file of at most `max_bytes` (a larger one, `/dev/zero` say, is refused after
/// reading `max_bytes + 1`).
pub fn read_capped(path: &Path, max_bytes: u64) -> Result<String, FileError> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| FileError::io("reading", path, e))?;
    let mut text = String::new();
    file.take(max_bytes + 1).read_to_string(&mut text).map_err(|e| FileError::io("reading", path, e))?;
    if text.len() as u64 > max_bytes {
        return Err(FileError::TooLarge { path: path.display().to_string(), max_bytes });
    }
    Ok(text)
}

/// Reads a JSON file (at most [`MAX_JSON_BYTES`]) into its typed form.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, FileError> {
    let text = read_capped(path, MAX_JSON_BYTES)?;
    serde_json::from_str(&text).map_err(|e| FileError::parse(path, e))
}

/// Reserves the disk blocks of `len` bytes of `file` from `offset` without changing its size
/// (`fallocate` with `FALLOC_FL_KEEP_SIZE`): a write there later finds its blocks allocated, and
/// a reader sees only what was written. Blocks reserved past the end stay the file's until it is
/// truncated (`File::set_len` to its length releases them). A file system or a file that
/// cannot reserve (a pipe, tmpfs of old kernels) answers an error, and nothing changes.
pub fn reserve(file: &std::fs::File, offset: u64, len: u64) -> std::io::Result<()> {
    use std::os::fd::AsRawFd;
    let too_far = |_| std::io::Error::from(std::io::ErrorKind::InvalidInput);
    let (offset, len) = (i64::try_from(offset).map_err(too_far)?, i64::try_from(len).map_err(too_far)?);
    // SAFETY: fallocate takes a file descriptor the caller's `File` owns, and two integers.
    let rc = unsafe { libc::fallocate(file.as_raw_fd(), libc::FALLOC_FL_KEEP_SIZE, offset, len) };
    if rc == 0 { Ok(()) } else { Err(std::io::Error::last_os_error()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_is_written_whole_and_reads_back() {
        let dir = std::env::temp_dir().join(format!("bridge-files-{}", std::process::id()));
        let path = dir.join("a/b/value.json");
        write_json(&path, &vec![1u32, 2, 3]).unwrap();
        assert_eq!(read_json::<Vec<u32>>(&path).unwrap(), vec![1, 2, 3]);
        let leftovers: Vec<_> = std::fs::read_dir(path.parent().unwrap()).unwrap().collect();
        assert_eq!(leftovers.len(), 1, "no temporary file is left behind");
        let err = read_json::<Vec<String>>(&path).unwrap_err();
        assert!(err.to_string().starts_with("parsing "), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
