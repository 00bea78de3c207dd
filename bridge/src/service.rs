//! The iceoryx2 services of a namespace and the ends that plant, controller and observers hold.
//!
//! | service | pattern | payload | publishers | subscribers | buffer | overflow |
//! |---|---|---|---|---|---|---|
//! | `<ns>/sensor` | publish-subscribe | [`SensorSample`] | 1 (the plant) | 8 | up to 4096 per subscriber | safe overflow: the oldest is overwritten (subscribers count the gaps in `seq`) |
//! | `<ns>/command` | publish-subscribe | [`Command`] | 1 (the controller) | 4 | up to 4096 (the plant's: 64) | safe overflow (the plant counts the gaps in `seq`) |
//! | `<ns>/sensor_ready` | event | | the plant notifies after each sample | 4 listeners | | |
//! | `<ns>/command_ready` | event | | the controller notifies after each command | 4 listeners | | |
//!
//! History is 0 on both: a late joiner sees only samples sent after it connected. The plant does
//! not start its clock before a controller has connected (the handshake), so no early sample is
//! lost. Whoever opens a service first creates it with these settings; every end here asks for
//! the same ones, and a foreign client that leaves them unset opens it too.
//!
//! Nodes are named `<ns>/plant`, `<ns>/controller`, `<ns>/viz`. Nothing outside this module
//! touches iceoryx2, so that the transport can change (iceoryx2's Zenoh tunnel, say) without the
//! plant or the controller noticing.

use std::fmt::Debug;
use std::time::Duration;

use iceoryx2::node::NodeView;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use serde::Serialize;

use crate::sample::{Command, SensorSample, command_flags, sensor_flags};

/// The namespace used when none is given.
pub const DEFAULT_NAMESPACE: &str = "resonant-eha";
/// The environment variable that sets the namespace when no flag does.
pub const NAMESPACE_ENV: &str = "HIL_NAMESPACE";

/// Most subscribers of the sensor service (controller, viz, foreign clients).
pub const SENSOR_MAX_SUBSCRIBERS: usize = 8;
/// Largest subscriber buffer of the sensor service, samples.
pub const SENSOR_MAX_BUFFER: usize = 4096;
/// The controller's sensor buffer, samples: it always answers the newest and counts the rest.
pub const CONTROLLER_SENSOR_BUFFER: usize = 64;
/// Most subscribers of the command service (plant, viz, recorders).
pub const COMMAND_MAX_SUBSCRIBERS: usize = 4;
/// The plant's command buffer, commands.
pub const COMMAND_BUFFER: usize = 64;
/// Largest subscriber buffer of the command service, commands (observers drain rarely).
pub const COMMAND_MAX_BUFFER: usize = 4096;
/// Most listeners and notifiers of each event service.
pub const EVENT_MAX_PORTS: usize = 4;

/// A failure of the transport, said in one line.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// The namespace cannot name services.
    #[error("namespace `{0}` is not valid: {1}")]
    Namespace(String, &'static str),
    /// iceoryx2 refused something.
    #[error("{what}: {detail}")]
    Transport {
        /// What was being done.
        what: String,
        /// iceoryx2's error.
        detail: String,
    },
}

/// Maps an iceoryx2 error to ours. The text is converted only when there is an error: on the hot
/// path (`&'static str`) nothing is allocated.
fn transport<E: Debug, W: Into<String>>(what: W) -> impl FnOnce(E) -> BridgeError {
    move |e| BridgeError::Transport { what: what.into(), detail: format!("{e:?}") }
}

/// A validated namespace: letters, digits, `-` and `_`, at most 64 characters.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Namespace(String);

impl Namespace {
    /// Checks a namespace.
    pub fn new(name: &str) -> Result<Self, BridgeError> {
        if name.is_empty() || name.len() > 64 {
            return Err(BridgeError::Namespace(name.into(), "it must have 1 to 64 characters"));
        }
        if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            return Err(BridgeError::Namespace(name.into(), "use only letters, digits, '-' and '_'"));
        }
        Ok(Self(name.into()))
    }

    /// The namespace as text.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// The full name of a service or node of this namespace.
    pub fn name(&self, leaf: &str) -> String {
        format!("{}/{leaf}", self.0)
    }
}

impl std::fmt::Display for Namespace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Quietens iceoryx2's own log (it reports a missing config file at every start).
pub fn init_logging() {
    set_log_level(LogLevel::Error);
}

fn node(ns: &Namespace, role: &str) -> Result<Node<ipc::Service>, BridgeError> {
    let name = ns.name(role);
    let node_name = NodeName::new(&name).map_err(transport(format!("node name {name}")))?;
    // Our own SIGINT/SIGTERM handling (crate::signal) stops the loops cleanly.
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(transport(format!("creating node {name}")))
}

