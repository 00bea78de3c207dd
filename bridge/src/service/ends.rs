//! The ends each process holds: the plant's, the controller's, an observer's, and a probe.

use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use super::{
    BridgeError, COMMAND_BUFFER, COMMAND_MAX_BUFFER, CONTROLLER_SENSOR_BUFFER, CommandService, Namespace,
    ReadyNotifier, SENSOR_MAX_BUFFER, SensorService, command_service, event_service, node, publish, sensor_service,
    service_name, transport, wait_event,
};
use crate::pacing::WaitMode;
use crate::sample::{Command, SensorSample, command_flags, sensor_flags};

/// The plant's end: publishes sensor samples, receives commands.
pub struct PlantEnd {
    node: Node<ipc::Service>,
    sensor_service: SensorService,
    command_service: CommandService,
    publisher: Publisher<ipc::Service, SensorSample, ()>,
    subscriber: Subscriber<ipc::Service, Command, ()>,
    ready: ReadyNotifier,
    listener: Option<Listener<ipc::Service>>,
}

impl PlantEnd {
    /// Opens (or creates) the namespace's services as the plant. In the `block` wait mode it also
    /// listens for the controller's command-ready events.
    pub fn open(ns: &Namespace, wait: WaitMode) -> Result<Self, BridgeError> {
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
        let ready =
            ReadyNotifier::new(event_service(&node, ns, "sensor_ready")?, "creating the sensor-ready notifier")?;
        let listener = if wait == WaitMode::Block {
            Some(
                event_service(&node, ns, "command_ready")?
                    .listener_builder()
                    .create()
                    .map_err(transport("creating the command-ready listener"))?,
            )
        } else {
            None
        };
        Ok(Self { node, sensor_service: sensor, command_service, publisher, subscriber, ready, listener })
    }

    /// The end's iceoryx2 node, for the services that live beside the loop's (live tuning's).
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// Whether a controller is connected (it publishes commands).
    pub fn controller_present(&self) -> bool {
        self.command_service.dynamic_config().number_of_publishers() > 0
    }

    /// How many of its samples' subscribers send no commands now (viz, recorders): the
    /// subscribers beyond the command publishers (a controller or a relay is one of each).
    pub fn observers(&self) -> usize {
        let subscribers = self.sensor_service.dynamic_config().number_of_subscribers();
        subscribers.saturating_sub(self.command_service.dynamic_config().number_of_publishers())
    }

    /// Publishes a sample into shared memory and wakes the listeners; returns how many
    /// subscribers it reached.
    #[inline]
    pub fn publish(&self, sample: &SensorSample) -> Result<usize, BridgeError> {
        let handshake = sample.flags & sensor_flags::HANDSHAKE != 0;
        publish(&self.publisher, &self.ready, sample, handshake, ("loaning a sensor sample", "sending a sensor sample"))
    }

    /// The next command, if one is waiting.
    #[inline]
    pub fn receive_command(&self) -> Result<Option<Command>, BridgeError> {
        Ok(self.subscriber.receive().map_err(transport("receiving a command"))?.map(|s| *s.payload()))
    }

    /// Blocks until a command-ready event or `timeout` (returns at once unless opened for `block`).
    pub fn wait_for_command(&self, timeout: Duration) -> Result<(), BridgeError> {
        match &self.listener {
            Some(l) => wait_event(l, timeout).map_err(transport("waiting for a command")),
            None => Ok(()),
        }
    }
}

/// The controller's end: receives sensor samples, publishes commands.
pub struct ControllerEnd {
    node: Node<ipc::Service>,
    sensor_service: SensorService,
    subscriber: Subscriber<ipc::Service, SensorSample, ()>,
    publisher: Publisher<ipc::Service, Command, ()>,
    ready: ReadyNotifier,
    listener: Option<Listener<ipc::Service>>,
}

impl ControllerEnd {
    /// Opens (or creates) the namespace's services as the controller. The sensor subscription
    /// exists before the command publisher, so a plant that sees the publisher can start.
    pub fn open(ns: &Namespace, wait: WaitMode) -> Result<Self, BridgeError> {
        let node = node(ns, "controller")?;
        let sensor_service = sensor_service(&node, ns)?;
        let command = command_service(&node, ns)?;
        let subscriber = sensor_service
            .subscriber_builder()
            .buffer_size(CONTROLLER_SENSOR_BUFFER)
            .create()
            .map_err(transport("subscribing to sensor samples"))?;
        let listener = if wait == WaitMode::Block {
            Some(
                event_service(&node, ns, "sensor_ready")?
                    .listener_builder()
                    .create()
                    .map_err(transport("creating the sensor-ready listener"))?,
            )
        } else {
            None
        };
        let ready =
            ReadyNotifier::new(event_service(&node, ns, "command_ready")?, "creating the command-ready notifier")?;
        let publisher = command.publisher_builder().create().map_err(transport(format!(
            "publishing on {} (is another controller running in namespace {ns}?)",
            ns.name("command")
        )))?;
        Ok(Self { node, sensor_service, subscriber, publisher, ready, listener })
    }

    /// The end's iceoryx2 node, for the services that live beside the loop's (live tuning's).
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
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
        let handshake = command.flags & command_flags::HANDSHAKE != 0;
        publish(&self.publisher, &self.ready, command, handshake, ("loaning a command", "sending a command"))
    }

    /// Blocks until a sensor-ready event or `timeout` (returns at once unless opened for `block`).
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
        let commands = command_service(&node, ns)?
            .subscriber_builder()
            .buffer_size(buffer.clamp(1, COMMAND_MAX_BUFFER))
            .create()
            .map_err(transport("subscribing to commands"))?;
        // The samples last: a launcher that sees the subscriber ([`SubscriberProbe`]) may start
        // the plant, which must not find a service half created.
        let sensors = sensor_service(&node, ns)?
            .subscriber_builder()
            .buffer_size(buffer.clamp(1, SENSOR_MAX_BUFFER))
            .create()
            .map_err(transport("subscribing to sensor samples"))?;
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
