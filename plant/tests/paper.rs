//! The nonlinear model against the paper (Sections 4 and 5) and against its own invariants.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code: a failed set-up is a failed test

use std::f64::consts::TAU;

use plant::excitation::Excitation;
use plant::linear::LinearParams;
use plant::params::CYLINDER_LEAKAGE_PRINTED;
use plant::sim::{self, SimSpec};
use plant::{Params, Plant};

fn passive(params: &Params, freq_hz: f64) -> sim::SimReport {
    sim::simulate(params, &SimSpec::paper(freq_hz), |_, _| {})
}

fn active_search(params: &Params, freq_hz: f64) -> sim::SearchResult {
    let spec = SimSpec { mean_torque_nm: 1.0, ..SimSpec::paper(freq_hz) };
    sim::search_cancelling_torque(params, &spec, 1e-4)
}

#[test]
fn passive_apparent_stiffness_falls_40_percent_from_5_to_20_hz() {
    let p = Params::table3();
    let (s5, s20) = (passive(&p, 5.0), passive(&p, 20.0));
    let fall = 1.0 - s20.net.apparent_stiffness_rms_kn_per_mm / s5.net.apparent_stiffness_rms_kn_per_mm;
    assert!((0.35..=0.45).contains(&fall), "fall {fall}: {s5:?} {s20:?}");
    // The motor is open circuit: no torque, no saturation.
    assert_eq!(s20.torque_peak_nm, 0.0);
    assert!(!s20.saturated);
}

#[test]
fn active_torque_for_minimum_force_matches_table_4() {
    let p = Params::table3();
    let loss_free = LinearParams::from_params(&p, "t3").loss_free_torque_nm(0.18e-3);
    for (f, paper, tol) in [(10.0, 1.04, 0.10), (20.0, 0.64, 0.20)] {
        let r = active_search(&p, f);
        let ta = r.torque_amplitude_nm;
        assert!((ta - paper).abs() <= tol * paper, "{f} Hz: Ta {ta} vs {paper}");
        let spring = p.flex_plate.stiffness_n_per_m * 0.18e-3;
        assert!(r.report.net.net_force_fundamental_n < 1e-3 * spring, "{f} Hz: {:?}", r.report);
        assert!(r.report.net.rms_reduction >= 4.0, "{f} Hz: {:?}", r.report);
        if f == 20.0 {
            // The paper's conclusion: about half the loss-free torque of a purely active system.
            let ratio = ta / loss_free;
            assert!((0.4..=0.6).contains(&ratio), "ratio {ratio}");
        }
    }
}

#[test]
fn printed_cylinder_leakage_reproduces_none_of_the_results() {
    // With Table 3's printed K_Lc the passive force rises from 5 to 20 Hz: the default is the
    // consistent value, and the printed one stays reachable from the config.
    let mut p = Params::table3();
    p.cylinder.leakage_m3_per_s_pa = CYLINDER_LEAKAGE_PRINTED;
    let (s5, s20) = (passive(&p, 5.0), passive(&p, 20.0));
    assert!(s20.net.apparent_stiffness_rms_kn_per_mm > s5.net.apparent_stiffness_rms_kn_per_mm);
    let p = Params::from_toml("[cylinder]\nleakage_m3_per_s_pa = 1e-11\n", "t").unwrap();
    assert_eq!(p.cylinder.leakage_m3_per_s_pa, CYLINDER_LEAKAGE_PRINTED);
}

#[test]
fn results_are_insensitive_to_the_transitional_friction_coefficients() {
    let base = Params::table3();
    let reference = passive(&base, 20.0).net.apparent_stiffness_rms_kn_per_mm;
    let reference_ta = active_search(&base, 20.0).torque_amplitude_nm;
    for scale in [0.1, 10.0] {
        let mut p = base.clone();
        p.motor.transition_damping_nm_s_per_rad *= scale;
        p.cylinder.transition_damping_n_s_per_m *= scale.max(1.0); // 10x narrower band
        let s = passive(&p, 20.0).net.apparent_stiffness_rms_kn_per_mm;
        let ta = active_search(&p, 20.0).torque_amplitude_nm;
        assert!((s - reference).abs() <= 0.01 * reference, "scale {scale}: {s} vs {reference}");
        assert!((ta - reference_ta).abs() <= 0.01 * reference_ta, "scale {scale}: {ta} vs {reference_ta}");
    }
}

