//! The Zenoh side of a relay: the session, the key expressions, the liveliness tokens, and the
//! callbacks that feed the inbound queue.
//!
//! | key expression | what |
//! |---|---|
//! | `hil/<ns>/sensor/<type name>` | sensor samples, their bytes as they are |
//! | `hil/<ns>/command/<type name>` | commands, likewise |
//! | `hil/<ns>/relay/<side>/<sensor type>/<command type>` | a relay's token, while it runs |
//! | `hil/<ns>/peer/<role>` | a relay's token while its domain's peer (`plant`, `controller`) is alive |
//!
//! The type names carry the layout version (`resonant_eha::SensorSample::v1`): relays of two
//! layouts share no data key, and each refuses the other by its token.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};

use anyhow::{Context, Result, anyhow};
use bridge::Namespace;
use bridge::sample::{Command, SensorSample};
use bridge::service::relay::RelaySide;
use zenoh::Wait as _;
use zenoh::sample::SampleKind;

/// Where the relay meets its peer relay, in Zenoh's form (`tcp/127.0.0.1:7447`).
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

/// The largest message carried, bytes.
pub const MAX_MESSAGE: usize = size_of::<SensorSample>();

/// What reaches the inbound queue.
pub enum Inbound {
    /// A message from the other relay.
    Message {
        /// Its bytes, the first `len` of them.
        bytes: [u8; MAX_MESSAGE],
        /// How many bytes it had (more than [`MAX_MESSAGE`]: malformed, none kept).
        len: usize,
        /// When Zenoh delivered it, CLOCK_MONOTONIC ns.
        at_ns: u64,
    },
    /// The remote peer is alive (`true`) or gone.
    RemotePeer(bool),
    /// The remote relay joined (`Ok`), left (`Err(None)`), or carries other types (`Err(Some)`).
    RemoteRelay(Result<(), Option<String>>),
}

/// What the callbacks count (they run on Zenoh's threads).
#[derive(Default)]
pub struct CallbackCounts {
    /// Inbound messages taken.
    pub received: AtomicU64,
    /// Inbound messages dropped because the queue was full.
    pub dropped_queue_full: AtomicU64,
    /// Messages in the queue now, and the most there ever were.
    pub depth: AtomicU64,
    /// See `depth`.
    pub depth_max: AtomicU64,
}

/// The inbound queue: bounded, so that a stalled domain costs counted drops, not memory.
pub struct Queue {
    sender: SyncSender<Inbound>,
    counts: Arc<CallbackCounts>,
}

impl Queue {
    /// A queue of `capacity` messages and its receiving end.
    pub fn new(capacity: usize) -> (Arc<Self>, Receiver<Inbound>, Arc<CallbackCounts>) {
        let (sender, receiver) = sync_channel(capacity);
        let counts = Arc::new(CallbackCounts::default());
        (Arc::new(Self { sender, counts: Arc::clone(&counts) }), receiver, counts)
    }

