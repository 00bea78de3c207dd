//! Reading the plant's TOML files (parameter sets, fault scenarios): one error for a file that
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

/// The text of a file.
pub fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io { path: path.display().to_string(), source })
}

/// TOML text as a `T`; `origin` names it in errors.
pub fn parse<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(1, |s| 1 + text[..s.start.min(text.len())].matches('\n').count());
        ConfigError::Parse { path: origin.to_string(), line, message: e.message().replace('\n', " ") }
    })
}
