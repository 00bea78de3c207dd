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
