//! The iceoryx2 services of a namespace and the ends that plant, controller and observers hold.
//!
//! | service | pattern | payload | publishers | subscribers | buffer | overflow |
//! |---|---|---|---|---|---|---|
//! | `<ns>/sensor` | publish-subscribe | [`SensorSample`] | 1 (the plant) | 8 | up to 4096 per subscriber | safe overflow: the oldest is overwritten (subscribers count the gaps in `seq`) |
//! | `<ns>/command` | publish-subscribe | [`Command`] | 1 (the controller) | 4 | up to 4096 (the plant's: 64) | safe overflow (the plant counts the gaps in `seq`) |
//! | `<ns>/sensor_ready` | event | | the plant notifies after each sample | 4 listeners | | |
//! | `<ns>/command_ready` | event | | the controller notifies after each command | 4 listeners | | |
//! | `<ns>/parameter_changes` | publish-subscribe | [`crate::params::ParamReply`] (each change applied) | 2 (the owners) | 4 | 256 | safe overflow |
//! | `<ns>/parameters/controller`, `<ns>/parameters/plant` | request-response | [`crate::params::ParamRequest`] to [`crate::params::ParamReply`]s | 1 server (the owner) | 8 clients | 64 replies per request | |
//!
//! History is 0 on both: a late joiner sees only samples sent after it connected. The plant does
//! not start its clock before a controller has connected (the handshake), so no early sample is
//! lost. Whoever opens a service first creates it with these settings; every end here asks for
//! the same ones, and a foreign client that leaves them unset opens it too.
//!
//! Nodes are named `<ns>/plant`, `<ns>/controller`, `<ns>/viz`, `<ns>/relay` (a relay stands in
//! for a remote peer with a node of the peer's name, `bridge_runtime::relay`). Within the loop's
//! processes nothing outside this module, the parameter services and the relay's local side
//! (both in `bridge-runtime`, built on the service functions here) touches iceoryx2, so that the
//! transport can change (a Zenoh relay, say) without the plant or the controller noticing; the
//! bench's bare-iceoryx2 baseline (`hil stress --baseline`) is the one other user, on purpose.
//!
//! - [`domain`]: which iceoryx2 world (file prefix) the process lives in.
//! - [`ends`]: the plant's, the controller's and an observer's end, and a subscriber probe.

mod domain;
mod ends;

use std::borrow::Cow;
use std::time::Duration;

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::sample::{Command, SensorSample};

pub use domain::{Domain, config, domain, select_domain};
pub use ends::{ControllerEnd, Observer, PlantEnd, SubscriberProbe};

/// The namespace used when none is given.
pub const DEFAULT_NAMESPACE: &str = "resonant-eha";
/// The node name of a relay in its domain, `<ns>/relay` (`hil relay`, `bridge_runtime::relay`).
pub const RELAY_ROLE: &str = "relay";
/// Most clients of a parameter service at once (`hil tune`s, a scenario, Python).
pub const PARAM_MAX_CLIENTS: usize = 8;
/// Most requests a client has waiting for their replies.
pub const PARAM_MAX_ACTIVE_REQUESTS: usize = 16;
/// Most replies a request's client buffers: a LIST's, one per parameter.
pub const PARAM_MAX_REPLIES: usize = 64;
/// Most subscribers of `<ns>/parameter_changes` (the plant's recorder, viz, ...).
pub const PARAM_CHANGES_MAX_SUBSCRIBERS: usize = 4;
/// The subscriber buffer of `<ns>/parameter_changes`, changes.
pub const PARAM_CHANGES_BUFFER: usize = 256;
/// The owners that serve parameters (the leaf of each service's name).
pub const PARAM_OWNERS: [&str; 2] = ["controller", "plant"];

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
    /// The domain cannot be used.
    #[error("domain `{0}` is not valid: {1}")]
    Domain(String, &'static str),
    /// A service of the namespace exists with settings other than the contract's (iceoryx2 takes
    /// the settings an opener asks for as minimums, so it would have opened it).
    #[error(
        "service {service} was made with {setting} = {found}, the contract's is {expected}: stop the program that made it, or use another namespace"
    )]
    Contract {
        /// The service.
        service: String,
        /// The setting that differs.
        setting: &'static str,
        /// The contract's value.
        expected: String,
        /// The service's.
        found: String,
    },
    /// iceoryx2 refused something.
    #[error("{what}")]
    Transport {
        /// What was being done.
        what: Cow<'static, str>,
        /// iceoryx2's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// Maps an iceoryx2 error to ours. Nothing is allocated unless there is an error (the hot path
/// passes a `&'static str`).
pub fn transport<E: std::error::Error + Send + Sync + 'static>(
    what: impl Into<Cow<'static, str>>,
) -> impl FnOnce(E) -> BridgeError {
    move |e| BridgeError::Transport { what: what.into(), source: Box::new(e) }
}