fn service_name(ns: &Namespace, leaf: &str) -> Result<ServiceName, BridgeError> {
    let name = ns.name(leaf);
    ServiceName::new(&name).map_err(transport(format!("service name {name}")))
}

type SensorService = publish_subscribe::PortFactory<ipc::Service, SensorSample, ()>;
type CommandService = publish_subscribe::PortFactory<ipc::Service, Command, ()>;

fn sensor_service(node: &Node<ipc::Service>, ns: &Namespace) -> Result<SensorService, BridgeError> {
    node.service_builder(&service_name(ns, "sensor")?)
        .publish_subscribe::<SensorSample>()
        .max_publishers(1)
        .max_subscribers(SENSOR_MAX_SUBSCRIBERS)
        .history_size(0)
        .subscriber_max_buffer_size(SENSOR_MAX_BUFFER)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(transport(format!("opening service {}", ns.name("sensor"))))
}

fn command_service(node: &Node<ipc::Service>, ns: &Namespace) -> Result<CommandService, BridgeError> {
    node.service_builder(&service_name(ns, "command")?)
        .publish_subscribe::<Command>()
        .max_publishers(1)
        .max_subscribers(COMMAND_MAX_SUBSCRIBERS)
        .history_size(0)
        .subscriber_max_buffer_size(COMMAND_MAX_BUFFER)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(transport(format!("opening service {}", ns.name("command"))))
}

fn event_service(
    node: &Node<ipc::Service>,
    ns: &Namespace,
    leaf: &str,
) -> Result<event::PortFactory<ipc::Service>, BridgeError> {
    node.service_builder(&service_name(ns, leaf)?)
        .event()
        .max_listeners(EVENT_MAX_PORTS)
        .max_notifiers(EVENT_MAX_PORTS)
        .open_or_create()
        .map_err(transport(format!("opening service {}", ns.name(leaf))))
}

/// Wakes blocked listeners of an event service. Notifying costs ~100 ns even with nobody
/// listening, and so does counting the listeners, so the count is refreshed at every handshake
/// message and every [`Waker::REFRESH`] calls: a peer that starts blocking later is woken within
/// that many messages (it waits with a timeout meanwhile).
struct Waker {
    service: event::PortFactory<ipc::Service>,
    notifier: Notifier<ipc::Service>,
    calls: std::cell::Cell<u32>,
    listeners: std::cell::Cell<bool>,
}

impl Waker {
    const REFRESH: u32 = 64;

    fn new(service: event::PortFactory<ipc::Service>, what: &'static str) -> Result<Self, BridgeError> {
        let notifier = service.notifier_builder().create().map_err(transport(what))?;
        let listeners = service.dynamic_config().number_of_listeners() > 0;
        Ok(Self { service, notifier, calls: 0.into(), listeners: listeners.into() })
    }

    /// Wakes the listeners; `refresh`: count them first.
    #[inline]
    fn wake(&self, refresh: bool) -> Result<(), BridgeError> {
        let calls = self.calls.get().wrapping_add(1);
        self.calls.set(calls);
        if refresh || calls.is_multiple_of(Self::REFRESH) {
            self.listeners.set(self.service.dynamic_config().number_of_listeners() > 0);
        }
        if self.listeners.get() {
            self.notifier.notify().map_err(transport("notifying a listener"))?;
        }
        Ok(())
    }
}

/// Waits for an event for at most `timeout`. iceoryx2 0.10 hands the timeout to `SO_RCVTIMEO` in
/// whole microseconds, where 0 means *forever*: a timeout under 1 µs only tries.
#[inline]
fn wait_event(listener: &Listener<ipc::Service>, timeout: Duration) -> Result<(), ListenerWaitError> {
    if timeout < Duration::from_micros(1) { listener.try_wait(|_| {}) } else { listener.timed_wait(|_| {}, timeout) }
        .map(|_| ())
}

/// The plant's end: publishes sensor samples, receives commands.
pub struct PlantEnd {
    _node: Node<ipc::Service>,
    command_service: CommandService,
    publisher: Publisher<ipc::Service, SensorSample, ()>,
    subscriber: Subscriber<ipc::Service, Command, ()>,
    waker: Waker,
    listener: Option<Listener<ipc::Service>>,
}

