//! Every domain on this machine: which have files in shared memory, and the nodes each one's
//! registry holds (`hil doctor` looks at all of them, not only its own).

use std::collections::BTreeMap;
use std::path::Path;

use crate::registry::{NodeInfo, nodes_in, remove_dead_in};
use bridge::service::{BridgeError, Domain};

/// Where iceoryx2 keeps its shared memory.
pub const SHM_DIR: &str = "/dev/shm";
/// Most directory entries read: a bound on a folder others fill.
const MAX_ENTRIES: usize = 100_000;

/// One domain's files in [`SHM_DIR`] and the nodes of its registry.
#[derive(Debug, Clone)]
pub struct DomainState {
    /// The domain.
    pub domain: Domain,
    /// Its files in shared memory.
    pub files: usize,
    /// Of them, iceoryx2's node-id counter (`*.global_mgmt`, a few bytes that it never removes).
    pub counters: usize,
    /// Their size, bytes.
    pub bytes: u64,
    /// Its nodes (alive, dead, ...); empty when none is registered.
    pub nodes: Vec<NodeInfo>,
    /// Why its nodes could not be listed, if they could not.
    pub error: Option<String>,
}

/// The domain a shared-memory file's name belongs to: `iox2_...` the default, `hil_<name>_...`
/// a named one (a domain's name has no `_`).
pub fn domain_of_file(name: &str) -> Option<Domain> {
    if name.starts_with("iox2_") {
        return Some(Domain::default());
    }
    let (domain, _) = name.strip_prefix("hil_")?.split_once('_')?;
    Domain::new(domain).ok()
}

/// Every domain with files in [`SHM_DIR`], with its files' count and size and its nodes.
pub fn domains_on_machine() -> Vec<DomainState> {
    let mut files: BTreeMap<String, (Domain, usize, usize, u64)> = BTreeMap::new();
    if let Ok(dir) = std::fs::read_dir(Path::new(SHM_DIR)) {
        for entry in dir.flatten().take(MAX_ENTRIES) {
            let name = entry.file_name();
            let Some(name) = name.to_str() else { continue };
            let Some(domain) = domain_of_file(name) else { continue };
            let bytes = entry.metadata().map_or(0, |m| m.len());
            let e = files.entry(domain.as_str().to_string()).or_insert((domain, 0, 0, 0));
            (e.1, e.2, e.3) = (e.1 + 1, e.2 + usize::from(name.ends_with(".global_mgmt")), e.3 + bytes);
        }
    }
    files
        .into_values()
        .map(|(domain, files, counters, bytes)| {
            let (nodes, error) = match domain.config().and_then(|c| nodes_in(&c, "")) {
                Ok(n) => (n, None),
                Err(e) => (Vec::new(), Some(e.to_string())),
            };
            DomainState { domain, files, counters, bytes, nodes, error }
        })
        .collect()
}

/// Removes what the dead nodes of `domain` left (as the domain's next node would): each dead
/// node found, `removed` or `not removed: <why>`.
pub fn clean_domain(domain: &Domain) -> Result<Vec<NodeInfo>, BridgeError> {
    remove_dead_in(&domain.config()?, "")
}

/// Removes a domain made for one run (a relayed run's controller domain, a test's), once no
/// node of it is left: what its dead nodes left, then every file of it in [`SHM_DIR`], the
/// node-id counter iceoryx2 never removes included. Returns the files removed; none while a
/// node of it is registered (alive, or dead and not removable), and never the default domain.
pub fn remove_domain(domain: &Domain) -> Result<usize, BridgeError> {
    if domain.as_str().is_empty() {
        return Ok(0);
    }
    let config = domain.config()?;
    remove_dead_in(&config, "")?;
    if !nodes_in(&config, "")?.is_empty() {
        return Ok(0);
    }
    let mut removed = 0;
    if let Ok(dir) = std::fs::read_dir(Path::new(SHM_DIR)) {
        for entry in dir.flatten().take(MAX_ENTRIES) {
            let ours = entry.file_name().to_str().and_then(domain_of_file).is_some_and(|d| d == *domain);
            if ours && std::fs::remove_file(entry.path()).is_ok() {
                removed += 1;
            }
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_files_name_gives_its_domain() {
        assert_eq!(domain_of_file("iox2_9204dd_node.0_10_0.global_mgmt"), Some(Domain::default()));
        let named = domain_of_file("hil_remote-1031-0_abc.dynamic").map(|d| d.as_str().to_string());
        assert_eq!(named.as_deref(), Some("remote-1031-0"));
        assert_eq!(domain_of_file("hil_x"), None);
        assert_eq!(domain_of_file("sem.other"), None);
    }
}
