//! Measured, not guessed: a plant tick, the force measure and the fault layer allocate nothing
//! (counted per thread).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use bridge_runtime::alloc_count::{Counting, allocations_in};
use plant::measure::Harmonic;
use plant::{Excitation, Params, Plant};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_tick_allocates_nothing() {
    let mut p = Params::table3();
    p.sensors.load_cell_noise_n = 1.0;
    p.sensors.resolver_quantisation = true;
    p.relief.enabled = true;
    let mut plant = Plant::new(&p, Excitation::Sine { amplitude_m: 0.18e-3, freq_hz: 20.0 });
    let mut force = Harmonic::new(20.0);
    let ((), allocations) = allocations_in(|| {
        for _ in 0..20_000 {
            let out = plant.step(1.0, 1e-4);
            force.push(out.sim_time_s, out.channels.load_cell_force_n);
        }
    });
    assert_eq!(allocations, 0);
    assert!(force.summary().rms > 0.0);
}

#[test]
fn the_fault_layer_allocates_nothing_per_tick() {
    use bridge_runtime::latency::LatencyHistogram;
    use plant::faults::{FaultFile, Faults};
    let text = "[command]\ndelay_ms = 2\njitter_ms = 0.5\ndrop = 0.01\nburst_enter = 0.01\nduplicate = 0.05\n\
                reorder = 0.05\n[sensors.load_cell_force_n]\nnoise = 5.0\ndelay_ticks = 3\nquantisation_bits = 12\n\
                saturation = [-5000.0, 5000.0]\ndropout = 0.01\n[[stall]]\nat_s = 0.5\nduration_s = 0.1\n";
    let scenario = FaultFile::from_toml(text, "test").unwrap();
    let mut faults = Faults::new(&scenario, "test", &Params::table3(), 10_000.0).unwrap();
    let mut delays = LatencyHistogram::new();
    let channels = bridge::Channels { load_cell_force_n: 100.0, ..bridge::Channels::default() };
    let (delivered, allocations) = allocations_in(|| {
        let mut delivered = 0u64;
        for k in 1..20_000u64 {
            let t = k as f64 * 1e-4;
            let c = bridge::Command { seq: k, answers_seq: k - 1, torque_demand_nm: 1.0, ..bridge::Command::default() };
            let path = faults.command_path();
            delivered += u64::from(path.map_or(Some(c), |p| p.pass(k, Some(c), t, &mut delays)).is_some());
            let read = faults.sensors(&channels, t);
            assert!(read.load_cell_force_n.is_finite());
            faults.withhold(t);
        }
        delivered
    });
    assert_eq!(allocations, 0);
    assert!(delivered > 10_000 && faults.withheld() == 1000, "{delivered} {}", faults.withheld());
}