#[test]
fn halving_the_internal_step_changes_results_below_0_1_percent() {
    let base = Params::table3();
    let mut half = base.clone();
    half.integration.max_substep_s *= 0.5;
    for f in [5.0, 20.0] {
        for torque in [0.0, 1.0] {
            let spec = SimSpec {
                mean_torque_nm: torque,
                torque_amplitude_nm: 0.6 * torque,
                torque_phase_deg: 95.0,
                ..SimSpec::paper(f)
            };
            let a = sim::simulate(&base, &spec, |_, _| {});
            let b = sim::simulate(&half, &spec, |_, _| {});
            for (x, y) in [
                (a.net.apparent_stiffness_rms_kn_per_mm, b.net.apparent_stiffness_rms_kn_per_mm),
                (a.net.apparent_stiffness_fundamental_kn_per_mm, b.net.apparent_stiffness_fundamental_kn_per_mm),
                (a.p1_bar_max, b.p1_bar_max),
                (a.p2_bar_min, b.p2_bar_min),
            ] {
                assert!((x - y).abs() <= 1e-3 * x.abs(), "{f} Hz, T0 {torque}: {x} vs {y}");
            }
            assert!(b.substep_s < a.substep_s);
        }
    }
}

/// Fluid content of the three volumes as volume at the system pressure, computed from what the
/// sensors and the model report (pressures, cylinder extension), not from the state.
fn fluid_content_m3(p: &Params, out: &plant::Output, p_ac: f64) -> f64 {
    let (b, p_ref) = (p.fluid.bulk_modulus_pa, p.fluid.system_pressure_pa);
    let x = out.channels.cylinder_extension_m;
    let v1 = p.cylinder.chamber1_volume_m3 + p.cylinder.area_m2 * x;
    let v2 = p.cylinder.chamber2_volume_m3 - p.cylinder.area_m2 * x;
    let hose = p.accumulator.hose_volume_m3 * (1.0 + (p_ac - p_ref) / p.accumulator.hose_bulk_modulus_pa);
    v1 * (1.0 + (out.channels.p1_pa - p_ref) / b) + v2 * (1.0 + (out.channels.p2_pa - p_ref) / b) + hose
}

fn conserved_over_10_s(p: &Params) -> f64 {
    let mut plant = Plant::new(p, Excitation::Sine { amplitude_m: 0.18e-3, freq_hz: 20.0 });
    let dt = 1e-4;
    let mut first = None;
    let mut worst: f64 = 0.0;
    for i in 0..100_000 {
        let t = f64::from(i) * dt;
        // Ramp the torque in: a step of preload would pull line 2 onto its floor (vapour).
        let ramp = (t / 0.3).min(1.0);
        let out = plant.step(ramp * (1.0 + 0.6 * (TAU * 20.0 * t + 1.6).sin()), dt);
        assert_eq!(out.flags & bridge::sensor_flags::PRESSURE_FLOOR, 0, "at {t} s");
        let m = fluid_content_m3(p, &out, plant.accumulator_pressure_pa());
        let m0 = *first.get_or_insert(m);
        worst = worst.max(((m - m0) / m0).abs());
    }
    worst
}

#[test]
fn fluid_mass_is_conserved_without_leakage() {
    let mut p = Params::table3();
    p.cylinder.leakage_m3_per_s_pa = 0.0;
    p.pump.internal_leakage_pos_m3_per_s_pa = 0.0;
    p.pump.internal_leakage_neg_m3_per_s_pa = 0.0;
    p.pump.external_leakage_m3_per_s_pa = 0.0;
    p.relief.enabled = false;
    let drift = conserved_over_10_s(&p);
    assert!(drift < 1e-9, "relative drift {drift}");
}

