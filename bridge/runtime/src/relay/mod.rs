//! `hil relay`: carries one namespace's loop between two domains (two hosts, or two domains of
//! one host) over Zenoh, so that plant and controller meet unchanged.
//!
//! On the plant's side it taps the sensor samples and stands in for the remote controller; on
//! the controller's side it taps the commands and stands in for the remote plant
//! ([`local`]). Bytes travel as they are ([`link`]). This thread carries the
//! local peer's messages out (blocking on its ready event) and says whether the local peer is
//! alive; what the other relay sends is published into the domain on the thread Zenoh delivers
//! it on (no queue, no hand-over between threads: a wake-up less each way); an event thread
//! makes or drops the stand-in as the remote peer comes and goes.

pub mod certs;
mod events;
pub mod link;
pub mod local;
#[cfg(test)]
mod properties;
pub mod security;

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use zenoh::Wait as _;

use crate::files::FileError;
use crate::latency::LatencyHistogram;
use bridge::Namespace;
use bridge::sample::{Command, SensorSample, from_bytes, to_bytes};
use bridge::service::BridgeError;

use crate::registry::{PeerState, peer_state};
use bridge::summary::{RelayDirection, RelaySummary, error_chain};
use events::EventThread;
use link::Endpoint;
use local::{Carried, RelaySide, StandIn, Tap};
use security::Security;

