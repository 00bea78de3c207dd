//! `cargo bench -p bridge`: costs of the bridge's primitives in one process (publish, receive,
//! notify), to see what a round trip is made of. The cross-process figures come from `hil stress`.

use std::hint::black_box;
use std::time::Instant;

use bridge::pacing::WaitMode;
use bridge::sample::{Command, SensorSample};
use bridge::{ControllerEnd, Namespace, PlantEnd, clock};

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
    println!("clock::now_ns                      {now:8.1} ns");
    println!("publish+receive both ways, 1 proc  {round:8.1} ns");
    println!("receive on an empty subscriber     {empty:8.1} ns");
}
