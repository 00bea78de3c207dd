//! `cargo bench -p plant --profile benches --bench tick`: time per plant tick with its RK4 substeps (4 at 10 kHz)
//! and without (one at 100 kHz), per substep, and the real-time factor, for the paper's
//! operating point with preload and a dynamic torque.

use std::hint::black_box;
use std::time::Instant;

use plant::{Excitation, Params, Plant};

fn main() {
    let params = Params::table3();
    for rate_hz in [10_000.0, 100_000.0] {
        let dt = 1.0 / rate_hz;
        let mut plant = Plant::new(&params, Excitation::Sine { amplitude_m: 0.18e-3, freq_hz: 20.0 });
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
            "plant tick at {:>6} Hz ({} RK4 substeps): {:7.1} ns per tick, {:6.1} ns per substep, {:.2} % of the period, real-time factor {:.0}x",
            rate_hz,
            substeps,
            best * 1e9,
            best * 1e9 / substeps,
            100.0 * best / dt,
            dt / best
        );
    }
}
