//! `hil relay`: carries one namespace's loop between two domains (two hosts, or two domains of
//! one host) over Zenoh, so that plant and controller meet unchanged.
//!
//! On the plant's side it taps the sensor samples and stands in for the remote controller; on
//! the controller's side it taps the commands and stands in for the remote plant
//! ([`bridge::service::relay`]). Bytes travel as they are ([`link`]). Two threads: this one
//! carries the local peer's messages out (blocking on its ready event) and says whether the
//! local peer is alive; the inbound thread publishes what the other relay sends (blocking on the
//! queue that Zenoh's callbacks fill) and makes or drops the stand-in as the remote peer comes
//! and goes.

pub mod link;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use anyhow::{Result, anyhow};
use bridge::Namespace;
use bridge::latency::LatencyHistogram;
use bridge::sample::{Command, SensorSample, from_bytes, to_bytes};
use bridge::service::relay::{Carried, RelaySide, StandIn, Tap};
use bridge::service::{PeerState, peer_state};
use bridge::summary::{RelayDirection, RelaySummary};
use zenoh::Wait as _;

use link::{CallbackCounts, Endpoint, Inbound, Link, Queue};

/// What `hil relay` runs.
#[derive(Debug, Clone)]
pub struct RelaySpec {
    /// Namespace of the loop.
    pub namespace: Namespace,
    /// The side, or `None` to take the side of the first peer found in the domain.
    pub side: Option<RelaySide>,
    /// Where to meet the other relay.
    pub endpoint: Endpoint,
    /// Where to write the summary.
    pub summary: Option<PathBuf>,
    /// Exit once the plant's end-of-run marker has been carried (and the last answers with it).
    pub exit_on_end: bool,
    /// Capacity of the inbound queue, messages.
    pub queue: usize,
}

/// After the end-of-run marker, the time the relay keeps carrying late answers, and the time a
/// stand-in outlives its remote peer's token (data and liveliness travel apart in Zenoh, so the
/// last messages may land just after the token is gone).
const LINGER: Duration = Duration::from_millis(300);
/// How often the relay asks the node registry whether its local peer is alive.
const PEER_POLL: Duration = Duration::from_millis(100);

/// Runs the relay until SIGINT, SIGTERM or (with `exit_on_end`) the end of a run; returns its
/// summary (written to `spec.summary` too).
pub fn run(spec: &RelaySpec) -> Result<RelaySummary> {
    let side = match spec.side {
        Some(s) => s,
        None => match find_side(&spec.namespace)? {
            Some(s) => s,
            None => return Err(anyhow!("stopped before a plant or a controller appeared")),
        },
    };
    let start = Instant::now();
    let mut summary = match side {
        RelaySide::Plant => carry::<SensorSample, Command>(spec, side)?,
        RelaySide::Controller => carry::<Command, SensorSample>(spec, side)?,
    };
    summary.duration_s = start.elapsed().as_secs_f64();
    if let Some(p) = &spec.summary {
        bridge::files::write_json(p, &summary)?;
    }
    Ok(summary)
}