impl PlantEnd {
    /// Opens (or creates) the namespace's services as the plant. `wakeups`: also listen for the
    /// controller's command-ready events (the `block` wait mode).
    pub fn open(ns: &Namespace, wakeups: bool) -> Result<Self, BridgeError> {
        let node = node(ns, "plant")?;
        let sensor = sensor_service(&node, ns)?;
        let command_service = command_service(&node, ns)?;
        let publisher = sensor.publisher_builder().create().map_err(transport(format!(
            "publishing on {} (is another plant running in namespace {ns}?)",
            ns.name("sensor")
        )))?;
        let subscriber = command_service
            .subscriber_builder()
            .buffer_size(COMMAND_BUFFER)
            .create()
            .map_err(transport("subscribing to commands"))?;
        let waker = Waker::new(event_service(&node, ns, "sensor_ready")?, "creating the sensor-ready notifier")?;
        let listener = if wakeups {
            Some(
                event_service(&node, ns, "command_ready")?
                    .listener_builder()
                    .create()
                    .map_err(transport("creating the command-ready listener"))?,
            )
        } else {
            None
        };
        Ok(Self { _node: node, command_service, publisher, subscriber, waker, listener })
    }

    /// Whether a controller is connected (it publishes commands).
    pub fn controller_present(&self) -> bool {
        self.command_service.dynamic_config().number_of_publishers() > 0
    }

    /// Publishes a sample into shared memory and wakes the listeners; returns how many
    /// subscribers it reached.
    #[inline]
    pub fn publish(&self, sample: &SensorSample) -> Result<usize, BridgeError> {
        let sent = self
            .publisher
            .loan_uninit()
            .map_err(transport("loaning a sensor sample"))?
            .write_payload(*sample)
            .send()
            .map_err(transport("sending a sensor sample"))?;
        self.waker.wake(sample.flags & sensor_flags::HANDSHAKE != 0)?;
        Ok(sent)
    }

    /// The next command, if one is waiting.
    #[inline]
    pub fn receive_command(&self) -> Result<Option<Command>, BridgeError> {
        Ok(self.subscriber.receive().map_err(transport("receiving a command"))?.map(|s| *s.payload()))
    }

    /// Blocks until a command-ready event or `timeout` (returns at once without `wakeups`).
    pub fn wait_for_command(&self, timeout: Duration) -> Result<(), BridgeError> {
        match &self.listener {
            Some(l) => wait_event(l, timeout).map_err(transport("waiting for a command")),
            None => Ok(()),
        }
    }
}

/// The controller's end: receives sensor samples, publishes commands.
pub struct ControllerEnd {
    _node: Node<ipc::Service>,
    sensor_service: SensorService,
    subscriber: Subscriber<ipc::Service, SensorSample, ()>,
    publisher: Publisher<ipc::Service, Command, ()>,
    waker: Waker,
    listener: Option<Listener<ipc::Service>>,
}

impl ControllerEnd {
    /// Opens (or creates) the namespace's services as the controller. The sensor subscription
    /// exists before the command publisher, so a plant that sees the publisher can start.
    pub fn open(ns: &Namespace, wakeups: bool) -> Result<Self, BridgeError> {
        let node = node(ns, "controller")?;
        let sensor_service = sensor_service(&node, ns)?;
        let command = command_service(&node, ns)?;
        let subscriber = sensor_service
            .subscriber_builder()
            .buffer_size(CONTROLLER_SENSOR_BUFFER)
            .create()
            .map_err(transport("subscribing to sensor samples"))?;
        let listener = if wakeups {
            Some(
                event_service(&node, ns, "sensor_ready")?
                    .listener_builder()
                    .create()
                    .map_err(transport("creating the sensor-ready listener"))?,
            )
        } else {
            None
        };
        let waker = Waker::new(event_service(&node, ns, "command_ready")?, "creating the command-ready notifier")?;
        let publisher = command.publisher_builder().create().map_err(transport(format!(
            "publishing on {} (is another controller running in namespace {ns}?)",
            ns.name("command")
        )))?;
        Ok(Self { _node: node, sensor_service, subscriber, publisher, waker, listener })
    }

    /// Whether a plant is connected (it publishes samples).
    pub fn plant_present(&self) -> bool {
        self.sensor_service.dynamic_config().number_of_publishers() > 0
    }

    /// The next sensor sample, if one is waiting.
    #[inline]
    pub fn receive_sample(&self) -> Result<Option<SensorSample>, BridgeError> {
        Ok(self.subscriber.receive().map_err(transport("receiving a sensor sample"))?.map(|s| *s.payload()))
    }

    /// Publishes a command into shared memory and wakes the listeners.
    #[inline]
    pub fn send(&self, command: &Command) -> Result<usize, BridgeError> {
        let sent = self
            .publisher
            .loan_uninit()
            .map_err(transport("loaning a command"))?
            .write_payload(*command)
            .send()
            .map_err(transport("sending a command"))?;
        self.waker.wake(command.flags & command_flags::HANDSHAKE != 0)?;
        Ok(sent)
    }

