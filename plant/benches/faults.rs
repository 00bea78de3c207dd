//! `cargo bench -p plant --profile benches --bench faults`: what the fault-injection layer costs the plant's tick,
//! ns: the calls the loop makes at each tick (command path, sensor path, input-stall check)
//! with no scenario, with an empty one, and with a busy one.

use std::hint::black_box;
use std::time::Instant;

use bridge::{Channels, Command};
use bridge_runtime::latency::LatencyHistogram;
use plant::Params;
use plant::faults::{FaultFile, Faults};

/// One tick of the layer, as `PlantLoop` calls it.
#[inline(never)]
fn tick(faults: &mut Option<Faults>, k: u64, channels: &Channels, delays: &mut LatencyHistogram) -> f64 {
    let t = k as f64 * 1e-4;
    let arriving = Some(Command { seq: k, answers_seq: k, torque_demand_nm: 1.0, ..Command::default() });
    let (delivered, sent, withheld) = match faults {
        Some(f) => {
            let delivered = f.command_path().map_or(arriving, |p| p.pass(k, arriving, t, delays));
            (delivered, f.sensors(channels, t), f.withhold(t))
        }
        None => (arriving, *channels, false),
    };
    delivered.map_or(0.0, |c| c.torque_demand_nm) + sent.load_cell_force_n + f64::from(u8::from(withheld))
}

fn per_tick_ns(mut faults: Option<Faults>) -> f64 {
    let channels = Channels { load_cell_force_n: 120.0, p1_pa: 3e6, ..Channels::default() };
    let mut delays = LatencyHistogram::new();
    let ticks = 2_000_000u64;
    let mut best = f64::INFINITY;
    for round in 0..5 {
        let start = Instant::now();
        for k in round * ticks..(round + 1) * ticks {
            black_box(tick(&mut faults, black_box(k), black_box(&channels), &mut delays));
        }
        best = best.min(start.elapsed().as_secs_f64() * 1e9 / ticks as f64);
    }
    best
}

fn main() {
    let params = Params::table3();
    let busy = "seed = 3\n[command]\ndelay_ms = 2\njitter_ms = 0.5\ndrop = 0.01\nburst_enter = 0.001\n\
                duplicate = 0.01\nreorder = 0.01\n[sensors.load_cell_force_n]\nnoise = 5.0\nquantisation_bits = 12\n\
                saturation = [-5000.0, 5000.0]\n[sensors.p1_pa]\ndelay_ms = 1\nbias = 1e4\n\
                [[stall]]\nat_s = 1e6\nduration_s = 1\n";
    let faults = |text: &str| {
        let s = FaultFile::from_toml(text, "bench").ok()?;
        Faults::new(&s, "bench", &params, 10_000.0).ok()
    };
    println!("fault injection layer at 10 kHz, per tick (best of 5 x 2M ticks):");
    println!("  no scenario (plant run without --faults): {:6.1} ns", per_tick_ns(None));
    println!("  an empty scenario:                        {:6.1} ns", per_tick_ns(faults("seed = 1\n")));
    println!("  every command fault and two faulty sensors: {:4.1} ns", per_tick_ns(faults(busy)));
}
