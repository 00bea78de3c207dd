//! The excitation timeline (issue #21) with the real plant process: each change takes effect at
//! the tick the timeline names, the plant logs that tick, and the period log carries the
//! amplitude each period ran at.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::f64::consts::TAU;
use std::time::Duration;

use bridge::pacing::WaitMode;
use bridge::sample::Command;
use bridge::summary::PlantSummary;
use bridge::{ControllerEnd, Namespace};
use bridge_runtime::periods::PeriodRecord;
use common::*;

/// The tick of the amplitude step below: 0.2503 s at 1 kHz is past tick 250's start, so the
/// first boundary after it, tick 251.
const STEP_TICK: u64 = 251;

#[test]
fn an_amplitude_step_shows_first_in_the_sample_of_the_tick_the_timeline_names() {
    bridge::service::init_logging();
    let dir = scratch("timeline-tick");
    let ns = namespace("timeline-tick");
    let timeline = dir.join("timeline.toml");
    std::fs::write(&timeline, "[[change]]\nname = \"half\"\nat_s = 0.2503\namplitude_mm = 0.09\n").unwrap();
    // The test is the controller, in lock-step: it sees every sample the plant sends.
    let end = ControllerEnd::open(&Namespace::new(&ns).unwrap(), WaitMode::Spin).unwrap();
    let (log, pj) = (dir.join("plant.log"), dir.join("plant.json"));
    let (t_arg, pj_arg, out) = (timeline.to_str().unwrap(), pj.to_str().unwrap(), dir.to_str().unwrap());
    let args = [
        "run",
        "--namespace",
        &ns,
        "--lockstep",
        "--rate-hz",
        "1000",
        "--duration-s",
        "0.6",
        "--settle-s",
        "0",
        "--freq-hz",
        "20",
        "--amplitude-mm",
        "0.18",
        "--timeline",
        t_arg,
        "--summary",
        pj_arg,
        "--out",
        out,
    ];
    let mut plant = spawn("plant", &args, &log);
    let mut x = Vec::new();
    serve_lockstep(&end, Duration::from_secs(30), |s| {
        assert_eq!(s.seq, x.len() as u64, "samples in order, none missing");
        x.push((s.sim_time_s, s.channels.test_machine_position_m));
        vec![Command { answers_seq: s.seq, seq: s.seq, torque_demand_nm: 1.0, ..Command::default() }]
    });
    assert_eq!(wait(&mut plant, Duration::from_secs(10), &log), 0);
    assert_eq!(x.len(), 600);
    // Where the samples leave the sine they started on, and join the one they end on.
    let sine = |a_mm: f64, t: f64| a_mm * 1e-3 * (TAU * 20.0 * t).sin();
    let off = |a_mm: f64, (t, x): (f64, f64)| (x - sine(a_mm, t)).abs() > 1e-12;
    let first_changed = x.iter().position(|&s| off(0.18, s)).unwrap() as u64;
    let last_unchanged = x.iter().rposition(|&s| off(0.09, s)).unwrap() as u64;
    assert_eq!(
        (first_changed, last_unchanged + 1),
        (STEP_TICK, STEP_TICK),
        "the samples change at tick {first_changed}"
    );
    let p: PlantSummary = bridge_runtime::files::read_json(&pj).unwrap();
    let logged: Vec<_> = p.timeline.iter().map(|c| (c.change, c.name.as_deref(), c.tick)).collect();
    assert_eq!(logged, [(1, Some("half"), STEP_TICK)], "{:?}", p.timeline);
    assert!((p.timeline[0].at_s - STEP_TICK as f64 * 1e-3).abs() < 1e-12);
    // The period log: each period's amplitude, and no tick in the safe state or refused.
    let periods = PeriodRecord::read_csv(&dir.join(PeriodRecord::FILE)).unwrap();
    let amplitudes: Vec<f64> = periods.iter().map(|r| r.amplitude_mm).collect();
    assert!(amplitudes.iter().all(|&a| a == 0.18 || a == 0.09) && amplitudes.contains(&0.09), "{amplitudes:?}");
    assert!(periods.iter().all(|r| r.safe_ticks + r.rejected_commands + r.missed_ticks == 0), "{periods:?}");
    assert!(periods.iter().all(|r| (r.torque_rms_nm - 1.0).abs() < 1e-9 && r.torque_peak_nm == 1.0), "{periods:?}");
}