/// Waits for a plant or a controller in the domain: the relay serves its side.
fn find_side(ns: &Namespace) -> Result<Option<RelaySide>> {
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

fn carry<Out: Carried, In: Carried>(spec: &RelaySpec, side: RelaySide) -> Result<RelaySummary> {
    let ns = &spec.namespace;
    let tap = Tap::<Out>::open(ns)?;
    let (queue, receiver, counts) = Queue::new(spec.queue);
    let link = link::open(ns, side, &spec.endpoint, &link::data_key(ns, In::LEAF, In::TYPE_NAME), &queue)?;
    let out_key = link::data_key(ns, Out::LEAF, Out::TYPE_NAME);
    let publisher = link
        .session
        .declare_publisher(out_key.clone())
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .priority(zenoh::qos::Priority::RealTime)
        .express(true)
        .wait()
        .map_err(|e| anyhow!("publishing on {out_key}: {e}"))?;
    // Zenoh sends nothing while no subscriber matches: what the relay takes then is dropped, and
    // counted as such (`dropped_no_peer`), not as forwarded.
    let matched = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&matched);
    publisher
        .matching_listener()
        .callback(move |m| flag.store(m.matching(), Ordering::Relaxed))
        .background()
        .wait()
        .map_err(|e| anyhow!("watching who subscribes to {out_key}: {e}"))?;
    println!(
        "relay: {} side of namespace {ns}, domain {}, {}; carrying {} out, {} in",
        side.local_role(),
        bridge::service::domain(),
        spec.endpoint,
        Out::TYPE_NAME,
        In::TYPE_NAME
    );
    let shared =
        Arc::new(Shared { stop: AtomicBool::new(false), ended: AtomicBool::new(false), failure: Default::default() });
    let inbound = {
        let (ns, shared, counts) = (ns.clone(), Arc::clone(&shared), Arc::clone(&counts));
        let remote_role = side.other().local_role();
        std::thread::spawn(move || InboundThread::<In>::new(ns, remote_role, shared, counts).run(&receiver))
    };
    let mut outbound = RelayDirection { type_name: Out::TYPE_NAME.into(), ..RelayDirection::default() };
    let carried = carry_out::<Out>(spec, side, &tap, &link, (&publisher, &matched), &shared, &mut outbound);
    // The link goes first: once its subscriber is undeclared no callback counts a message in,
    // and the inbound thread drains what is queued before it stops.
    drop(publisher);
    drop(link);
    drop(queue);
    shared.stop.store(true, Ordering::Relaxed);
    let (inbound, residence) = inbound.join().map_err(|_| anyhow!("the inbound thread panicked"))?;
    let failure = shared.failure.lock().ok().and_then(|mut f| f.take());
    let mut s = RelaySummary {
        namespace: ns.to_string(),
        domain: bridge::service::domain().as_str().to_string(),
        side: side.local_role().to_string(),
        transport: "zenoh".into(),
        endpoint: spec.endpoint.to_string(),
        pid: std::process::id(),
        queue_capacity: spec.queue as u64,
        error: failure.or_else(|| carried.err().map(|e| format!("{e:#}"))),
        outbound,
        ..inbound
    };
    s.inbound.received = counts.received.load(Ordering::Relaxed);
    s.inbound.dropped_queue_full = counts.dropped_queue_full.load(Ordering::Relaxed);
    s.queue_max = counts.depth_max.load(Ordering::Relaxed);
    s.residence_ns = residence.percentiles();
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
        // The end-of-run marker's number is the run's count: it ends the sequence.
        self.next = if m.ends_run() { None } else { Some(seq + 1) };
        skipped
    }
}

