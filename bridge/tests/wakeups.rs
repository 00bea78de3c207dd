//! The `block` wait mode's events: timeouts end, and a peer that starts listening after its
//! notifier exists is woken from the handshake on.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use std::sync::mpsc;
use std::time::{Duration, Instant};

use bridge::pacing::WaitMode;
use bridge::sample::{Command, SensorSample, command_flags, sensor_flags};
use bridge::{ControllerEnd, Namespace, PlantEnd};

fn namespace(test: &str) -> Namespace {
    bridge::service::init_logging();
    Namespace::new(&format!("wake-{test}-{}", std::process::id())).unwrap()
}

/// Runs `f` in a thread and fails if it has not returned within `limit`.
fn within(limit: Duration, f: impl FnOnce() + Send + 'static) {
    let (done, finished) = mpsc::channel();
    std::thread::spawn(move || {
        f();
        let _ = done.send(());
    });
    assert!(finished.recv_timeout(limit).is_ok(), "still waiting after {limit:?}");
}

#[test]
fn waits_shorter_than_a_microsecond_return() {
    // iceoryx2 0.10 turns a timeout under 1 µs into SO_RCVTIMEO 0, which blocks forever.
    within(Duration::from_secs(10), || {
        let ns = namespace("short");
        let plant = PlantEnd::open(&ns, WaitMode::Block).unwrap();
        let controller = ControllerEnd::open(&ns, WaitMode::Block).unwrap();
        for ns in [0, 1, 500, 999, 1_000, 20_000] {
            plant.wait_for_command(Duration::from_nanos(ns)).unwrap();
            controller.wait_for_sample(Duration::from_nanos(ns)).unwrap();
        }
    });
}

#[test]
fn a_listener_that_joins_after_the_notifier_is_woken_from_the_handshake_on() {
    within(Duration::from_secs(20), || {
        let ns = namespace("late");
        // The controller's command notifier exists before the plant listens for it.
        let controller = ControllerEnd::open(&ns, WaitMode::Block).unwrap();
        let plant = PlantEnd::open(&ns, WaitMode::Block).unwrap();
        plant.publish(&SensorSample { flags: sensor_flags::HANDSHAKE, ..SensorSample::default() }).unwrap();
        controller.send(&Command { flags: command_flags::HANDSHAKE, ..Command::default() }).unwrap();
        // Drain the handshake answer and its wake-up.
        while plant.receive_command().unwrap().is_some() {}
        plant.wait_for_command(Duration::from_millis(1)).unwrap();
        // The next command's wake-up must be waiting: a wait of up to 5 s returns at once.
        controller.send(&Command { seq: 0, ..Command::default() }).unwrap();
        let start = Instant::now();
        plant.wait_for_command(Duration::from_secs(5)).unwrap();
        let waited = start.elapsed();
        assert!(plant.receive_command().unwrap().is_some());
        assert!(waited < Duration::from_secs(4), "woken only by the timeout, after {waited:?}");
    });
}
