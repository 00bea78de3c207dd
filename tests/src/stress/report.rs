//! The table `hil stress` prints.

use super::{StressReport, VIZ_SETTLE_S};

/// The table `hil stress` prints.
pub fn print(r: &StressReport) {
    let m = &r.machine;
    println!(
        "machine: {} CPUs, {}, kernel {}; wait {}, load {}, {} s per trial, median of {} trial(s)",
        m.cpus,
        m.cpu_model,
        m.kernel,
        r.wait,
        r.load,
        r.duration_s,
        r.rows.first().map_or(0, |row| row.trials)
    );
    if let Some(cmd) = &r.controller_cmd {
        println!("controller under test: `{cmd}`");
    }
    if let Some(fmu) = &r.controller_fmu {
        println!("controller under test: the FMU {}", fmu.display());
    }
    println!(
        "{:>8} {:<9} {:>9} {:>7} {:>7} {:>9} {:>8} {:>8} {:>9} {:>9} {:>9}",
        "rate_hz",
        "loop",
        "cycles",
        "misses",
        "stalled",
        "miss_rate",
        "p50_us",
        "p99_us",
        "p99.9_us",
        "p99.99_us",
        "max_us"
    );
    let us = |ns: u64| ns as f64 * 1e-3;
    for row in &r.rows {
        let p = &row.round_trip;
        println!(
            "{:>8} {:<9} {:>9} {:>7} {:>7} {:>9.2e} {:>8.2} {:>8.2} {:>9.2} {:>9.2} {:>9.2}",
            row.rate_hz,
            row.transport,
            row.cycles,
            row.misses,
            row.stalled_ticks,
            row.miss_rate,
            us(p.p50),
            us(p.p99),
            us(p.p999),
            us(p.p9999),
            us(p.max)
        );
    }
    for q in &r.ratios {
        println!(
            "{:>8} Hz: bridge/iceoryx2 p50 x{:.2}, p99 x{:.2}; bridge/raw p50 x{:.2}; miss rate bridge - raw {:+.2e}",
            q.rate_hz,
            q.p50_bridge_over_iceoryx2,
            q.p99_bridge_over_iceoryx2,
            q.p50_bridge_over_raw,
            q.miss_rate_bridge_minus_raw
        );
    }
    print_fmu_beside_native(r);
    for v in &r.viz_effect {
        print_viz_effect(v);
    }
    for v in &r.record_effect {
        print_record_effect(v);
    }
    print_lockstep(r);
}

/// Lock-step's speed, its ceiling and its limit, and where it ran.
fn print_lockstep(r: &StressReport) {
    let Some(s) = r.lockstep_steps_per_s else { return };
    let cpu = |c: Option<usize>| c.map_or_else(|| "unpinned".to_string(), |c| format!("CPU {c}"));
    let pins = format!("plant {}, controller {}", cpu(r.lockstep_plant_cpu), cpu(r.lockstep_controller_cpu));
    match r.lockstep_ceiling_per_s {
        Some(c) => println!(
            "lock-step across the processes ({pins}): {s:.0} steps/s, {:.0} % of a bare iceoryx2 back-to-back ping-pong of the same payloads ({c:.0} round trips/s)",
            100.0 * s / c
        ),
        None => println!("lock-step across the processes ({pins}): {s:.0} steps/s"),
    }
    if let (Some(limit), Some(rt), Some(p), Some(l)) =
        (r.lockstep_limit_per_s, r.lockstep_round_trip_ns, r.lockstep_plant_step_ns, r.lockstep_law_step_ns)
    {
        println!(
            "lock-step's limit: 1 / (round trip {rt:.0} ns + plant step {p:.0} ns + law step {l:.0} ns) = {limit:.0} steps/s; lock-step at {:.0} % of it (bookkeeping {:.0} ns a step)",
            100.0 * s / limit,
            1e9 / s - 1e9 / limit
        );
    }
}

/// One rate's viz windows.
fn print_viz_effect(v: &super::VizEffect) {
    let w = &v.windows;
    println!(
        "{:>8} Hz, one run, viz ({}) attached in {} windows of {} s and detached in {} (first {VIZ_SETTLE_S} s after each switch not counted):",
        v.rate_hz, v.viz_priority, w.windows_on, w.window_s, w.windows_off
    );
    let tail = format!("viz received {} samples, lost {}", v.viz_samples_received, v.viz_samples_lost);
    print_windows(w, &tail);
}

/// One rate's recorded windows.
fn print_record_effect(v: &super::RecordEffect) {
    let w = &v.windows;
    println!(
        "{:>8} Hz, one run, recorded in {} windows of {} s and not in {} (first {VIZ_SETTLE_S} s after each switch not counted):",
        v.rate_hz, w.windows_on, w.window_s, w.windows_off
    );
    let mut tail = format!(
        "recorded {} samples and {} commands, lost {}",
        v.recorded_samples, v.recorded_commands, v.recording_lost
    );
    if let Some(cpu_s) = v.recorder_cpu_s {
        let recorded_s = w.windows_on as f64 * w.window_s;
        tail += &format!("; the recorder's thread {:.1} ms of CPU a recorded second", cpu_s / recorded_s * 1e3);
    }
    print_windows(w, &tail);
}

/// Both arms, their ratios and the noise floor, then `tail`.
fn print_windows(w: &super::WindowedEffect, tail: &str) {
    let us = |ns: u64| ns as f64 * 1e-3;
    for row in [&w.off, &w.on] {
        println!(
            "           {:<10} {:>8} ticks {:>6} misses ({:.2e}), round trip p50 {:.2} µs, p99 {:.2} µs, p99.9 {:.2} µs",
            row.transport,
            row.cycles,
            row.misses,
            row.miss_rate,
            us(row.round_trip.p50),
            us(row.round_trip.p99),
            us(row.round_trip.p999)
        );
    }
    println!(
        "           on / off: miss rate x{:.2} (90 % interval {:.2}-{:.2}), p99 x{:.2} ({:.2}-{:.2}); noise floor (off / off): x{:.2}, x{:.2}; {tail}",
        w.miss_rate_ratio,
        w.miss_rate_ratio_ci90[0],
        w.miss_rate_ratio_ci90[1],
        w.p99_ratio,
        w.p99_ratio_ci90[0],
        w.p99_ratio_ci90[1],
        w.noise_floor_miss_rate_ratio,
        w.noise_floor_p99_ratio,
    );
}

/// Beside an FMU under test: its rows against our native law's, rate by rate.
fn print_fmu_beside_native(r: &StressReport) {
    let us = |ns: Option<u64>| ns.map_or_else(|| "-".to_string(), |n| format!("{:.2}", n as f64 * 1e-3));
    for fmu in r.rows.iter().filter(|row| row.transport == "bridge" && r.controller_fmu.is_some()) {
        let Some(native) = r.rows.iter().find(|n| n.transport == "native" && n.rate_hz == fmu.rate_hz) else {
            continue;
        };
        println!(
            "{:>8} Hz: the FMU's step {} us p50 against our native law's {} us; round trip p50 {} / {} us; misses {} / {}",
            fmu.rate_hz,
            us(fmu.controller_compute_p50_ns),
            us(native.controller_compute_p50_ns),
            us(Some(fmu.round_trip.p50)),
            us(Some(native.round_trip.p50)),
            fmu.misses,
            native.misses
        );
    }
}
