//! `cargo bench -p bridge --profile benches`: costs of the bridge's primitives in one process (publish, receive,
//! notify), to see what a round trip is made of, against bare iceoryx2 publish-subscribe of the
//! same payloads (default settings but the buffers, as `hil stress`'s baseline). The
//! cross-process figures come from `hil stress`.

use std::hint::black_box;
use std::time::Instant;

use bridge::pacing::WaitMode;
use bridge::sample::{Command, SensorSample};
use bridge::{ControllerEnd, Namespace, PlantEnd, clock};
use iceoryx2::prelude::*;

fn per_op(n: u32, mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    for _ in 0..n {
        f();
    }
    start.elapsed().as_secs_f64() * 1e9 / f64::from(n)
}

fn main() {
    bridge::service::init_logging();
    let ns = Namespace::new(&format!("bench-{}", std::process::id())).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let (plant, controller) = match (PlantEnd::open(&ns, WaitMode::Spin), ControllerEnd::open(&ns, WaitMode::Spin)) {
        (Ok(p), Ok(c)) => (p, c),
        _ => {
            eprintln!("cannot open the bridge");
            std::process::exit(1)
        }
    };
    let n = 200_000;
    let now = per_op(n, || {
        black_box(clock::now_ns());
    });
    let round = per_op(n, || {
        let _ = plant.publish(&SensorSample::default());
        while let Ok(Some(s)) = controller.receive_sample() {
            black_box(s);
        }
        let _ = controller.send(&Command::default());
        while let Ok(Some(c)) = plant.receive_command() {
            black_box(c);
        }
    });
    let empty = per_op(n, || {
        let _ = black_box(plant.receive_command());
    });
    let bare = match bare_round_trip(&ns, n) {
        Ok(ns) => ns,
        Err(e) => {
            eprintln!("bare iceoryx2: {e}");
            std::process::exit(1)
        }
    };
    println!("clock::now_ns                                  {now:8.1} ns");
    println!("bridge: publish+receive both ways, 1 proc      {round:8.1} ns");
    println!("bare iceoryx2: publish+receive both ways       {bare:8.1} ns  (bridge x{:.2})", round / bare);
    println!("bridge: receive on an empty subscriber         {empty:8.1} ns");
}

/// The same round trip over bare iceoryx2 publish-subscribe, ns per round trip.
fn bare_round_trip(ns: &Namespace, n: u32) -> Result<f64, Box<dyn std::error::Error>> {
    let node = NodeBuilder::new()
        .name(&NodeName::new(&ns.name("bare"))?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()?;
    let sensor = node
        .service_builder(&ServiceName::new(&ns.name("bare/sensor"))?)
        .publish_subscribe::<SensorSample>()
        .subscriber_max_buffer_size(16)
        .open_or_create()?;
    let command = node
        .service_builder(&ServiceName::new(&ns.name("bare/command"))?)
        .publish_subscribe::<Command>()
        .subscriber_max_buffer_size(16)
        .open_or_create()?;
    let (sensor_out, sensor_in) =
        (sensor.publisher_builder().create()?, sensor.subscriber_builder().buffer_size(16).create()?);
    let (command_out, command_in) =
        (command.publisher_builder().create()?, command.subscriber_builder().buffer_size(16).create()?);
    Ok(per_op(n, || {
        if let Ok(s) = sensor_out.loan_uninit() {
            let _ = s.write_payload(SensorSample::default()).send();
        }
        while let Ok(Some(s)) = sensor_in.receive() {
            black_box(*s.payload());
        }
        if let Ok(c) = command_out.loan_uninit() {
            let _ = c.write_payload(Command::default()).send();
        }
        while let Ok(Some(c)) = command_in.receive() {
            black_box(*c.payload());
        }
    }))
}
