//! The relay's event thread: the link's and the remote peer's comings and goings, and the
//! local peer's liveliness told to the other side as a token.

use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::link::{self, Event};
use super::local::{Carried, RelaySide, StandIn};
use super::{InboundState, LINGER, PEER_POLL, RelayError, Shared};
use crate::registry::{PeerState, peer_state};
use bridge::Namespace;
use bridge::sample::{Command, SensorSample};
use bridge::summary::{RelaySummary, error_chain};

/// The event thread: the link's and the remote peer's comings and goings, and the local peer's
/// liveliness told to the other side as a token.
pub(super) struct EventThread<In: Carried> {
    ns: Namespace,
    side: RelaySide,
    remote_role: &'static str,
    shared: Arc<Shared>,
    inbound: Arc<Mutex<InboundState<In>>>,
    session: zenoh::Session,
    /// The local peer's token, while its node is alive.
    peer_token: Option<zenoh::liveliness::LivelinessToken>,
    last_poll: Option<Instant>,
    /// The remote peer's token went: the stand-in goes at this time.
    drop_at: Option<Instant>,
    summary: RelaySummary,
}

impl<In: Carried> EventThread<In> {
    pub(super) fn new(
        ns: Namespace,
        side: RelaySide,
        shared: Arc<Shared>,
        inbound: Arc<Mutex<InboundState<In>>>,
        session: zenoh::Session,
    ) -> Self {
        let remote_role = side.other().local_role();
        let (peer_token, last_poll, drop_at, summary) = (None, None, None, RelaySummary::default());
        Self { ns, side, remote_role, shared, inbound, session, peer_token, last_poll, drop_at, summary }
    }

    /// Runs until told to stop; returns the link's counts (in a summary to be completed).
    pub(super) fn run(&mut self, events: &Receiver<Event>) -> RelaySummary {
        loop {
            if self.last_poll.is_none_or(|t| t.elapsed() >= PEER_POLL) {
                self.last_poll = Some(Instant::now());
                if let Err(e) = self.watch_local_peer() {
                    self.shared.fail(error_chain(&e));
                }
            }
            match events.recv_timeout(Duration::from_millis(10)) {
                Ok(event) => self.handle(event),
                Err(RecvTimeoutError::Timeout) if !self.shared.stop.load(Ordering::Relaxed) => {}
                Err(_) => break,
            }
            if self.drop_at.is_some_and(|t| Instant::now() >= t) {
                self.drop_at = None;
                let dropped = self.inbound.lock().ok().and_then(|mut s| s.stand_in.take());
                if dropped.is_some() {
                    self.summary.remote_peer_losses += 1;
                    println!("relay: the remote {} is gone: its stand-in is withdrawn", self.remote_role);
                }
            }
        }
        std::mem::take(&mut self.summary)
    }

    /// Declares the local peer's token while its node is alive, and undeclares it when it goes.
    fn watch_local_peer(&mut self) -> Result<(), RelayError> {
        let role = self.side.local_role();
        let alive = peer_state(&self.ns, role)? == PeerState::Alive;
        if alive && self.peer_token.is_none() {
            self.peer_token = Some(link::declare_peer(&self.session, &self.ns, self.side)?);
            println!("relay: the local {role} is alive: told the other side");
        } else if !alive && self.peer_token.is_some() {
            self.peer_token = None;
            println!("relay: the local {role} is gone: told the other side");
        }
        Ok(())
    }

    /// Reads the other relay's identity off its own link (the one of the Zenoh id its token
    /// names): its certificate's name (TLS). Another session the link let in (a lab's other
    /// certificate, which the access control keeps out of the loop) is not taken for it. A
    /// token that names no id (an earlier release's relay) is matched only when one link is up.
    fn identify_peer(&mut self, zid: Option<&str>) {
        use zenoh::Wait as _;
        // Zenoh's low-latency transport reads its links on the runtime's handle.
        let _runtime = zenoh_runtime::ZRuntime::Application.enter();
        let links: Vec<_> = self.session.info().links().wait().collect();
        let theirs = match zid {
            Some(z) => links.iter().find(|l| l.zid().to_string() == z),
            None if links.len() == 1 => links.first(),
            None => None,
        };
        self.summary.peer_zid = zid.map(str::to_string).or_else(|| theirs.map(|l| l.zid().to_string()));
        self.summary.peer_identity = theirs.and_then(|l| l.auth_identifier()).map(str::to_string);
    }

    fn handle(&mut self, event: Event) {
        match event {
            Event::RemotePeer(true) => {
                self.drop_at = None;
                let Ok(mut state) = self.inbound.lock() else { return };
                if state.stand_in.is_none() {
                    match StandIn::<In>::open(&self.ns, self.remote_role) {
                        Ok(s) => {
                            state.stand_in = Some(s);
                            self.summary.remote_peer_joins += 1;
                            println!("relay: the remote {} is alive: standing in for it", self.remote_role);
                        }
                        Err(e) => self.shared.fail(format!("cannot stand in for the remote {}: {e}", self.remote_role)),
                    }
                }
            }
            Event::RemotePeer(false) => {
                self.drop_at.get_or_insert_with(|| Instant::now() + LINGER);
            }
            Event::RemoteRelay(Ok(zid)) => {
                self.summary.links += 1;
                self.identify_peer(zid.as_deref());
                let who = self.summary.peer_identity.as_deref().unwrap_or("not authenticated");
                println!("relay: the other relay joined ({who})");
            }
            Event::RemoteRelay(Err(None)) => {
                self.summary.link_losses += 1;
                println!("relay: the link to the other relay is broken");
                self.drop_at.get_or_insert_with(|| Instant::now() + LINGER);
            }
            Event::RemoteRelay(Err(Some(theirs))) => self.shared.fail(format!(
                "the other relay carries {theirs}, this one {}, {}: refused",
                SensorSample::TYPE_NAME,
                Command::TYPE_NAME
            )),
        }
    }
}
