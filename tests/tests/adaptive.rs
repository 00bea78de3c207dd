//! The controller's modes against the plant model, in one process (the controller issue):
//! convergence, tracking, limits and refusal of bad samples.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use bridge::command_flags;
use controller::{AdaptiveConfig, Controller, Mode};
use hil::reference::{LoopSpec, closed_loop, closed_loop_through};
use plant::measure::Harmonic;
use plant::sim::{SimSpec, search_cancelling_torque};
use plant::{Excitation, Params};

const X: f64 = 0.18e-3;
const RATE: f64 = 10_000.0;

fn spring(p: &Params) -> f64 {
    p.flex_plate.stiffness_n_per_m * X
}

/// The force's fundamental and RMS over whole periods from `from_s` to `to_s`.
fn force_between(p: &Params, e: Excitation, mode: Mode, f: f64, from_s: f64, to_s: f64) -> (f64, f64, Controller) {
    let mut h = Harmonic::new(f);
    let n = ((to_s - from_s) * f).floor() / f;
    let c = closed_loop(p, e, mode, RATE, (to_s * RATE) as u64, 0.0, |s, _| {
        if s.sim_time_s > from_s && s.sim_time_s <= from_s + n + 1e-9 {
            h.push(s.sim_time_s, s.channels.load_cell_force_n);
        }
    });
    let s = h.summary();
    (s.fundamental_amplitude, s.rms, c)
}

fn db(ratio: f64) -> f64 {
    20.0 * ratio.log10()
}

#[test]
fn adaptive_converges_from_cold_within_2_s_from_10_to_25_hz() {
    let p = Params::table3();
    for f in [10.0, 15.0, 20.0, 25.0] {
        let e = Excitation::Sine { amplitude_m: X, freq_hz: f };
        let (fund, rms, c) = force_between(&p, e, Mode::Adaptive(AdaptiveConfig::default()), f, 2.0, 3.0);
        let below = db(spring(&p) / fund);
        assert!(below >= 40.0, "{f} Hz: fundamental only {below:.1} dB below k·X after 2 s");
        let st = c.adaptive_state().unwrap();
        assert!((st.freq_hz - f).abs() < 0.01 * f, "{f} Hz estimated as {}", st.freq_hz);
        if f == 10.0 || f == 20.0 {
            assert!(spring(&p) / std::f64::consts::SQRT_2 / rms >= 4.0, "{f} Hz: RMS {rms}");
        }
    }
}

#[test]
fn adaptive_and_the_papers_search_agree() {
    let p = Params::table3();
    for f in [10.0, 20.0] {
        let spec = SimSpec { mean_torque_nm: 1.0, ..SimSpec::paper(f) };
        let search = search_cancelling_torque(&p, &spec, 1e-4);
        let e = Excitation::Sine { amplitude_m: X, freq_hz: f };
        let c = closed_loop(&p, e, Mode::Adaptive(AdaptiveConfig::default()), RATE, 40_000, 0.0, |_, _| {});
        let tau = c.adaptive_state().unwrap().tau;
        let (amp, phase) = (tau.norm(), tau.arg().to_degrees());
        assert!(
            (amp - search.torque_amplitude_nm).abs() <= 0.03 * search.torque_amplitude_nm,
            "{f} Hz: {amp} vs {search:?}"
        );
        assert!((phase - search.torque_phase_deg).abs() <= 2.0, "{f} Hz: {phase}° vs {}°", search.torque_phase_deg);
    }
}

#[test]
fn adaptive_tracks_a_step_from_20_to_18_hz_within_2_s() {
    let p = Params::table3();
    let e = Excitation::SineStep { amplitude_m: X, freq_hz: 20.0, then_hz: 18.0, at_s: 3.0 };
    // Two seconds after the step, one second of 18 Hz periods.
    let (fund, _, c) = force_between(&p, e, Mode::Adaptive(AdaptiveConfig::default()), 18.0, 5.0, 6.0);
    assert!(db(spring(&p) / fund) >= 20.0, "{:.1} dB", db(spring(&p) / fund));
    assert!((c.adaptive_state().unwrap().freq_hz - 18.0).abs() < 0.05);
}