/// A relay that could not run, said in one line.
#[derive(Debug, thiserror::Error)]
pub enum RelayError {
    /// The local domain's services.
    #[error(transparent)]
    Bridge(#[from] BridgeError),
    /// Zenoh refused something.
    #[error("{what}: {detail}")]
    Zenoh {
        /// What was being done.
        what: String,
        /// Zenoh's error.
        detail: String,
    },
    /// The summary file.
    #[error(transparent)]
    File(#[from] FileError),
    /// A socket of the machine's.
    #[error("{what}")]
    Io {
        /// What was being done.
        what: &'static str,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The link's security settings cannot be taken (a plain link off the loopback without
    /// `--insecure`, a TLS endpoint without its files, a file that is not PEM).
    #[error("{0}")]
    Insecure(String),
    /// The lab's certificates could not be made.
    #[error("making certificates: {0}")]
    Certificate(String),
    /// One of the relay's threads failed.
    #[error("the relay's {0}")]
    Thread(&'static str),
}

/// Maps a Zenoh error to ours.
fn zenoh_error(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> RelayError {
    move |e| RelayError::Zenoh { what: what.into(), detail: e.to_string() }
}

/// What `hil relay` runs.
#[derive(Debug, Clone)]
pub struct RelaySpec {
    /// Namespace of the loop.
    pub namespace: Namespace,
    /// The side, or `None` to take the side of the first peer found in the domain.
    pub side: Option<RelaySide>,
    /// Where to meet the other relay.
    pub endpoint: Endpoint,
    /// How the link is secured.
    pub security: Security,
    /// Where to write the summary.
    pub summary: Option<PathBuf>,
    /// Exit once the plant's end-of-run marker has been carried (and the last answers with it).
    pub exit_on_end: bool,
    /// The link's lease: a link silent this long is declared dead (both sides close the session;
    /// the connecting relay then connects again).
    pub lease: Duration,
}

/// Zenoh's default link lease, ms.
pub const DEFAULT_LEASE_MS: u64 = 10_000;

/// After the end-of-run marker, the time the relay keeps carrying late answers, and the time a
/// stand-in outlives its remote peer's token (data and liveliness travel apart in Zenoh, so the
/// last messages may land just after the token is gone).
const LINGER: Duration = Duration::from_millis(300);
/// How often the relay asks the node registry whether its local peer is alive.
const PEER_POLL: Duration = Duration::from_millis(100);

/// Runs the relay until SIGINT, SIGTERM or (with `exit_on_end`) the end of a run; returns its
/// summary (written to `spec.summary` too).
pub fn run(spec: &RelaySpec) -> Result<RelaySummary, RelayError> {
    let start = Instant::now();
    let side = match spec.side {
        Some(s) => Some(s),
        None => find_side(&spec.namespace)?,
    };
    let mut summary = match side {
        Some(RelaySide::Plant) => carry::<SensorSample, Command>(spec, RelaySide::Plant)?,
        Some(RelaySide::Controller) => carry::<Command, SensorSample>(spec, RelaySide::Controller)?,
        // Stopped (SIGINT, SIGTERM) before a peer appeared: a clean stop, with nothing carried.
        None => RelaySummary {
            namespace: spec.namespace.to_string(),
            domain: bridge::service::domain().as_str().to_string(),
            endpoint: spec.endpoint.to_string(),
            security: spec.security.name().to_string(),
            pid: std::process::id(),
            ..RelaySummary::default()
        },
    };
    summary.duration_s = start.elapsed().as_secs_f64();
    if let Some(p) = &spec.summary {
        crate::files::write_json(p, &summary)?;
    }
    Ok(summary)
}

/// Waits for a plant or a controller in the domain: the relay serves its side.
fn find_side(ns: &Namespace) -> Result<Option<RelaySide>, RelayError> {
    println!("relay: waiting for a plant or a controller in namespace {ns}, domain {}", bridge::service::domain());
    while !bridge::signal::termination_requested() {
        for side in [RelaySide::Plant, RelaySide::Controller] {
            if peer_state(ns, side.local_role())? == PeerState::Alive {
                return Ok(Some(side));
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(None)
}

/// What the threads share.
struct Shared {
    stop: AtomicBool,
    /// The plant's end-of-run marker went through (either way).
    ended: AtomicBool,
    failure: std::sync::Mutex<Option<String>>,
}

impl Shared {
    fn fail(&self, why: String) {
        if let Ok(mut f) = self.failure.lock() {
            f.get_or_insert(why);
        }
        self.stop.store(true, Ordering::Relaxed);
    }
}

fn carry<Out: Carried, In: Carried>(spec: &RelaySpec, side: RelaySide) -> Result<RelaySummary, RelayError> {
    let ns = &spec.namespace;
    let tap = Tap::<Out>::open(ns)?;
    let shared =
        Arc::new(Shared { stop: AtomicBool::new(false), ended: AtomicBool::new(false), failure: Default::default() });
    let inbound = Arc::new(Mutex::new(InboundState::<In>::new()));
    let (events, receiver) = std::sync::mpsc::channel();
    let on_message = {
        let (inbound, shared) = (Arc::clone(&inbound), Arc::clone(&shared));
        move |bytes: &[u8], at_ns: u64| {
            if let Ok(mut state) = inbound.lock() {
                state.deliver(bytes, at_ns, &shared);
            }
        }
    };
    let inbound_key = link::data_key(ns, In::LEAF, In::TYPE_NAME);
    let link = link::open((ns, side), (&spec.endpoint, &spec.security, spec.lease), &inbound_key, &events, on_message)?;
    drop(events);
    let zid = link.session.zid().to_string();
    let out_key = link::data_key(ns, Out::LEAF, Out::TYPE_NAME);
    let publisher = link
        .session
        .declare_publisher(out_key.clone())
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .priority(zenoh::qos::Priority::RealTime)
        .express(true)
        .wait()
        .map_err(zenoh_error(format!("publishing on {out_key}")))?;
    // Zenoh sends nothing while no subscriber matches: what the relay takes then is dropped, and
    // counted as such (`dropped_no_peer`), not as forwarded.
    let matched = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&matched);
    publisher
        .matching_listener()
        .callback(move |m| flag.store(m.matching(), Ordering::Relaxed))
        .background()
        .wait()
        .map_err(zenoh_error(format!("watching who subscribes to {out_key}")))?;
    println!(
        "relay: {} side of namespace {ns}, domain {}, {} ({}); carrying {} out, {} in",
        side.local_role(),
        bridge::service::domain(),
        spec.endpoint,
        spec.security.name(),
        Out::TYPE_NAME,
        In::TYPE_NAME
    );
    let event_thread = {
        let (shared, inbound) = (Arc::clone(&shared), Arc::clone(&inbound));
        let mut t = EventThread::<In>::new(ns.clone(), side, shared, inbound, link.session.clone());
        std::thread::spawn(move || t.run(&receiver))
    };
    let mut outbound = RelayDirection { type_name: Out::TYPE_NAME.into(), ..RelayDirection::default() };
    let carried = carry_out::<Out>(spec, &tap, (&publisher, &matched), &shared, &mut outbound);
    // The link goes first: once its subscriber is undeclared no message comes in any more.
    drop(publisher);
    drop(link);
    shared.stop.store(true, Ordering::Relaxed);
    let mut s = event_thread.join().map_err(|_| RelayError::Thread("event thread panicked"))?;
    let failure = shared.failure.lock().ok().and_then(|mut f| f.take());
    let state = inbound.lock().map_err(|_| RelayError::Thread("inbound state was poisoned"))?;
    s.namespace = ns.to_string();
    s.domain = bridge::service::domain().as_str().to_string();
    s.side = side.local_role().to_string();
    s.transport = "zenoh".into();
    s.endpoint = spec.endpoint.to_string();
    s.security = spec.security.name().to_string();
    s.zid = Some(zid);
    s.pid = std::process::id();
    s.error = failure.or_else(|| carried.err().map(|e| error_chain(&e)));
    s.outbound = outbound;
    s.inbound = state.direction.clone();
    s.residence_ns = state.residence.percentiles();
    s.refused_handshakes = zenoh_link_tls::refused_handshakes();
    print_summary(&s);
    Ok(s)
}

/// Gaps in a sequence as received: a handshake starts a run (numbers start again).
#[derive(Default)]
struct Gaps {
    next: Option<u64>,
}

impl Gaps {
    /// The messages skipped before `m`.
    fn skipped<T: Carried>(&mut self, m: &T) -> u64 {
        if m.is_handshake() {
            self.next = None;
            return 0;
        }
        let seq = m.seq();
        let skipped = match self.next {
            Some(next) if seq > next => seq - next,
            _ => 0,
        };
        // The end-of-run marker's number is the run's count: it ends the sequence (and so does
        // the last number there is, which a peer may send).
        self.next = if m.ends_run() { None } else { seq.checked_add(1) };
        skipped
    }
}

/// The outbound direction, on this thread: the local peer's messages onto the link (nothing else
/// here, so that no registry listing delays a message).
fn carry_out<Out: Carried>(
    spec: &RelaySpec,
    tap: &Tap<Out>,
    (publisher, matched): (&zenoh::pubsub::Publisher<'_>, &AtomicBool),
    shared: &Shared,
    d: &mut RelayDirection,
) -> Result<(), RelayError> {
    let mut gaps = Gaps::default();
    let mut ended_at: Option<Instant> = None;
    while !shared.stop.load(Ordering::Relaxed) && !bridge::signal::termination_requested() {
        tap.wait(Duration::from_millis(10))?;
        while let Some(m) = tap.receive()? {
            d.received += 1;
            d.handshakes += u64::from(m.is_handshake());
            d.gaps = d.gaps.saturating_add(gaps.skipped(&m));
            if !matched.load(Ordering::Relaxed) {
                d.dropped_no_peer += 1;
            } else if publisher.put(to_bytes(&m)).wait().is_ok() {
                d.forwarded += 1;
                d.handshakes_forwarded += u64::from(m.is_handshake());
            } else {
                d.send_errors += 1;
            }
            if m.ends_run() {
                shared.ended.store(true, Ordering::Relaxed);
            }
        }
        if spec.exit_on_end && shared.ended.load(Ordering::Relaxed) {
            let at = *ended_at.get_or_insert_with(Instant::now);
            if at.elapsed() >= LINGER {
                break;
            }
        }
    }
    Ok(())
}

/// The inbound direction: the remote peer's stand-in and what was counted, shared by Zenoh's
/// delivering thread (each message) and the event thread (the stand-in's making and dropping).
struct InboundState<In: Carried> {
    stand_in: Option<StandIn<In>>,
    direction: RelayDirection,
    gaps: Gaps,
    residence: LatencyHistogram,
}

impl<In: Carried> InboundState<In> {
    fn new() -> Self {
        let direction = RelayDirection { type_name: In::TYPE_NAME.into(), ..RelayDirection::default() };
        Self { stand_in: None, direction, gaps: Gaps::default(), residence: LatencyHistogram::new() }
    }

    /// One message from the other relay, delivered by Zenoh at `at_ns`: published into the
    /// domain through the stand-in, or counted as dropped.
    fn deliver(&mut self, bytes: &[u8], at_ns: u64, shared: &Shared) {
        let d = &mut self.direction;
        d.received += 1;
        let Some(m) = from_bytes::<In>(bytes) else {
            d.malformed += 1;
            return;
        };
        if m.flags() & !In::KNOWN_FLAGS != 0 {
            d.refused += 1;
            return;
        }
        d.handshakes += u64::from(m.is_handshake());
        d.gaps = d.gaps.saturating_add(self.gaps.skipped(&m));
        let Some(stand_in) = &self.stand_in else {
            d.dropped_no_peer += 1;
            return;
        };
        match stand_in.publish(&m) {
            Ok(_) => {
                d.forwarded += 1;
                d.handshakes_forwarded += u64::from(m.is_handshake());
            }
            Err(_) => d.send_errors += 1,
        }
        self.residence.record(bridge::clock::now_ns().saturating_sub(at_ns));
        if m.ends_run() {
            shared.ended.store(true, Ordering::Relaxed);
        }
    }
}

fn print_summary(s: &RelaySummary) {
    for (name, d) in [("out", &s.outbound), ("in", &s.inbound)] {
        println!(
            "relay: {name:>3} {}: {} received, {} forwarded, {} handshakes, {} in gaps before the relay; dropped {} no peer, {} send errors, {} malformed, {} refused: {}",
            d.type_name,
            d.received,
            d.forwarded,
            d.handshakes,
            d.gaps,
            d.dropped_no_peer,
            d.send_errors,
            d.malformed,
            d.refused,
            if d.balanced() { "all accounted" } else { "NOT ACCOUNTED" }
        );
    }
    println!(
        "relay: residence p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; links {}, lost {}; TLS handshakes refused {}",
        s.residence_ns.p50 as f64 * 1e-3,
        s.residence_ns.p99 as f64 * 1e-3,
        s.residence_ns.max as f64 * 1e-3,
        s.links,
        s.link_losses,
        s.refused_handshakes
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shared() -> Shared {
        Shared { stop: AtomicBool::new(false), ended: AtomicBool::new(false), failure: Default::default() }
    }

    #[test]
    fn the_last_sequence_number_a_peer_may_send_ends_the_sequence_without_overflow() {
        let mut gaps = Gaps::default();
        let last = Command { seq: u64::MAX, ..Command::default() };
        assert_eq!(gaps.skipped(&Command { seq: u64::MAX - 2, ..Command::default() }), 0);
        assert_eq!(gaps.skipped(&last), 1);
        assert_eq!(gaps.skipped(&Command { seq: 0, ..Command::default() }), 0, "a new run starts");
        let mut state = InboundState::<Command>::new();
        state.deliver(bytemuck::bytes_of(&last), 0, &shared());
        assert_eq!((state.direction.received, state.direction.dropped_no_peer), (1, 1));
    }

    #[test]
    fn a_message_with_flags_its_type_does_not_define_is_refused_and_counted() {
        let mut state = InboundState::<Command>::new();
        let shared = shared();
        let bad = Command { flags: 1 << 31, ..Command::default() };
        state.deliver(bytemuck::bytes_of(&bad), 0, &shared);
        state.deliver(&[0u8; 7], 0, &shared);
        let sample = SensorSample { flags: bridge::sensor_flags::KNOWN + 1, ..SensorSample::default() };
        let mut samples = InboundState::<SensorSample>::new();
        samples.deliver(bytemuck::bytes_of(&sample), 0, &shared);
        let d = &state.direction;
        assert_eq!((d.received, d.refused, d.malformed, d.forwarded), (2, 1, 1, 0));
        assert!(d.balanced() && samples.direction.balanced());
        assert_eq!(samples.direction.refused, 1);
    }
}
