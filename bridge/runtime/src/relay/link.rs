//! The Zenoh side of a relay: the session, the key expressions, the liveliness tokens, and the
//! callbacks that hand the other relay's messages and events to the relay.
//!
//! | key expression | what |
//! |---|---|
//! | `hil/<ns>/sensor/<type name>` | sensor samples, their bytes as they are |
//! | `hil/<ns>/command/<type name>` | commands, likewise |
//! | `hil/<ns>/relay/<side>/<sensor type>/<command type>/<zid>` | a relay's token, while it runs (`zid`: its Zenoh id) |
//! | `hil/<ns>/peer/<role>` | a relay's token while its domain's peer (`plant`, `controller`) is alive |
//!
//! The type names carry the layout version (`resonant_eha::SensorSample::v1`): relays of two
//! layouts share no data key, and each refuses the other by its token.

use std::sync::mpsc::Sender;

use zenoh::Wait as _;
use zenoh::sample::SampleKind;

use super::local::RelaySide;
use super::security::{Security, set};
use super::{RelayError, zenoh_error};
use bridge::Namespace;
use bridge::sample::{Command, SensorSample};

/// Where the relay meets its peer relay, in Zenoh's form (`tls/lab-pc:7447`; `tcp/` plain).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// Listen there for the other relay.
    Listen(String),
    /// Connect there to the other relay (retried until it answers).
    Connect(String),
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Listen(e) => write!(f, "listen {e}"),
            Self::Connect(e) => write!(f, "connect {e}"),
        }
    }
}

/// What the link tells the relay besides messages (rare: they go through a channel to the
/// relay's event thread).
pub enum Event {
    /// The remote peer is alive (`true`) or gone.
    RemotePeer(bool),
    /// The remote relay joined (`Ok`, with the Zenoh id its token names: a relay of an earlier
    /// release names none), left (`Err(None)`), or carries other types (`Err(Some)`).
    RemoteRelay(Result<Option<String>, Option<String>>),
}

fn key(ns: &Namespace, parts: &[&str]) -> String {
    let mut k = format!("hil/{ns}");
    for p in parts {
        k.push('/');
        k.push_str(p);
    }
    k
}

/// A Zenoh endpoint as a flag gives it: `<protocol>/<address>`, e.g. `tls/lab-pc:7447`.
pub fn endpoint(s: &str) -> Result<String, String> {
    s.parse::<zenoh::config::EndPoint>()
        .map(|_| s.to_string())
        .map_err(|e| format!("not a Zenoh endpoint (tls/HOST:PORT, or tcp/ plain): {e}"))
}

/// The key of a type's samples.
pub fn data_key(ns: &Namespace, leaf: &str, type_name: &str) -> String {
    key(ns, &[leaf, type_name])
}

/// The open link: the session and what it declared (all undeclared when dropped).
pub struct Link {
    /// The session.
    pub session: zenoh::Session,
    _relay_token: zenoh::liveliness::LivelinessToken,
    _relay_watch: zenoh::pubsub::Subscriber<()>,
    _peer_watch: zenoh::pubsub::Subscriber<()>,
    _data: zenoh::pubsub::Subscriber<()>,
}

