//! Property tests (issue #23): the plant's parameter and scenario parsers take any text and any
//! number and accept it or refuse it with a reason, never panicking; an accepted parameter set
//! runs a tick. 10^4 cases each by default; `PROPTEST_CASES=1000000` for a long run.

use plant::faults::FaultFile;
use plant::{Excitation, Params};
use proptest::prelude::*;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(10_000);
    ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() }
}

/// Every numeric key of a parameter file.
const KEYS: &[&str] = &[
    "flex_plate.stiffness_n_per_m",
    "cylinder.area_m2",
    "cylinder.chamber1_volume_m3",
    "cylinder.chamber2_volume_m3",
    "cylinder.transition_damping_n_s_per_m",
    "cylinder.leakage_m3_per_s_pa",
    "cylinder.coulomb_friction_n",
    "cylinder.stroke_m",
    "pump.displacement_m3_per_rev",
    "pump.internal_leakage_pos_m3_per_s_pa",
    "pump.external_leakage_m3_per_s_pa",
    "motor.inertia_kg_m2",
    "motor.torque_constant_nm_per_a",
    "motor.viscous_friction_nm_s_per_rad",
    "motor.coulomb_friction_pos_nm",
    "drive.peak_torque_nm",
    "drive.continuous_torque_nm",
    "fluid.bulk_modulus_pa",
    "fluid.system_pressure_pa",
    "fluid.min_pressure_pa",
    "accumulator.hose_volume_m3",
    "accumulator.hose_bulk_modulus_pa",
    "sensors.pressure_range_pa",
    "sensors.load_cell_range_n",
    "sensors.load_cell_noise_n",
    "integration.max_substep_s",
];

/// A value as TOML writes it (inf and nan included), or a value of the wrong type.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => any::<f64>().prop_map(|v| if v.is_nan() { "nan".into() } else if v.is_infinite() { if v > 0.0 { "inf".into() } else { "-inf".into() } } else { format!("{v:e}") }),
        2 => (-30i32..30, 1.0..10.0f64).prop_map(|(e, m)| format!("{m}e{e}")),
        1 => Just("\"text\"".to_string()),
        1 => Just("[1.0, 2.0]".to_string()),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn a_parameter_file_with_any_values_is_accepted_or_refused_and_an_accepted_one_runs(
        overrides in proptest::collection::vec((proptest::sample::select(KEYS), value()), 1..4)
    ) {
        let mut text = String::new();
        for (key, v) in &overrides {
            let (section, field) = key.split_once('.').unwrap_or(("", key));
            text.push_str(&format!("[{section}]\n{field} = {v}\n"));
        }
        match Params::from_toml(&text, "prop.toml") {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            Ok(p) => {
                let mut plant = plant::Plant::new(&p, Excitation::Sine { amplitude_m: 1e-4, freq_hz: 20.0 });
                let _ = plant.step(0.5, 1e-5);
                prop_assert!(plant.max_substep_s() >= 1e-7);
            }
        }
    }

    #[test]
    fn a_scenario_of_any_text_is_accepted_or_refused_with_a_reason(text in "\\PC{0,200}") {
        if let Err(e) = FaultFile::from_toml(&text, "prop.toml") {
            prop_assert!(!e.to_string().is_empty());
        }
    }

    #[test]
    fn a_scenario_of_any_numbers_is_accepted_or_refused_with_a_reason(
        delay in value(), drop in value(), noise in value(), lo in value(), hi in value(), at in value()
    ) {
        let text = format!(
            "[command]\ndelay_ms = {delay}\ndrop = {drop}\n[sensors.p1_pa]\nnoise = {noise}\nquantisation_bits = 8\nquantisation_range = [{lo}, {hi}]\n[[stall]]\nat_s = {at}\nduration_s = 0.1\n"
        );
        match FaultFile::from_toml(&text, "prop.toml") {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            Ok(s) => {
                let p = Params::default();
                let _ = plant::faults::Faults::new(&s, "prop.toml", &p, 10_000.0);
            }
        }
    }
}
