//! Domains: which iceoryx2 world a process lives in. A domain selects iceoryx2's file prefix, so
//! that processes of different domains share nothing on one machine, just as processes on two
//! hosts would (a relay joins them, `hil relay`).

use std::sync::OnceLock;

use iceoryx2::prelude::*;

use super::{BridgeError, transport};

/// A validated domain name; the empty name is iceoryx2's default domain (file prefix `iox2_`).
/// Text in serde's formats, checked when read.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Domain(String);

impl TryFrom<String> for Domain {
    type Error = BridgeError;
    fn try_from(s: String) -> Result<Self, BridgeError> {
        Self::new(&s)
    }
}

impl From<Domain> for String {
    fn from(d: Domain) -> String {
        d.0
    }
}

impl schemars::JsonSchema for Domain {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Domain".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({ "type": "string", "pattern": "^[A-Za-z0-9-]{0,32}$" })
    }
}

impl Domain {
    /// Most characters of a domain name.
    pub const MAX_LEN: usize = 32;

    /// Checks a domain name: letters, digits and `-`, at most [`Self::MAX_LEN`]; empty for the
    /// default. (No `_`: then no domain's prefix begins another's, and iceoryx2, which finds its
    /// files by prefix, never lists one domain's services in another.)
    pub fn new(name: &str) -> Result<Self, BridgeError> {
        if name.len() > Self::MAX_LEN {
            return Err(BridgeError::Domain(name.into(), "it must have at most 32 characters"));
        }
        if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-') {
            return Err(BridgeError::Domain(name.into(), "use only letters, digits and '-'"));
        }
        Ok(Self(name.into()))
    }

    /// The name; empty for the default domain.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// iceoryx2's file prefix for this domain: `iox2_` (its own) for the default, `hil_<name>_`
    /// otherwise. A client not built on this crate (Python, C) sets this prefix to join.
    pub fn prefix(&self) -> String {
        if self.0.is_empty() { "iox2_".into() } else { format!("hil_{}_", self.0) }
    }

    /// iceoryx2's defaults with this domain's prefix.
    pub fn config(&self) -> Result<Config, BridgeError> {
        let mut config = Config::default();
        let prefix = self.prefix();
        config.global.prefix =
            FileName::new(prefix.as_bytes()).map_err(transport(format!("the file prefix {prefix}")))?;
        Ok(config)
    }
}

impl std::fmt::Display for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.is_empty() { f.write_str("(default)") } else { f.write_str(&self.0) }
    }
}

static CONFIG: OnceLock<(Domain, Config)> = OnceLock::new();

/// Selects the process's domain; call it once, before any end is opened (the binaries do right
/// after parsing their flags). Selecting the domain already in use is a no-op; another one is an
/// error, since ends already opened live in the first.
pub fn select_domain(domain: &Domain) -> Result<(), BridgeError> {
    let selected = match CONFIG.get() {
        Some((selected, _)) => selected,
        None => {
            let config = domain.config()?;
            &CONFIG.get_or_init(|| (domain.clone(), config)).0
        }
    };
    if selected == domain {
        Ok(())
    } else {
        Err(BridgeError::Domain(
            domain.as_str().into(),
            "this process already lives in another domain (select it once, before opening anything)",
        ))
    }
}

/// The process's domain (the default until [`select_domain`]).
pub fn domain() -> &'static Domain {
    &selected().0
}

/// The iceoryx2 configuration every end and every registry call uses: iceoryx2's own defaults
/// with the domain's prefix, pinned in code, so that no configuration file found on the machine
/// (`config/iceoryx2.toml` in the working directory, the user's, `/etc/iceoryx2/`) changes the
/// bridge: above all not the clean-up of dead nodes that the recovery after `kill -9` relies on.
pub fn config() -> &'static Config {
    &selected().1
}

fn selected() -> &'static (Domain, Config) {
    CONFIG.get_or_init(|| (Domain::default(), Config::default()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked_and_no_prefix_begins_another() {
        assert_eq!(Domain::new("").map(|d| d.prefix()).ok().as_deref(), Some("iox2_"));
        assert_eq!(Domain::new("bench-2").map(|d| d.prefix()).ok().as_deref(), Some("hil_bench-2_"));
        for bad in ["a_b", "a/b", "a b", &"x".repeat(33)] {
            assert!(Domain::new(bad).is_err(), "{bad} accepted");
        }
        let (a, b) = (Domain::new("a").map(|d| d.prefix()), Domain::new("a-b").map(|d| d.prefix()));
        assert!(matches!((a, b), (Ok(a), Ok(b)) if !b.starts_with(&a)));
        assert!(Domain::new("x").is_ok_and(|d| d.config().is_ok()));
    }
}