/// A validated namespace: letters, digits, `-` and `_`, at most 64 characters (as text in
/// serde's formats, checked when read).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Namespace(String);

impl TryFrom<String> for Namespace {
    type Error = BridgeError;
    fn try_from(s: String) -> Result<Self, BridgeError> {
        Self::new(&s)
    }
}

impl From<Namespace> for String {
    fn from(n: Namespace) -> String {
        n.0
    }
}

impl schemars::JsonSchema for Namespace {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Namespace".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({ "type": "string", "pattern": "^[A-Za-z0-9_-]{1,64}$" })
    }
}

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

/// A node named `<ns>/<role>` in this process's domain, with iceoryx2's signal handling off.
pub fn node<S: Service>(ns: &Namespace, role: &str) -> Result<Node<S>, BridgeError> {
    let name = ns.name(role);
    let node_name = NodeName::new(&name).map_err(transport(format!("node name {name}")))?;
    // Our own SIGINT/SIGTERM handling (crate::signal) stops the loops cleanly.
    NodeBuilder::new()
        .config(config())
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(transport(format!("creating node {name}")))
}

/// The iceoryx2 name of a namespace's service, `<ns>/<leaf>`.
pub fn service_name(ns: &Namespace, leaf: &str) -> Result<ServiceName, BridgeError> {
    let name = ns.name(leaf);
    ServiceName::new(&name).map_err(transport(format!("service name {name}")))
}

type SensorService = publish_subscribe::PortFactory<ipc::Service, SensorSample, ()>;
type CommandService = publish_subscribe::PortFactory<ipc::Service, Command, ()>;

/// Opens (or creates) `<ns>/sensor` with the contract's settings, refusing one made otherwise.
pub fn sensor_service<S: Service>(
    node: &Node<S>,
    ns: &Namespace,
) -> Result<publish_subscribe::PortFactory<S, SensorSample, ()>, BridgeError> {
    let service = node
        .service_builder(&service_name(ns, "sensor")?)
        .publish_subscribe::<SensorSample>()
        .max_publishers(1)
        .max_subscribers(SENSOR_MAX_SUBSCRIBERS)
        .history_size(0)
        .subscriber_max_buffer_size(SENSOR_MAX_BUFFER)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(transport(format!("opening service {}", ns.name("sensor"))))?;
    check_pub_sub(&ns.name("sensor"), service.static_config(), SENSOR_MAX_SUBSCRIBERS, SENSOR_MAX_BUFFER)?;
    Ok(service)
}

/// The settings of a publish-subscribe service as found, against the contract's.
fn check_pub_sub(
    service: &str,
    found: &iceoryx2::service::static_config::publish_subscribe::StaticConfig,
    max_subscribers: usize,
    max_buffer: usize,
) -> Result<(), BridgeError> {
    let settings = [
        ("max_publishers", 1, found.max_publishers()),
        ("max_subscribers", max_subscribers, found.max_subscribers()),
        ("history_size", 0, found.history_size()),
        ("subscriber_max_buffer_size", max_buffer, found.subscriber_max_buffer_size()),
        ("safe_overflow", 1, usize::from(found.has_safe_overflow())),
    ];
    match settings.into_iter().find(|(_, expected, value)| expected != value) {
        Some((setting, expected, value)) => Err(BridgeError::Contract {
            service: service.to_string(),
            setting,
            expected: expected.to_string(),
            found: value.to_string(),
        }),
        None => Ok(()),
    }
}