    fn push_message(&self, payload: &[u8]) {
        let mut bytes = [0; MAX_MESSAGE];
        let len = payload.len();
        if len <= MAX_MESSAGE {
            bytes[..len].copy_from_slice(payload);
        }
        self.counts.received.fetch_add(1, Ordering::Relaxed);
        let message = Inbound::Message { bytes, len, at_ns: bridge::clock::now_ns() };
        // Counted in before it is sent: the receiver counts it out as soon as it has it.
        let depth = self.counts.depth.fetch_add(1, Ordering::Relaxed) + 1;
        match self.sender.try_send(message) {
            Ok(()) => {
                self.counts.depth_max.fetch_max(depth, Ordering::Relaxed);
            }
            Err(e) => {
                self.counts.depth.fetch_sub(1, Ordering::Relaxed);
                // Disconnected: the relay is ending, nothing takes messages any more.
                if matches!(e, TrySendError::Full(_)) {
                    self.counts.dropped_queue_full.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
    }

    /// Events are never dropped: they wait for room (the queue drains continuously).
    fn push_event(&self, event: Inbound) {
        self.counts.depth.fetch_add(1, Ordering::Relaxed);
        if self.sender.send(event).is_err() {
            self.counts.depth.fetch_sub(1, Ordering::Relaxed);
        }
    }
}

fn key(ns: &Namespace, parts: &[&str]) -> String {
    let mut k = format!("hil/{ns}");
    for p in parts {
        k.push('/');
        k.push_str(p);
    }
    k
}

/// The key of a type's samples.
pub fn data_key(ns: &Namespace, leaf: &str, type_name: &str) -> String {
    key(ns, &[leaf, type_name])
}

fn side_name(side: RelaySide) -> &'static str {
    side.local_role()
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
/// relay and peer; the other side's messages (`inbound_key`) go to `queue`.
pub fn open(
    ns: &Namespace,
    side: RelaySide,
    endpoint: &Endpoint,
    inbound_key: &str,
    queue: &Arc<Queue>,
) -> Result<Link> {
    let session =
        zenoh::open(config(endpoint)?).wait().map_err(|e| anyhow!("opening the Zenoh session ({endpoint}): {e}"))?;
    let types = [SensorSample::TYPE_NAME, Command::TYPE_NAME];
    let own = key(ns, &["relay", side_name(side), types[0], types[1]]);
    let relay_token = session
        .liveliness()
        .declare_token(&own)
        .wait()
        .map_err(|e| anyhow!("declaring the relay's token {own}: {e}"))?;
    let other = side_name(side.other());
    let q = Arc::clone(queue);
    let relay_watch = session
        .liveliness()
        .declare_subscriber(key(ns, &["relay", other, "**"]))
        .history(true)
        .callback(move |s| {
            let theirs = s.key_expr().as_str().split('/').skip(4).collect::<Vec<_>>();
            let event = match s.kind() {
                SampleKind::Put if theirs == types => Ok(()),
                SampleKind::Put => Err(Some(theirs.join(", "))),
                SampleKind::Delete => Err(None),
            };
            q.push_event(Inbound::RemoteRelay(event));
        })
        .wait()
        .map_err(|e| anyhow!("watching the other relay: {e}"))?;
    let q = Arc::clone(queue);
    let peer_watch = session
        .liveliness()
        .declare_subscriber(key(ns, &["peer", other]))
        .history(true)
        .callback(move |s| q.push_event(Inbound::RemotePeer(s.kind() == SampleKind::Put)))
        .wait()
        .map_err(|e| anyhow!("watching the remote {other}: {e}"))?;
    let q = Arc::clone(queue);
    let data = session
        .declare_subscriber(inbound_key)
        .callback(move |s| q.push_message(&s.payload().to_bytes()))
        .wait()
        .map_err(|e| anyhow!("subscribing to {inbound_key}: {e}"))?;
    Ok(Link { session, _relay_token: relay_token, _relay_watch: relay_watch, _peer_watch: peer_watch, _data: data })
}

/// The token that says this side's peer is alive.
pub fn declare_peer(link: &Link, ns: &Namespace, side: RelaySide) -> Result<zenoh::liveliness::LivelinessToken> {
    let k = key(ns, &["peer", side.local_role()]);
    link.session.liveliness().declare_token(&k).wait().map_err(|e| anyhow!("declaring {k}: {e}"))
}

/// A peer-to-peer session on one explicit link: no scouting (multicast may not work on the
/// hosts' network, and gossip would open a second link), the listener or the connection given.
fn config(endpoint: &Endpoint) -> Result<zenoh::Config> {
    let mut c = zenoh::Config::default();
    let (key, value) = match endpoint {
        Endpoint::Listen(e) => ("listen/endpoints", e),
        Endpoint::Connect(e) => ("connect/endpoints", e),
    };
    let set = |c: &mut zenoh::Config, k: &str, v: &str| {
        c.insert_json5(k, v).map_err(|e| anyhow!("Zenoh setting {k} = {v}: {e}"))
    };
    set(&mut c, "mode", "\"peer\"")?;
    set(&mut c, key, &serde_json::to_string(&[value]).context("an endpoint")?)?;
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
    Ok(c)
}

/// A free TCP port on 127.0.0.1, as an endpoint (for two relays on one machine).
pub fn free_local_endpoint() -> Result<String> {
    let socket = std::net::TcpListener::bind("127.0.0.1:0").context("finding a free port on 127.0.0.1")?;
    let port = socket.local_addr().context("reading the free port")?.port();
    Ok(format!("tcp/127.0.0.1:{port}"))
}
