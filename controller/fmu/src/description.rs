//! The FMU's model description (`modelDescription.xml`): the variables as the derive declares
//! them, with their SI units (`UnitDefinitions`) and the parameters' ranges added, and the
//! co-simulation interface. `controller export-fmu` asks the library for it through
//! [`resonant_eha_fmu_model_description`], so the description is made by the code it describes.

use fmu_library::{Frame, Unit};

use crate::{Adaptive, MODEL_IDENTIFIER, baked};

/// A unit of SI exponents of kg, m, s, A, rad.
const fn si(name: &'static str, exponents: [i32; 5]) -> Unit {
    Unit { name, exponents, factor: 1.0 }
}

/// The units the variables use.
const UNITS: [Unit; 10] = [
    si("s", [0, 0, 1, 0, 0]),
    si("N", [1, 1, -2, 0, 0]),
    si("Pa", [1, -1, -2, 0, 0]),
    si("rad", [0, 0, 0, 0, 1]),
    si("m", [0, 1, 0, 0, 0]),
    si("rad/s", [0, 0, -1, 0, 1]),
    si("A", [0, 0, 0, 1, 0]),
    si("N.m", [1, 2, -2, 0, 0]),
    si("Hz", [0, 0, -1, 0, 0]),
    si("N.m/s", [1, 2, -3, 0, 0]),
];

/// Each variable's unit (none: a number without one).
fn unit_of(name: &str) -> Option<&'static str> {
    Some(match name {
        "sim_time_s" | "preload_ramp_s" => "s",
        "load_cell_force_n" => "N",
        "p1_pa" | "p2_pa" => "Pa",
        "resolver_angle_rad" => "rad",
        "test_machine_position_m" | "cylinder_extension_m" => "m",
        "motor_speed_rad_per_s" => "rad/s",
        "motor_current_a" => "A",
        "applied_torque_nm" | "torque_demand_nm" | "mean_torque_nm" | "peak_torque_nm" | "continuous_torque_nm" => {
            "N.m"
        }
        "torque_freq_hz" => "Hz",
        "slew_nm_per_s" => "N.m/s",
        _ => return None,
    })
}

/// Each parameter's declared min and max: the ranges its flag parses with (the preload's,
/// within the baked drive ratings).
fn range_of(name: &str) -> Option<(f64, Option<f64>)> {
    let most = baked::start(|m| m.continuous_torque_nm.min(m.peak_torque_nm));
    Some(match name {
        "gain" | "identification" => (0.0, Some(1.0)),
        "mean_torque_nm" => (-most, Some(most)),
        "torque_freq_hz" | "peak_torque_nm" | "continuous_torque_nm" | "slew_nm_per_s" | "preload_ramp_s" => {
            (0.0, None)
        }
        _ => return None,
    })
}

/// The model description, as XML.
pub fn model_description() -> Result<String, String> {
    fmu_library::model_description::<Adaptive>(&Frame {
        model_name: "ResonantEhaAdaptive",
        description: "The Resonant EHA bench's adaptive controller: cancels the force transmitted at the excitation frequency",
        generation_tool: "controller export-fmu (Resonant EHA HIL bench)",
        naming: "flat",
        model_identifier: MODEL_IDENTIFIER,
        version: env!("CARGO_PKG_VERSION"),
        license: env!("CARGO_PKG_LICENSE"),
        units: &UNITS,
        unit_of: &unit_of,
        range_of: &range_of,
    })
}

/// The model description into `buf` (`cap` bytes), for `controller export-fmu`: its length in
/// bytes (without a NUL; copied only where it fits), or 0 where it could not be made.
///
/// # Safety
/// `buf` is null or valid for `cap` bytes of writing.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn resonant_eha_fmu_model_description(buf: *mut u8, cap: usize) -> usize {
    // SAFETY: the caller's promise, passed on.
    unsafe { fmu_library::write_description(buf, cap, model_description) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi::schema::fmi3::{Fmi3ModelDescription, Variable};

    #[test]
    fn the_inputs_are_the_contracts_fields_and_every_float_has_its_unit_or_none() {
        let xml = model_description().unwrap();
        let md: Fmi3ModelDescription = fmi::schema::deserialize(&xml).unwrap();
        let inputs: Vec<String> = md
            .model_variables
            .variables
            .iter()
            .filter_map(|v| match v {
                Variable::Float64(f) if f.causality == Some(fmi::schema::fmi3::Causality::Input) => {
                    Some(f.name.clone())
                }
                _ => None,
            })
            .collect();
        assert_eq!(inputs, controller::fmu::map::INPUT_FIELDS);
        assert!(xml.contains(r#"name="torque_demand_nm""#) && xml.contains(r#"unit="N.m""#), "{xml}");
        assert_eq!(md.co_simulation.map(|c| c.model_identifier), Some(MODEL_IDENTIFIER.to_string()));
    }
}
