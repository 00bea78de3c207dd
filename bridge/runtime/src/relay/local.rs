//! The local side of a relay (`hil relay`): a tap on the direction that leaves the domain, and a
//! stand-in for the remote peer in the direction that enters it.
//!
//! The stand-in's node is named as the peer it stands for (`<ns>/controller` in the plant's
//! domain, `<ns>/plant` in the controller's), and it exists exactly while the remote peer is
//! alive: so the plant's watchdog and the controller's silence check read "gone" and "dead" from
//! the node registry as they would on one host. The relay's own node is `<ns>/relay`.

use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::publish_subscribe;

use bridge::sample::{Command, SensorSample, command_flags, sensor_flags};
use bridge::service::{
    BridgeError, COMMAND_MAX_BUFFER, Namespace, RELAY_ROLE, ReadyNotifier, SENSOR_MAX_BUFFER, command_service,
    event_service, node, publish, sensor_service, transport, wait_event,
};

/// The side of a relayed loop a relay serves: the domain that holds the plant, or the
/// controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RelaySide {
    /// The plant's domain: sensor samples leave, commands enter.
    Plant,
    /// The controller's domain: commands leave, sensor samples enter.
    Controller,
}

impl RelaySide {
    /// The role of the peer in this domain (`plant` or `controller`).
    pub fn local_role(self) -> &'static str {
        match self {
            Self::Plant => "plant",
            Self::Controller => "controller",
        }
    }

    /// The other side.
    pub fn other(self) -> Self {
        match self {
            Self::Plant => Self::Controller,
            Self::Controller => Self::Plant,
        }
    }
}

/// A message a relay carries: a sensor sample or a command.
pub trait Carried: Copy + Default + bytemuck::Pod + ZeroCopySend + std::fmt::Debug + 'static {
    /// Its service's leaf name (`sensor`, `command`).
    const LEAF: &'static str;
    /// The leaf of the event its publisher raises (`sensor_ready`, `command_ready`).
    const READY_LEAF: &'static str;
    /// Its type name with the layout version.
    const TYPE_NAME: &'static str;
    /// Largest subscriber buffer of its service.
    const MAX_BUFFER: usize;
    /// Every flag its type defines: a message with another bit set is refused.
    const KNOWN_FLAGS: u32;
    /// Opens its service with the contract's settings.
    fn service<S: Service>(
        node: &Node<S>,
        ns: &Namespace,
    ) -> Result<publish_subscribe::PortFactory<S, Self, ()>, BridgeError>;
    /// A handshake message (no place in the sequence).
    fn is_handshake(&self) -> bool;
    /// The plant's end-of-run marker.
    fn ends_run(&self) -> bool;
    /// Its number in the sender's sequence.
    fn seq(&self) -> u64;
    /// Its flags.
    fn flags(&self) -> u32;
}

impl Carried for SensorSample {
    const LEAF: &'static str = "sensor";
    const READY_LEAF: &'static str = "sensor_ready";
    const TYPE_NAME: &'static str = SensorSample::TYPE_NAME;
    const MAX_BUFFER: usize = SENSOR_MAX_BUFFER;
    const KNOWN_FLAGS: u32 = sensor_flags::KNOWN;
    fn service<S: Service>(
        node: &Node<S>,
        ns: &Namespace,
    ) -> Result<publish_subscribe::PortFactory<S, Self, ()>, BridgeError> {
        sensor_service(node, ns)
    }
    fn is_handshake(&self) -> bool {
        self.flags & sensor_flags::HANDSHAKE != 0
    }
    fn ends_run(&self) -> bool {
        self.flags & sensor_flags::END_OF_RUN != 0
    }
    fn seq(&self) -> u64 {
        self.seq
    }
    fn flags(&self) -> u32 {
        self.flags
    }
}

impl Carried for Command {
    const LEAF: &'static str = "command";
    const READY_LEAF: &'static str = "command_ready";
    const TYPE_NAME: &'static str = Command::TYPE_NAME;
    const MAX_BUFFER: usize = COMMAND_MAX_BUFFER;
    const KNOWN_FLAGS: u32 = command_flags::KNOWN;
    fn service<S: Service>(
        node: &Node<S>,
        ns: &Namespace,
    ) -> Result<publish_subscribe::PortFactory<S, Self, ()>, BridgeError> {
        command_service(node, ns)
    }
    fn is_handshake(&self) -> bool {
        self.flags & command_flags::HANDSHAKE != 0
    }
    fn ends_run(&self) -> bool {
        false
    }
    fn seq(&self) -> u64 {
        self.seq
    }
    fn flags(&self) -> u32 {
        self.flags
    }
}

/// The relay's tap: what the local peer publishes, as it leaves the domain (with the largest
/// buffer the contract allows, and a listener so that the relay can block).
pub struct Tap<T: Carried> {
    _node: Node<ipc::Service>,
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
}

impl<T: Carried> Tap<T> {
    /// Subscribes as `<ns>/relay`.
    pub fn open(ns: &Namespace) -> Result<Self, BridgeError> {
        let node = node(ns, RELAY_ROLE)?;
        let subscriber = T::service(&node, ns)?
            .subscriber_builder()
            .buffer_size(T::MAX_BUFFER)
            .create()
            .map_err(transport(format!("subscribing to {}", ns.name(T::LEAF))))?;
        let listener = event_service(&node, ns, T::READY_LEAF)?
            .listener_builder()
            .create()
            .map_err(transport(format!("listening on {}", ns.name(T::READY_LEAF))))?;
        Ok(Self { _node: node, subscriber, listener })
    }

    /// The next message, if one is waiting.
    pub fn receive(&self) -> Result<Option<T>, BridgeError> {
        Ok(self.subscriber.receive().map_err(transport("receiving from the local peer"))?.map(|s| *s.payload()))
    }

    /// Blocks until the local peer raises its ready event, or `timeout`.
    pub fn wait(&self, timeout: Duration) -> Result<(), BridgeError> {
        wait_event(&self.listener, timeout).map_err(transport("waiting for the local peer"))
    }
}

/// The remote peer's stand-in: a node named as the peer, publishing what the peer publishes and
/// raising its ready event. Its ports are iceoryx2's thread-safe variant of the same IPC
/// service (the same shared memory; only the ports' own locking differs), so that a relay can
/// publish from the thread its network delivers on.
pub struct StandIn<T: Carried> {
    _node: Node<ipc_threadsafe::Service>,
    publisher: Publisher<ipc_threadsafe::Service, T, ()>,
    ready: ReadyNotifier<ipc_threadsafe::Service>,
}

impl<T: Carried> StandIn<T> {
    /// Stands in for `<ns>/<role>`; fails while a real one publishes in this domain.
    pub fn open(ns: &Namespace, role: &str) -> Result<Self, BridgeError> {
        let node = node(ns, role)?;
        let publisher = T::service(&node, ns)?.publisher_builder().create().map_err(transport(format!(
            "publishing on {} for the remote {role} (does a local {role} run in this domain?)",
            ns.name(T::LEAF)
        )))?;
        let ready = ReadyNotifier::new(event_service(&node, ns, T::READY_LEAF)?, "creating a ready notifier")?;
        Ok(Self { _node: node, publisher, ready })
    }

    /// Publishes a message into shared memory and wakes the listeners; returns how many
    /// subscribers it reached.
    pub fn publish(&self, message: &T) -> Result<usize, BridgeError> {
        let what = ("loaning a relayed message", "sending a relayed message");
        publish(&self.publisher, &self.ready, message, message.is_handshake(), what)
    }
}