#[test]
fn adaptive_respects_the_drive_limits_and_stays_bounded() {
    // 1 mm at 10 Hz asks for about 5 N·m of dynamic torque: beyond the drive's rating.
    let p = Params::table3();
    let cfg = AdaptiveConfig::default();
    let e = Excitation::Sine { amplitude_m: 1e-3, freq_hz: 10.0 };
    let (peak, slew, cont) = (cfg.peak_nm, cfg.slew_nm_per_s, cfg.continuous_nm);
    let mut last: Option<f64> = None;
    let mut limited = 0;
    let mut sum_sq = 0.0;
    let mut n = 0.0;
    let c = closed_loop(&p, e, Mode::Adaptive(cfg), RATE, 50_000, 0.0, |s, c| {
        let _ = c;
        let t = s.applied_torque_nm;
        assert!(t.is_finite());
        assert!(t.abs() <= peak + 1e-9, "{t}");
        if let Some(l) = last {
            assert!((t - l).abs() <= slew / RATE + 1e-9, "slew {} at {}", (t - l).abs(), s.sim_time_s);
        }
        last = Some(t);
        if s.sim_time_s > 3.0 {
            sum_sq += t * t;
            n += 1.0;
        }
    });
    let st = c.adaptive_state().unwrap();
    assert!(st.limited, "{st:?}");
    let rms = (sum_sq / n).sqrt();
    assert!(rms <= cont, "RMS {rms} above the continuous rating");
    // And the commands say so.
    let mut c = Controller::new(Mode::Adaptive(AdaptiveConfig::default()));
    closed_loop(
        &p,
        Excitation::Sine { amplitude_m: 1e-3, freq_hz: 10.0 },
        Mode::Adaptive(AdaptiveConfig::default()),
        RATE,
        30_000,
        0.0,
        |s, _| {
            if c.step(s).flags & command_flags::OUTPUT_LIMITED != 0 {
                limited += 1;
            }
        },
    );
    assert!(limited > 0);
}

#[test]
fn adaptive_stays_stable_with_the_printed_cylinder_leakage() {
    // With Table 3's printed K_Lc no torque within the drive's rating cancels the force: the
    // controller must saturate gracefully, not diverge.
    let mut p = Params::table3();
    p.cylinder.leakage_m3_per_s_pa = plant::params::CYLINDER_LEAKAGE_PRINTED;
    let e = Excitation::Sine { amplitude_m: X, freq_hz: 20.0 };
    let c = closed_loop(&p, e, Mode::Adaptive(AdaptiveConfig::default()), RATE, 40_000, 0.0, |s, _| {
        assert!(s.applied_torque_nm.is_finite() && s.applied_torque_nm.abs() <= 6.0);
    });
    let st = c.adaptive_state().unwrap();
    assert!(st.tau.norm() <= AdaptiveConfig::default().max_amplitude_nm() + 1e-9, "{st:?}");
}

#[test]
fn every_mode_refuses_non_finite_samples_and_never_sends_nan() {
    let p = Params::table3();
    for mode in [
        Mode::Passive { torque_nm: 1.0 },
        Mode::Sine { mean_nm: 1.0, amplitude_nm: 0.58, freq_hz: 20.0, phase_deg: 95.0 },
        Mode::Adaptive(AdaptiveConfig::default()),
    ] {
        let mut c = Controller::new(mode.clone());
        let mut rejected = 0;
        closed_loop(&p, Excitation::Sine { amplitude_m: X, freq_hz: 20.0 }, mode, RATE, 20_000, 0.0, |s, _| {
            let mut s = *s;
            if s.seq % 1000 == 500 {
                s.channels.load_cell_force_n = f64::NAN;
            }
            if s.seq % 1000 == 700 {
                s.channels.test_machine_position_m = f64::INFINITY;
            }
            let before = c.step(&s);
            assert!(before.torque_demand_nm.is_finite());
            if before.flags & command_flags::INPUT_REJECTED != 0 {
                rejected += 1;
            }
        });
        assert_eq!(rejected, 40);
        assert_eq!(c.inputs_rejected(), 40);
    }
    // The adaptive controller still converges when the samples it drives the plant with are bad
    // now and then (before, a shadow controller saw them and its commands went nowhere).
    let spec = LoopSpec {
        excitation: Excitation::Sine { amplitude_m: X, freq_hz: 20.0 },
        mode: Mode::Adaptive(AdaptiveConfig::default()),
        rate_hz: RATE,
        ticks: 30_000,
        safe_torque: plant::realtime::SafeTorque::Fixed(0.0),
        faults: None,
    };
    let mut force = Harmonic::new(20.0);
    let c = closed_loop_through(
        &p,
        spec,
        |s| {
            if s.seq % 997 == 5 {
                s.channels.load_cell_force_n = f64::NAN;
            }
        },
        |s, _| {
            if s.sim_time_s > 2.0 {
                force.push(s.sim_time_s, s.channels.load_cell_force_n);
            }
        },
    );
    assert_eq!(c.inputs_rejected(), 31, "one in 997 of 30000 samples");
    assert!(c.adaptive_state().unwrap().error.norm() < 0.01 * spring(&p));
    // ... and the force the plant transmits is cancelled, not only the controller's estimate.
    let reduction = spring(&p) / force.summary().fundamental_amplitude;
    assert!(reduction > 100.0, "fundamental reduced x{reduction:.1} in the last second");
}
