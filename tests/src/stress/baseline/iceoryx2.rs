//! The bare iceoryx2 baseline: publish-subscribe with default settings but the buffers, no
//! events, no checks.

use anyhow::{Context, Result};
use bridge::Namespace;
use bridge::sample::{Command, SensorSample};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use super::{PingSide, PongSide};

/// Bare iceoryx2 publish-subscribe, default settings but the buffers (no events, no checks).
pub struct Iceoryx2Side<
    Out: ZeroCopySend + Copy + std::fmt::Debug + 'static,
    In: ZeroCopySend + Copy + std::fmt::Debug + 'static,
> {
    _node: Node<ipc::Service>,
    publisher: Publisher<ipc::Service, Out, ()>,
    subscriber: Subscriber<ipc::Service, In, ()>,
}

impl<Out: ZeroCopySend + Copy + std::fmt::Debug + 'static, In: ZeroCopySend + Copy + std::fmt::Debug + 'static>
    Iceoryx2Side<Out, In>
{
    /// Opens `<ns>/bare/<out>` for sending and `<ns>/bare/<in>` for receiving.
    pub fn open(ns: &Namespace, role: &str, out: &str, input: &str) -> Result<Self> {
        let node = NodeBuilder::new()
            .name(&NodeName::new(&ns.name(role)).context("node name")?)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .context("creating a node")?;
        let open = |leaf: &str| ServiceName::new(&ns.name(&format!("bare/{leaf}"))).context("service name");
        let publisher = node
            .service_builder(&open(out)?)
            .publish_subscribe::<Out>()
            .subscriber_max_buffer_size(16)
            .open_or_create()
            .context("opening a bare service")?
            .publisher_builder()
            .create()
            .context("creating a bare publisher")?;
        let subscriber = node
            .service_builder(&open(input)?)
            .publish_subscribe::<In>()
            .subscriber_max_buffer_size(16)
            .open_or_create()
            .context("opening a bare service")?
            .subscriber_builder()
            .buffer_size(16)
            .create()
            .context("creating a bare subscriber")?;
        Ok(Self { _node: node, publisher, subscriber })
    }

    fn put(&self, v: &Out) -> Result<()> {
        self.publisher.loan_uninit().context("loan")?.write_payload(*v).send().context("send")?;
        Ok(())
    }

    fn take(&self) -> Result<Option<In>> {
        Ok(self.subscriber.receive().context("receive")?.map(|s| *s.payload()))
    }
}

impl PingSide for Iceoryx2Side<SensorSample, Command> {
    fn send(&mut self, s: &SensorSample) -> Result<()> {
        self.put(s)
    }
    fn receive(&mut self) -> Result<Option<Command>> {
        self.take()
    }
}

impl PongSide for Iceoryx2Side<Command, SensorSample> {
    fn receive(&mut self) -> Result<Option<SensorSample>> {
        self.take()
    }
    fn send(&mut self, c: &Command) -> Result<()> {
        self.put(c)
    }
}
