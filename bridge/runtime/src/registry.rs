//! A namespace's services and nodes as iceoryx2's registry lists them, and what it says of a peer.

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use serde::Serialize;

use bridge::service::{BridgeError, Namespace, transport};

/// One service of a namespace, as `hil services` lists it.
#[derive(Debug, Clone, Serialize)]
pub struct ServiceInfo {
    /// Full service name.
    pub name: String,
    /// `publish_subscribe` or `event` (or another iceoryx2 pattern).
    pub pattern: String,
    /// Payload type name (publish-subscribe only).
    pub payload: Option<String>,
    /// Nodes attached to it.
    pub nodes: usize,
}

/// One node of a namespace.
#[derive(Debug, Clone, Serialize)]
pub struct NodeInfo {
    /// Node name.
    pub name: String,
    /// Process id.
    pub pid: i32,
    /// `alive`, `dead` (its process is gone; its resources are cleaned when the next node
    /// starts), `inaccessible` or `undefined`; after a clean-up, `removed` or
    /// `not removed: <why>`.
    pub state: String,
}

/// The services of a namespace.
pub fn list_services(ns: &Namespace) -> Result<Vec<ServiceInfo>, BridgeError> {
    let prefix = ns.name("");
    let mut out = Vec::new();
    ipc::Service::list(bridge::service::config(), |details| {
        let s = &details.static_details;
        let name = s.name().as_str().to_string();
        if name.starts_with(&prefix) {
            use iceoryx2::service::static_config::messaging_pattern::MessagingPattern as Pattern;
            let (pattern, payload) = match s.messaging_pattern() {
                Pattern::PublishSubscribe(p) => {
                    ("publish_subscribe", Some(p.message_type_details().payload.type_name().to_string()))
                }
                Pattern::Event(_) => ("event", None),
                Pattern::RequestResponse(_) => ("request_response", None),
                _ => ("other", None),
            };
            let pattern = pattern.to_string();
            let nodes = details.dynamic_details.as_ref().map_or(0, |d| d.nodes.len());
            out.push(ServiceInfo { name, pattern, payload, nodes });
        }
        CallbackProgression::Continue
    })
    .map_err(transport("listing services"))?;
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
}

/// The nodes of a namespace.
pub fn list_nodes(ns: &Namespace) -> Result<Vec<NodeInfo>, BridgeError> {
    nodes_named(&ns.name(""))
}

/// Every node of this domain, of every namespace (and the bench's others: `hil stress`'s
/// pongers).
pub fn list_domain_nodes() -> Result<Vec<NodeInfo>, BridgeError> {
    nodes_named("")
}

/// The nodes of this domain whose names start with `prefix`.
fn nodes_named(prefix: &str) -> Result<Vec<NodeInfo>, BridgeError> {
    nodes_in(bridge::service::config(), prefix)
}

/// The nodes of the domain of `config` whose names start with `prefix`.
pub(crate) fn nodes_in(config: &Config, prefix: &str) -> Result<Vec<NodeInfo>, BridgeError> {
    let mut out = Vec::new();
    Node::<ipc::Service>::list(config, |state| {
        let (details, label) = match &state {
            NodeState::Alive(v) => (v.details().clone(), "alive"),
            NodeState::Dead(v) => (v.details().clone(), "dead"),
            NodeState::Inaccessible(_) => (None, "inaccessible"),
            NodeState::Undefined(_) => (None, "undefined"),
        };
        if let Some(d) = details {
            let name = d.name().as_str().to_string();
            if name.starts_with(prefix) {
                out.push(NodeInfo { name, pid: d.process_id().value(), state: label.to_string() });
            }
        }
        CallbackProgression::Continue
    })
    .map_err(transport("listing nodes"))?;
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
}

/// What the node registry says of a peer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeerState {
    /// Its node is alive.
    Alive,
    /// Its node is registered but its process is gone (killed, crashed).
    Dead,
    /// No node of that name.
    Absent,
}

/// The state of the node `<ns>/<role>` (an alive one wins over dead leftovers).
pub fn peer_state(ns: &Namespace, role: &str) -> Result<PeerState, BridgeError> {
    let name = ns.name(role);
    let mut state = PeerState::Absent;
    for n in list_nodes(ns)? {
        if n.name == name {
            match n.state.as_str() {
                "alive" => return Ok(PeerState::Alive),
                "dead" => state = PeerState::Dead,
                _ => {}
            }
        }
    }
    Ok(state)
}

/// Removes what dead nodes of the namespace left behind (their ports and shared memory), as a new
/// node would at its creation. Returns the dead nodes found, each with state `removed`, or
/// `not removed: <why>` where iceoryx2 could not clean it.
pub fn remove_dead_nodes(ns: &Namespace) -> Result<Vec<NodeInfo>, BridgeError> {
    remove_dead_in(bridge::service::config(), &ns.name(""))
}

/// [`remove_dead_nodes`] of the domain of `config`, whose names start with `prefix`.
pub(crate) fn remove_dead_in(config: &Config, prefix: &str) -> Result<Vec<NodeInfo>, BridgeError> {
    let mut removed = Vec::new();
    Node::<ipc::Service>::list(config, |state| {
        if let NodeState::Dead(view) = state
            && let Some(d) = view.details().clone()
        {
            let name = d.name().as_str().to_string();
            if name.starts_with(prefix) {
                let state = match view.try_remove_stale_resources() {
                    Ok(()) => "removed".to_string(),
                    Err(e) => format!("not removed: {e}"),
                };
                removed.push(NodeInfo { name, pid: d.process_id().value(), state });
            }
        }
        CallbackProgression::Continue
    })
    .map_err(transport("listing nodes"))?;
    Ok(removed)
}

/// What carries the namespace's loop from this domain: `iceoryx2 + zenoh relay` while a relay's
/// node (`<ns>/relay`) is alive here, `iceoryx2` otherwise (or when the registry cannot be read).
pub fn loop_transport(ns: &Namespace) -> &'static str {
    match peer_state(ns, bridge::service::RELAY_ROLE) {
        Ok(PeerState::Alive) => "iceoryx2 + zenoh relay",
        _ => "iceoryx2",
    }
}
