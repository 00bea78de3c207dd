//! Reading the plant's TOML files (parameter sets, fault files): one error for a file that
//! cannot be read or parsed, on one line that names the file, the line and the key.

use std::path::Path;

use serde::de::DeserializeOwned;

/// A file that could not be read, or is not valid TOML for its schema.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read (the cause follows in the error's chain, printed once).
    #[error("reading {path}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is larger than any file of its kind.
    #[error("{path} is larger than {max_bytes} bytes: not a parameter, scenario or .hgrm file")]
    TooLarge {
        /// The file.
        path: String,
        /// The largest size read.
        max_bytes: u64,
    },
    /// The text is not valid TOML for this schema (unknown key, wrong type, ...).
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line of the offending key or value.
        line: usize,
        /// The parser's message, on one line.
        message: String,
    },
}

/// The largest file read, bytes.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// The text of a file, at most [`MAX_CONFIG_BYTES`] long.
pub fn read(path: &Path) -> Result<String, ConfigError> {
    use std::io::Read as _;
    let name = || path.display().to_string();
    let io = |source| ConfigError::Io { path: name(), source };
    let mut text = String::new();
    std::fs::File::open(path).map_err(io)?.take(MAX_CONFIG_BYTES + 1).read_to_string(&mut text).map_err(io)?;
    if text.len() as u64 > MAX_CONFIG_BYTES {
        return Err(ConfigError::TooLarge { path: name(), max_bytes: MAX_CONFIG_BYTES });
    }
    Ok(text)
}

/// TOML text as a `T`; `origin` names it in errors.
pub fn parse<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(1, |s| 1 + text[..s.start.min(text.len())].matches('\n').count());
        ConfigError::Parse { path: origin.to_string(), line, message: e.message().replace('\n', " ") }
    })
}