#[test]
fn fluid_mass_is_conserved_with_leakage_and_relief_too() {
    // Leakage and relief move fluid between the volumes; none leaves the circuit.
    let mut p = Params::table3();
    p.relief.enabled = true;
    p.relief.cracking_pressure_pa = 30e5;
    let drift = conserved_over_10_s(&p);
    assert!(drift < 1e-9, "relative drift {drift}");
}

/// The fundamental of F_Ne as a complex stiffness (N/m) relative to x = X·sin(ωt).
fn complex_stiffness(p: &Params, f: f64) -> (f64, f64) {
    let r = sim::simulate(p, &SimSpec { settle_s: 3.0, ..SimSpec::paper(f) }, |_, _| {});
    let k = r.net.net_force_fundamental_n / 0.18e-3;
    let phase = r.net.fundamental_phase_deg.to_radians();
    (k * phase.cos(), k * phase.sin())
}

fn ideal(mut p: Params) -> Params {
    p.fluid.bulk_modulus_pa *= 100.0; // rigid fluid
    p.motor.coulomb_friction_pos_nm = 0.0;
    p.motor.coulomb_friction_neg_nm = 0.0;
    p.cylinder.coulomb_friction_n = 0.0;
    p.cylinder.leakage_m3_per_s_pa = 0.0;
    p.pump.internal_leakage_pos_m3_per_s_pa = 0.0;
    p.pump.internal_leakage_neg_m3_per_s_pa = 0.0;
    p.pump.external_leakage_m3_per_s_pa = 0.0;
    p
}

#[test]
fn rigid_fluid_limit_follows_eq_9() {
    // Loss-free but for viscous friction, rigid fluid: F/X = k - (A/D)²·I·ω² + j·c·ω (eq 11).
    let p = ideal(Params::table3());
    let lin = LinearParams::from_params(&p, "rigid");
    for f in [5.0, 20.0, 30.0] {
        let (re, im) = complex_stiffness(&p, f);
        let expect = lin.passive_force_per_displacement_rigid(f);
        let err = ((re - expect.re).powi(2) + (im - expect.im).powi(2)).sqrt();
        assert!(err <= 0.01 * p.flex_plate.stiffness_n_per_m, "{f} Hz: {re} + j{im} vs {expect}");
    }
}

#[test]
fn zero_inertia_rigid_fluid_limit_is_the_spring_and_damper_of_eq_9() {
    // I -> 0: F/X = k + j·c·ω with c = (A/D)²·c_Sh. The integrator shortens its step itself.
    let mut p = ideal(Params::table3());
    p.motor.inertia_kg_m2 *= 1e-4;
    let c = LinearParams::from_params(&p, "z").combined_damping_n_s_per_m();
    let plant = Plant::new(&p, Excitation::Still);
    assert!(plant.max_substep_s() < 25e-6);
    for f in [5.0, 20.0] {
        let (re, im) = complex_stiffness(&p, f);
        let (ere, eim) = (p.flex_plate.stiffness_n_per_m, c * TAU * f);
        assert!((re - ere).abs() <= 0.005 * ere, "{f} Hz: re {re} vs {ere}");
        assert!((im - eim).abs() <= 0.01 * eim, "{f} Hz: im {im} vs {eim}");
    }
}

#[test]
fn drive_saturation_is_reported() {
    let p = Params::table3();
    let spec = SimSpec { mean_torque_nm: 1.0, torque_amplitude_nm: 7.0, ..SimSpec::paper(20.0) };
    let r = sim::simulate(&p, &spec, |_, _| {});
    assert!(r.saturated);
    assert!(r.torque_peak_nm <= 6.0 + 1e-12, "{}", r.torque_peak_nm);
    let r = sim::simulate(&p, &SimSpec { torque_amplitude_nm: 0.5, ..spec }, |_, _| {});
    assert!(!r.saturated);
}

