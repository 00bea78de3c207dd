//! `cargo bench -p plant --profile benches --bench tick`: time per plant tick with its RK4 substeps (4 at 10 kHz)
//! and without (one at 100 kHz), per substep, and the real-time factor, for the paper's
//! operating point with preload and a dynamic torque; its excitation a sine, or a timeline
//! (`plant run --timeline`: the same sine stepped to 18 Hz, chirped to 25 Hz and back, so that
//! its ticks fall in the chirp, the hardest case of the phasor a tick turns).

use std::hint::black_box;
use std::time::Instant;

use plant::{Excitation, Params, Plant};

fn main() {
    let params = Params::table3();
    for (rate_hz, timeline) in [(10_000.0, false), (10_000.0, true), (100_000.0, false), (100_000.0, true)] {
        let dt = 1.0 / rate_hz;
        let excitation = if timeline { stepped(dt) } else { Excitation::Sine { amplitude_m: 0.18e-3, freq_hz: 20.0 } };
        let mut plant = Plant::new(&params, excitation);
        let substeps = (dt / plant.max_substep_s()).ceil();
        // Warm up past the start transient.
        for _ in 0..20_000 {
            black_box(plant.step(1.0, dt));
        }
        let ticks = 2_000_000u32;
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let start = Instant::now();
            for i in 0..ticks / 5 {
                let demand = 1.0 + 0.6 * (f64::from(i) * 0.0126).sin();
                black_box(plant.step(black_box(demand), dt));
            }
            best = best.min(start.elapsed().as_secs_f64() / f64::from(ticks / 5));
        }
        println!(
            "plant tick at {:>6} Hz, {:8} ({} RK4 substeps): {:7.1} ns per tick, {:6.1} ns per substep, {:.2} % of the period, real-time factor {:.0}x",
            rate_hz,
            if timeline { "timeline" } else { "sine" },
            substeps,
            best * 1e9,
            best * 1e9 / substeps,
            100.0 * best / dt,
            dt / best
        );
    }
}

/// The sine of 20 Hz, 0.18 mm, stepped to 18 Hz at 0.5 s, chirped to 25 Hz over 300 s from 1 s
/// and stepped back to 20 Hz at 400 s: the bench's ticks fall in the chirp.
fn stepped(dt: f64) -> Excitation {
    let change = |at_s: f64, freq_hz: f64, ramp_s: f64| plant::timeline::Change {
        name: None,
        at_s,
        freq_hz: Some(freq_hz),
        amplitude_mm: None,
        ramp_s,
    };
    let changes = [change(0.5, 18.0, 0.0), change(1.0, 25.0, 300.0), change(400.0, 20.0, 0.0)];
    match plant::timeline::build(20.0, 0.18e-3, &changes, dt) {
        Ok(segments) => Excitation::Timeline { segments, names: vec![None; 3] },
        Err(e) => {
            eprintln!("the bench's timeline: {e}");
            std::process::exit(1)
        }
    }
}