/// Opens (or creates) `<ns>/command` with the contract's settings, refusing one made otherwise.
pub fn command_service<S: Service>(
    node: &Node<S>,
    ns: &Namespace,
) -> Result<publish_subscribe::PortFactory<S, Command, ()>, BridgeError> {
    let service = node
        .service_builder(&service_name(ns, "command")?)
        .publish_subscribe::<Command>()
        .max_publishers(1)
        .max_subscribers(COMMAND_MAX_SUBSCRIBERS)
        .history_size(0)
        .subscriber_max_buffer_size(COMMAND_MAX_BUFFER)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(transport(format!("opening service {}", ns.name("command"))))?;
    check_pub_sub(&ns.name("command"), service.static_config(), COMMAND_MAX_SUBSCRIBERS, COMMAND_MAX_BUFFER)?;
    Ok(service)
}

/// Opens (or creates) the event service `<ns>/<leaf>`, refusing one made with other settings.
pub fn event_service<S: Service>(
    node: &Node<S>,
    ns: &Namespace,
    leaf: &str,
) -> Result<event::PortFactory<S>, BridgeError> {
    let service = node
        .service_builder(&service_name(ns, leaf)?)
        .event()
        .max_listeners(EVENT_MAX_PORTS)
        .max_notifiers(EVENT_MAX_PORTS)
        .open_or_create()
        .map_err(transport(format!("opening service {}", ns.name(leaf))))?;
    let found = service.static_config();
    let settings = [("max_listeners", found.max_listeners()), ("max_notifiers", found.max_notifiers())];
    match settings.into_iter().find(|(_, value)| *value != EVENT_MAX_PORTS) {
        Some((setting, value)) => Err(BridgeError::Contract {
            service: ns.name(leaf),
            setting,
            expected: EVENT_MAX_PORTS.to_string(),
            found: value.to_string(),
        }),
        None => Ok(service),
    }
}

/// The notifier of a ready event (`sensor_ready`, `command_ready`): wakes blocked listeners.
/// Notifying costs ~100 ns even with nobody listening, and so does counting the listeners, so
/// the count is refreshed at every handshake message and every [`ReadyNotifier::REFRESH`]
/// calls: a peer that starts blocking later is woken within that many messages (it waits with a
/// timeout meanwhile).
pub struct ReadyNotifier<S: Service = ipc::Service> {
    service: event::PortFactory<S>,
    notifier: Notifier<S>,
    calls: std::cell::Cell<u32>,
    listeners: std::cell::Cell<bool>,
}

impl<S: Service> ReadyNotifier<S> {
    const REFRESH: u32 = 64;

    /// A notifier on `service`; `what` names the step in an error.
    pub fn new(service: event::PortFactory<S>, what: &'static str) -> Result<Self, BridgeError> {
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

/// Publishes a message into shared memory and wakes the ready event's listeners (`refresh`:
/// count them first); returns how many subscribers it reached. The one publish of every end;
/// `what` names the message in errors (`(loaning, sending)`).
#[inline]
pub fn publish<S: Service, T: std::fmt::Debug + ZeroCopySend + Copy + 'static>(
    publisher: &iceoryx2::port::publisher::Publisher<S, T, ()>,
    ready: &ReadyNotifier<S>,
    message: &T,
    refresh: bool,
    what: (&'static str, &'static str),
) -> Result<usize, BridgeError> {
    let sent = publisher
        .loan_uninit()
        .map_err(transport(what.0))?
        .write_payload(*message)
        .send()
        .map_err(transport(what.1))?;
    ready.wake(refresh)?;
    Ok(sent)
}

/// Waits for an event for at most `timeout`. iceoryx2 0.10 hands the timeout to `SO_RCVTIMEO` in
/// whole microseconds, where 0 means *forever*: a timeout under 1 µs only tries. A signal that
/// interrupts the wait (EINTR, which iceoryx2 reports as an error) is a wake-up: the caller looks
/// at its stop flag.
#[inline]
pub fn wait_event<S: Service>(listener: &Listener<S>, timeout: Duration) -> Result<(), ListenerWaitError> {
    // Bounded like every sleep: a signal that lands just before the wait is seen within
    // MAX_SLEEP_NS (callers wait again until their deadline).
    let timeout = timeout.min(Duration::from_nanos(crate::pacing::MAX_SLEEP_NS));
    let waited = if timeout < Duration::from_micros(1) {
        listener.try_wait(|_| {})
    } else {
        listener.timed_wait(|_| {}, timeout)
    };
    match waited {
        Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(e),
    }
}