#[test]
fn relief_valves_limit_the_cross_line_pressure() {
    let mut p = Params::table3();
    let spec = SimSpec { mean_torque_nm: 1.0, torque_amplitude_nm: 3.0, torque_phase_deg: 0.0, ..SimSpec::paper(20.0) };
    let open = sim::simulate(&p, &spec, |_, _| {});
    assert!(!open.relief_opened);
    let unlimited = open.p1_bar_max - open.p2_bar_min;
    p.relief.enabled = true;
    p.relief.cracking_pressure_pa = 60e5;
    p.relief.flow_gain_m3_per_s_pa = 1e-10;
    let mut worst_dp: f64 = 0.0;
    let r = sim::simulate(&p, &spec, |_, out| {
        worst_dp = worst_dp.max((out.channels.p1_pa - out.channels.p2_pa).abs());
    });
    assert!(r.relief_opened);
    assert!(unlimited > 100.0, "{unlimited} bar");
    assert!(worst_dp < 75e5, "{worst_dp} Pa");
}

#[test]
fn pressures_never_go_below_the_floor() {
    // A low pre-charge and a big torque pull line 2 to vacuum: it sits on the floor.
    let mut p = Params::table3();
    p.fluid.system_pressure_pa = 10e5;
    let spec = SimSpec { mean_torque_nm: 3.0, torque_amplitude_nm: 2.0, ..SimSpec::paper(20.0) };
    let mut lowest = f64::INFINITY;
    let r = sim::simulate(&p, &spec, |_, out| lowest = lowest.min(out.channels.p1_pa.min(out.channels.p2_pa)));
    assert!(r.pressure_floor_hit);
    assert!(lowest >= 0.0, "{lowest}");
}

#[test]
fn sensors_are_ideal_by_default_and_seeded_when_not() {
    let mut p = Params::table3();
    let run = |p: &Params| {
        let mut plant = Plant::new(p, Excitation::Sine { amplitude_m: 0.18e-3, freq_hz: 20.0 });
        (0..5000).map(|_| plant.step(1.0, 1e-4).channels).collect::<Vec<_>>()
    };
    let ideal = run(&p);
    p.sensors.load_cell_noise_n = 5.0;
    p.sensors.resolver_quantisation = true;
    let noisy = run(&p);
    assert_eq!(noisy, run(&p), "same seed, same noise");
    let q = (10.0f64 / 60.0).to_radians();
    let mut diff_sq = 0.0;
    for (a, b) in ideal.iter().zip(&noisy) {
        let steps = b.resolver_angle_rad / q;
        assert!((steps - steps.round()).abs() < 1e-6 || (b.resolver_angle_rad - TAU).abs() < 1e-9);
        let d = (a.resolver_angle_rad - b.resolver_angle_rad).rem_euclid(TAU);
        assert!(d.min(TAU - d) <= 0.5 * q + 1e-12, "{} vs {}", a.resolver_angle_rad, b.resolver_angle_rad);
        diff_sq += (a.load_cell_force_n - b.load_cell_force_n).powi(2);
    }
    let std = (diff_sq / ideal.len() as f64).sqrt();
    assert!((4.5..5.5).contains(&std), "noise std {std}");
    p.sensors.seed = 2;
    assert_ne!(noisy, run(&p));
}

#[test]
fn lvdts_and_speed_follow_the_imposed_motion() {
    let p = Params::table3();
    let e = Excitation::Sine { amplitude_m: 0.18e-3, freq_hz: 20.0 };
    let mut plant = Plant::new(&p, e.clone());
    let dt = 1e-4;
    let ratio = p.gear_ratio_rad_per_m();
    let mut speed = plant::measure::Harmonic::new(20.0);
    for i in 0..20_000 {
        let out = plant.step(1.0, dt);
        let (x, _) = e.eval(out.sim_time_s);
        assert_eq!(out.channels.test_machine_position_m, x);
        assert_eq!(out.channels.cylinder_extension_m, x);
        assert!((out.channels.motor_current_a - 1.0 / 0.355).abs() < 1e-12);
        if i >= 10_000 {
            speed.push(out.sim_time_s, out.channels.motor_speed_rad_per_s);
        }
    }
    // The rotor follows (A/D)·ẋ to within the fluid's compliance and leakage (eq 1).
    let s = speed.summary();
    let expect = ratio * TAU * 20.0 * 0.18e-3;
    assert!((s.fundamental_amplitude - expect).abs() < 0.35 * expect, "{} vs {expect}", s.fundamental_amplitude);
}