    /// Blocks until a sensor-ready event or `timeout` (returns at once without `wakeups`).
    pub fn wait_for_sample(&self, timeout: Duration) -> Result<(), BridgeError> {
        match &self.listener {
            Some(l) => wait_event(l, timeout).map_err(transport("waiting for a sensor sample")),
            None => Ok(()),
        }
    }
}

/// An extra subscriber to both directions (viz, recorders, foreign clients): nobody waits for it.
pub struct Observer {
    _node: Node<ipc::Service>,
    sensors: Subscriber<ipc::Service, SensorSample, ()>,
    commands: Subscriber<ipc::Service, Command, ()>,
}

impl Observer {
    /// Opens the namespace's services as the observer `role` (its node name), with a sensor
    /// buffer of `buffer` samples (at most [`SENSOR_MAX_BUFFER`]).
    pub fn open(ns: &Namespace, role: &str, buffer: usize) -> Result<Self, BridgeError> {
        let node = node(ns, role)?;
        let sensors = sensor_service(&node, ns)?
            .subscriber_builder()
            .buffer_size(buffer.clamp(1, SENSOR_MAX_BUFFER))
            .create()
            .map_err(transport("subscribing to sensor samples"))?;
        let commands = command_service(&node, ns)?
            .subscriber_builder()
            .buffer_size(buffer.clamp(1, COMMAND_MAX_BUFFER))
            .create()
            .map_err(transport("subscribing to commands"))?;
        Ok(Self { _node: node, sensors, commands })
    }

    /// The next sensor sample, if one is waiting.
    pub fn receive_sample(&self) -> Result<Option<SensorSample>, BridgeError> {
        Ok(self.sensors.receive().map_err(transport("receiving a sensor sample"))?.map(|s| *s.payload()))
    }

    /// The next command, if one is waiting.
    pub fn receive_command(&self) -> Result<Option<Command>, BridgeError> {
        Ok(self.commands.receive().map_err(transport("receiving a command"))?.map(|s| *s.payload()))
    }
}

/// Watches how many subscribers a namespace's sensor service has (a launcher waits with it for
/// an observer to be subscribed before it starts the plant, or before it counts its effect).
pub struct SubscriberProbe {
    node: Node<ipc::Service>,
    ns: Namespace,
}

impl SubscriberProbe {
    /// A probe of its own node, `<ns>/probe`.
    pub fn new(ns: &Namespace) -> Result<Self, BridgeError> {
        Ok(Self { node: node(ns, "probe")?, ns: ns.clone() })
    }

    /// Subscribers of `<ns>/sensor` now (0 while the service does not exist).
    pub fn sensor_subscribers(&self) -> Result<usize, BridgeError> {
        use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;
        match self.node.service_builder(&service_name(&self.ns, "sensor")?).publish_subscribe::<SensorSample>().open() {
            Ok(service) => Ok(service.dynamic_config().number_of_subscribers()),
            Err(PublishSubscribeOpenError::DoesNotExist) => Ok(0),
            Err(e) => Err(transport(format!("opening service {}", self.ns.name("sensor")))(e)),
        }
    }
}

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
    /// starts), `inaccessible` or `undefined`.
    pub state: String,
}

/// The services of a namespace.
pub fn list_services(ns: &Namespace) -> Result<Vec<ServiceInfo>, BridgeError> {
    let prefix = ns.name("");
    let mut out = Vec::new();
    ipc::Service::list(Config::global_config(), |details| {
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
    let prefix = ns.name("");
    let mut out = Vec::new();
    Node::<ipc::Service>::list(Config::global_config(), |state| {
        let (details, label) = match &state {
            NodeState::Alive(v) => (v.details().clone(), "alive"),
            NodeState::Dead(v) => (v.details().clone(), "dead"),
            NodeState::Inaccessible(_) => (None, "inaccessible"),
            NodeState::Undefined(_) => (None, "undefined"),
        };
        if let Some(d) = details {
            let name = d.name().as_str().to_string();
            if name.starts_with(&prefix) {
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
/// node would at its creation. Returns the names and pids of the nodes removed.
pub fn remove_dead_nodes(ns: &Namespace) -> Result<Vec<NodeInfo>, BridgeError> {
    let prefix = ns.name("");
    let mut removed = Vec::new();
    Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = state
            && let Some(d) = view.details().clone()
        {
            let name = d.name().as_str().to_string();
            if name.starts_with(&prefix) && view.try_remove_stale_resources().is_ok() {
                removed.push(NodeInfo { name, pid: d.process_id().value(), state: "removed".into() });
            }
        }
        CallbackProgression::Continue
    })
    .map_err(transport("listing nodes"))?;
    Ok(removed)
}