/// Opens the session at `endpoint`, declares this relay's token and watches the other side's
/// relay and peer (their changes go to `events`); each of the other side's messages
/// (`inbound_key`) is handed to `on_message` with the time Zenoh delivered it, on Zenoh's thread.
pub fn open(
    (ns, side): (&Namespace, RelaySide),
    (endpoint, security, lease): (&Endpoint, &Security, std::time::Duration),
    inbound_key: &str,
    events: &Sender<Event>,
    on_message: impl Fn(&[u8], u64) + Send + Sync + 'static,
) -> Result<Link, RelayError> {
    let mut c = config(endpoint, security, ns, side)?;
    // The link's lease: a link silent this long is dead (its session closed, then rebuilt).
    let lease_ms = u64::try_from(lease.as_millis()).unwrap_or(u64::MAX);
    set(&mut c, "transport/link/tx/lease", &lease_ms.to_string())?;
    let session = zenoh::open(c).wait().map_err(zenoh_error(format!("opening the Zenoh session ({endpoint})")))?;
    let types = [SensorSample::TYPE_NAME, Command::TYPE_NAME];
    // The token names this session: the other relay reads the identity off the link of that id.
    let zid = session.zid().to_string();
    let own = key(ns, &["relay", side.local_role(), types[0], types[1], &zid]);
    let relay_token = session
        .liveliness()
        .declare_token(&own)
        .wait()
        .map_err(zenoh_error(format!("declaring the relay's token {own}")))?;
    let other = side.other().local_role();
    let tx = events.clone();
    let relay_watch = session
        .liveliness()
        .declare_subscriber(key(ns, &["relay", other, "**"]))
        .history(true)
        .callback(move |s| {
            let theirs = s.key_expr().as_str().split('/').skip(4).collect::<Vec<_>>();
            let event = match (s.kind(), theirs.as_slice()) {
                (SampleKind::Put, [sensor, command, zid @ ..]) if [*sensor, *command] == types && zid.len() <= 1 => {
                    Ok(zid.first().map(|z| (*z).to_string()))
                }
                (SampleKind::Put, _) => Err(Some(theirs.join(", "))),
                (SampleKind::Delete, _) => Err(None),
            };
            // A send fails only once the relay is ending: nobody listens any more.
            let _ = tx.send(Event::RemoteRelay(event));
        })
        .wait()
        .map_err(zenoh_error("watching the other relay"))?;
    let tx = events.clone();
    let peer_watch = session
        .liveliness()
        .declare_subscriber(key(ns, &["peer", other]))
        .history(true)
        .callback(move |s| {
            let _ = tx.send(Event::RemotePeer(s.kind() == SampleKind::Put));
        })
        .wait()
        .map_err(zenoh_error(format!("watching the remote {other}")))?;
    let data = session
        .declare_subscriber(inbound_key)
        .callback(move |s| on_message(&s.payload().to_bytes(), bridge::clock::now_ns()))
        .wait()
        .map_err(zenoh_error(format!("subscribing to {inbound_key}")))?;
    Ok(Link { session, _relay_token: relay_token, _relay_watch: relay_watch, _peer_watch: peer_watch, _data: data })
}

/// The token that says this side's peer is alive.
pub fn declare_peer(
    session: &zenoh::Session,
    ns: &Namespace,
    side: RelaySide,
) -> Result<zenoh::liveliness::LivelinessToken, RelayError> {
    let k = key(ns, &["peer", side.local_role()]);
    session.liveliness().declare_token(&k).wait().map_err(zenoh_error(format!("declaring {k}")))
}

/// The relays' Zenoh configuration: a peer-to-peer session on one explicit link, no scouting
/// (multicast may not work on the hosts' network, and gossip would open a second link), the
/// listener or the connection given, secured as `security` says for `side`'s relay of `ns`.
pub fn config(
    endpoint: &Endpoint,
    security: &Security,
    ns: &Namespace,
    side: RelaySide,
) -> Result<zenoh::Config, RelayError> {
    let mut c = zenoh::Config::default();
    let (key, value) = match endpoint {
        Endpoint::Listen(e) => ("listen/endpoints", e),
        Endpoint::Connect(e) => ("connect/endpoints", e),
    };
    set(&mut c, "mode", "\"peer\"")?;
    set(&mut c, key, &serde_json::Value::from(vec![value.as_str()]).to_string())?;
    if matches!(endpoint, Endpoint::Connect(_)) {
        // A peer listens on a random port by default, and the other relay would connect back to
        // it: two links, and messages doubled while both open.
        set(&mut c, "listen/endpoints", "[]")?;
    }
    set(&mut c, "scouting/multicast/enabled", "false")?;
    set(&mut c, "scouting/gossip/enabled", "false")?;
    // Zenoh's low-latency transport writes each message on the caller's thread, without the
    // batching queue and its task (it needs QoS off: one priority, so order is kept too).
    set(&mut c, "transport/unicast/lowlatency", "true")?;
    set(&mut c, "transport/unicast/qos/enabled", "false")?;
    security.apply(&mut c, ns, side)?;
    Ok(c)
}

/// A free TCP port on 127.0.0.1, as an endpoint of `protocol` (`tls`, `tcp`: two relays on one
/// machine).
pub fn free_local_endpoint(protocol: &str) -> Result<String, RelayError> {
    let io = |what| move |source| RelayError::Io { what, source };
    let socket = std::net::TcpListener::bind("127.0.0.1:0").map_err(io("finding a free port on 127.0.0.1"))?;
    let port = socket.local_addr().map_err(io("reading the free port"))?.port();
    Ok(format!("{protocol}/127.0.0.1:{port}"))
}
