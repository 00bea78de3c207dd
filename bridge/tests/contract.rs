//! The contract enforced: a service of the namespace made by someone else with other settings
//! (iceoryx2 would open it, taking our settings as minimums) is refused with one line naming the
//! setting.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use bridge::pacing::WaitMode;
use bridge::{BridgeError, ControllerEnd, Namespace, PlantEnd, SensorSample};
use iceoryx2::prelude::*;

#[test]
fn a_sensor_service_made_with_two_publishers_is_refused_naming_the_setting() {
    bridge::service::init_logging();
    let ns = Namespace::new(&format!("contract-{}", std::process::id())).unwrap();
    // A stray program makes `<ns>/sensor` first, allowing a second publisher into the loop.
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let _stray = node
        .service_builder(&ServiceName::new(&ns.name("sensor")).unwrap())
        .publish_subscribe::<SensorSample>()
        .max_publishers(2)
        .max_subscribers(8)
        .history_size(0)
        .subscriber_max_buffer_size(4096)
        .enable_safe_overflow(true)
        .create()
        .unwrap();
    for opened in [PlantEnd::open(&ns, WaitMode::Spin).err(), ControllerEnd::open(&ns, WaitMode::Spin).err()] {
        match opened {
            Some(e @ BridgeError::Contract { setting: "max_publishers", .. }) => {
                let text = e.to_string();
                assert!(text.contains("max_publishers = 2") && text.contains("contract's is 1"), "{text}");
                assert_eq!(text.lines().count(), 1);
            }
            other => panic!("not refused for its max_publishers: {other:?}"),
        }
    }
}

/// The end that opens a namespace's services first: the plant's (it opens all four).
fn plant_refusal(ns: &Namespace) -> Option<BridgeError> {
    PlantEnd::open(ns, WaitMode::Spin).err()
}

#[test]
fn every_setting_of_the_contract_is_enforced_on_every_service() {
    bridge::service::init_logging();
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let stray = |ns: &Namespace, leaf: &str| ServiceName::new(&ns.name(leaf)).unwrap();
    // (what the stray program changed, the setting the refusal must name)
    let pub_sub =
        [("max_subscribers", 9, 1, 4096), ("history_size", 8, 1, 4096), ("subscriber_max_buffer_size", 8, 0, 8192)];
    for (i, (setting, subscribers, history, buffer)) in pub_sub.into_iter().enumerate() {
        let ns = Namespace::new(&format!("contract-ps-{}-{i}", std::process::id())).unwrap();
        let _stray = node
            .service_builder(&stray(&ns, "sensor"))
            .publish_subscribe::<SensorSample>()
            .max_publishers(1)
            .max_subscribers(subscribers)
            .history_size(history)
            .subscriber_max_buffer_size(buffer)
            .enable_safe_overflow(true)
            .create()
            .unwrap();
        match plant_refusal(&ns) {
            Some(e @ BridgeError::Contract { .. }) => {
                let text = e.to_string();
                assert!(text.contains(setting) && text.lines().count() == 1, "{setting}: {text}");
            }
            other => panic!("a sensor service with another {setting} was not refused: {other:?}"),
        }
    }
    for (i, (setting, listeners, notifiers)) in
        [("max_listeners", 8, 4), ("max_notifiers", 4, 8)].into_iter().enumerate()
    {
        let ns = Namespace::new(&format!("contract-ev-{}-{i}", std::process::id())).unwrap();
        let _stray = node
            .service_builder(&stray(&ns, "sensor_ready"))
            .event()
            .max_listeners(listeners)
            .max_notifiers(notifiers)
            .create()
            .unwrap();
        match plant_refusal(&ns) {
            Some(e @ BridgeError::Contract { .. }) => {
                let text = e.to_string();
                assert!(text.contains(setting) && text.contains("sensor_ready"), "{setting}: {text}");
            }
            other => panic!("an event service with another {setting} was not refused: {other:?}"),
        }
    }
}