/// The outbound direction, on this thread: the local peer's messages onto the link, and the
/// local peer's liveliness as a token.
fn carry_out<Out: Carried>(
    spec: &RelaySpec,
    side: RelaySide,
    tap: &Tap<Out>,
    link: &Link,
    (publisher, matched): (&zenoh::pubsub::Publisher<'_>, &AtomicBool),
    shared: &Shared,
    d: &mut RelayDirection,
) -> Result<()> {
    let mut gaps = Gaps::default();
    let mut peer_token = None;
    let mut last_poll: Option<Instant> = None;
    let mut ended_at: Option<Instant> = None;
    while !shared.stop.load(Ordering::Relaxed) && !bridge::signal::termination_requested() {
        tap.wait(Duration::from_millis(10))?;
        while let Some(m) = tap.receive()? {
            d.received += 1;
            d.handshakes += u64::from(m.is_handshake());
            d.gaps += gaps.skipped(&m);
            if !matched.load(Ordering::Relaxed) {
                d.dropped_no_peer += 1;
            } else if publisher.put(to_bytes(&m)).wait().is_ok() {
                d.forwarded += 1;
            } else {
                d.send_errors += 1;
            }
            if m.ends_run() {
                shared.ended.store(true, Ordering::Relaxed);
            }
        }
        if last_poll.is_none_or(|t| t.elapsed() >= PEER_POLL) {
            last_poll = Some(Instant::now());
            watch_local_peer(spec, side, link, &mut peer_token)?;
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

/// Declares the local peer's token while its node is alive, and undeclares it when it goes.
fn watch_local_peer(
    spec: &RelaySpec,
    side: RelaySide,
    link: &Link,
    token: &mut Option<zenoh::liveliness::LivelinessToken>,
) -> Result<()> {
    let role = side.local_role();
    let alive = peer_state(&spec.namespace, role)? == PeerState::Alive;
    if alive && token.is_none() {
        *token = Some(link::declare_peer(link, &spec.namespace, side)?);
        println!("relay: the local {role} is alive: told the other side");
    } else if !alive && token.is_some() {
        *token = None;
        println!("relay: the local {role} is gone: told the other side");
    }
    Ok(())
}

/// The inbound direction's thread and what it counts.
struct InboundThread<In: Carried> {
    ns: Namespace,
    remote_role: &'static str,
    shared: Arc<Shared>,
    counts: Arc<CallbackCounts>,
    stand_in: Option<StandIn<In>>,
    /// The remote peer's token went: the stand-in goes at this time.
    drop_at: Option<Instant>,
    gaps: Gaps,
    summary: RelaySummary,
    residence: LatencyHistogram,
}

impl<In: Carried> InboundThread<In> {
    fn new(ns: Namespace, remote_role: &'static str, shared: Arc<Shared>, counts: Arc<CallbackCounts>) -> Self {
        let mut summary = RelaySummary::default();
        summary.inbound.type_name = In::TYPE_NAME.into();
        Self {
            ns,
            remote_role,
            shared,
            counts,
            stand_in: None,
            drop_at: None,
            gaps: Gaps::default(),
            summary,
            residence: LatencyHistogram::new(),
        }
    }

    /// Runs until told to stop and the queue is empty; returns what it counted.
    fn run(mut self, receiver: &Receiver<Inbound>) -> (RelaySummary, LatencyHistogram) {
        loop {
            match receiver.recv_timeout(Duration::from_millis(10)) {
                Ok(event) => {
                    self.counts.depth.fetch_sub(1, Ordering::Relaxed);
                    self.handle(event);
                }
                Err(RecvTimeoutError::Timeout) if !self.shared.stop.load(Ordering::Relaxed) => {}
                Err(_) => break,
            }
            if self.drop_at.is_some_and(|t| Instant::now() >= t) {
                self.drop_at = None;
                if self.stand_in.take().is_some() {
                    self.summary.remote_peer_losses += 1;
                    println!("relay: the remote {} is gone: its stand-in is withdrawn", self.remote_role);
                }
            }
        }
        (self.summary, self.residence)
    }

    fn handle(&mut self, event: Inbound) {
        match event {
            Inbound::Message { bytes, len, at_ns } => self.deliver(&bytes[..len.min(bytes.len())], len, at_ns),
            Inbound::RemotePeer(true) => {
                self.drop_at = None;
                if self.stand_in.is_none() {
                    match StandIn::<In>::open(&self.ns, self.remote_role) {
                        Ok(s) => {
                            self.stand_in = Some(s);
                            self.summary.remote_peer_joins += 1;
                            println!("relay: the remote {} is alive: standing in for it", self.remote_role);
                        }
                        Err(e) => self.shared.fail(format!("cannot stand in for the remote {}: {e}", self.remote_role)),
                    }
                }
            }
            Inbound::RemotePeer(false) => {
                self.drop_at.get_or_insert_with(|| Instant::now() + LINGER);
            }
            Inbound::RemoteRelay(Ok(())) => {
                self.summary.links += 1;
                println!("relay: the other relay joined");
            }
            Inbound::RemoteRelay(Err(None)) => {
                self.summary.link_losses += 1;
                println!("relay: the link to the other relay is broken");
                self.drop_at.get_or_insert_with(|| Instant::now() + LINGER);
            }
            Inbound::RemoteRelay(Err(Some(theirs))) => self.shared.fail(format!(
                "the other relay carries {theirs}, this one {}, {}: refused",
                SensorSample::TYPE_NAME,
                Command::TYPE_NAME
            )),
        }
    }

    fn deliver(&mut self, bytes: &[u8], len: usize, at_ns: u64) {
        let d = &mut self.summary.inbound;
        let Some(m) = (len == size_of::<In>()).then(|| from_bytes::<In>(bytes)).flatten() else {
            d.malformed += 1;
            return;
        };
        d.handshakes += u64::from(m.is_handshake());
        d.gaps += self.gaps.skipped(&m);
        let Some(stand_in) = &self.stand_in else {
            d.dropped_no_peer += 1;
            return;
        };
        match stand_in.publish(&m) {
            Ok(_) => d.forwarded += 1,
            Err(_) => d.send_errors += 1,
        }
        self.residence.record(bridge::clock::now_ns().saturating_sub(at_ns));
        if m.ends_run() {
            self.shared.ended.store(true, Ordering::Relaxed);
        }
    }
}

fn print_summary(s: &RelaySummary) {
    for (name, d) in [("out", &s.outbound), ("in", &s.inbound)] {
        println!(
            "relay: {name:>3} {}: {} received, {} forwarded, {} handshakes, {} in gaps before the relay; dropped {} queue full, {} no peer, {} send errors, {} malformed: {}",
            d.type_name,
            d.received,
            d.forwarded,
            d.handshakes,
            d.gaps,
            d.dropped_queue_full,
            d.dropped_no_peer,
            d.send_errors,
            d.malformed,
            if d.balanced() { "all accounted" } else { "NOT ACCOUNTED" }
        );
    }
    println!(
        "relay: residence p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; queue max {} of {}; links {}, lost {}",
        s.residence_ns.p50 as f64 * 1e-3,
        s.residence_ns.p99 as f64 * 1e-3,
        s.residence_ns.max as f64 * 1e-3,
        s.queue_max,
        s.queue_capacity,
        s.links,
        s.link_losses
    );
}
