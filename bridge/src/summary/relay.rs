//! A relay's summary (`hil relay --summary`): what each direction carried and dropped.

use serde::{Deserialize, Serialize};

use super::Percentiles;

/// What `hil relay` writes: what it carried each way, what it dropped and why, and the link.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default)]
pub struct RelaySummary {
    /// Namespace of the services.
    pub namespace: String,
    /// The local domain (empty: iceoryx2's default).
    pub domain: String,
    /// `plant` or `controller`: the peer in the local domain.
    pub side: String,
    /// What carried the loop between the relays (`zenoh`).
    pub transport: String,
    /// The Zenoh endpoint, with `listen` or `connect`.
    pub endpoint: String,
    /// How the link was secured: `mtls` (both ends authenticated by the lab's CA, encrypted)
    /// or `plain` (a loopback address, or `--insecure`).
    pub security: String,
    /// The other relay as the link authenticated it: its certificate's name (`mtls`), or none.
    pub peer_identity: Option<String>,
    /// The other relay's Zenoh id, once it joined (as its token names it).
    pub peer_zid: Option<String>,
    /// This relay's own Zenoh id (its session's), once the link was opened.
    pub zid: Option<String>,
    /// Process id.
    pub pid: u32,
    /// Wall time, s.
    pub duration_s: f64,
    /// The local peer's messages, out to the remote relay.
    pub outbound: RelayDirection,
    /// The remote relay's messages, into the local domain.
    pub inbound: RelayDirection,
    /// Time an inbound message spent in this relay (from Zenoh's delivery to the local publish,
    /// on Zenoh's thread: the relay queues nothing), ns.
    pub residence_ns: Percentiles,
    /// Times the remote relay joined, and times the link to it was lost.
    pub links: u64,
    /// See `links`.
    pub link_losses: u64,
    /// TLS handshakes this relay's listener refused or saw time out (a certificate of another CA,
    /// none, a peer that does not speak TLS): nobody who failed them was let in.
    #[serde(default)]
    pub refused_handshakes: u64,
    /// Times the remote peer appeared (a stand-in was made for it), and went.
    pub remote_peer_joins: u64,
    /// See `remote_peer_joins`.
    pub remote_peer_losses: u64,
    /// Why the relay failed, when it did (the counts are those until then).
    pub error: Option<String>,
}

/// One direction of a relay. Every message it took is forwarded or dropped for one reason:
/// `received = forwarded + dropped_no_peer + send_errors + malformed + refused`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default)]
pub struct RelayDirection {
    /// The type carried, with its layout version.
    pub type_name: String,
    /// Messages taken (handshakes and the end-of-run marker included).
    pub received: u64,
    /// Handed on (put on the link, or published into the domain).
    pub forwarded: u64,
    /// Of `received`, handshake messages.
    pub handshakes: u64,
    /// Of `forwarded`, handshake messages (the link may lose a few of them while it comes up:
    /// they carry no data, and the plant repeats them until one is answered).
    pub handshakes_forwarded: u64,
    /// Gaps in the sequence as the relay received it: lost before it (the local subscription
    /// overflowed, or the link lost them), each gap counted by the messages it skips.
    pub gaps: u64,
    /// Dropped: no peer to hand them to (inbound before the remote peer's stand-in exists).
    pub dropped_no_peer: u64,
    /// Dropped: the link or the local transport refused them.
    pub send_errors: u64,
    /// Dropped: not the size of the type.
    pub malformed: u64,
    /// Dropped: the size of the type, but not a message its sender may send (flags the type
    /// does not define).
    pub refused: u64,
}

impl RelayDirection {
    /// Whether every message taken is forwarded or counted as dropped.
    pub fn balanced(&self) -> bool {
        self.received == self.forwarded + self.dropped_no_peer + self.send_errors + self.malformed + self.refused
    }
}
