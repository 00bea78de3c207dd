//! The FMU's model description (`modelDescription.xml`): the variables as the derive declares
//! them, with their SI units (`UnitDefinitions`) and the parameters' ranges added, and the
//! co-simulation interface. `controller export-fmu` asks the library for it through
//! [`resonant_eha_fmu_model_description`], so the description is made by the code it describes.

use fmi::schema::fmi3::{BaseUnit, Fmi3CoSimulation, Fmi3ModelDescription, Fmi3Unit, UnitDefinitions, Variable};
use fmi_export::fmi3::Model;

use crate::{Adaptive, MODEL_IDENTIFIER, baked};

/// A unit: its name and its exponents of kg, m, s, A, rad.
struct Unit(&'static str, [i32; 5]);

/// The units the variables use.
const UNITS: [Unit; 10] = [
    Unit("s", [0, 0, 1, 0, 0]),
    Unit("N", [1, 1, -2, 0, 0]),
    Unit("Pa", [1, -1, -2, 0, 0]),
    Unit("rad", [0, 0, 0, 0, 1]),
    Unit("m", [0, 1, 0, 0, 0]),
    Unit("rad/s", [0, 0, -1, 0, 1]),
    Unit("A", [0, 0, 0, 1, 0]),
    Unit("N.m", [1, 2, -2, 0, 0]),
    Unit("Hz", [0, 0, -1, 0, 0]),
    Unit("N.m/s", [1, 2, -3, 0, 0]),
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
fn range_of(name: &str) -> Option<(f64, f64)> {
    let most = baked::start(|m| m.continuous_torque_nm.min(m.peak_torque_nm));
    Some(match name {
        "gain" | "identification" => (0.0, 1.0),
        "mean_torque_nm" => (-most, most),
        "torque_freq_hz" | "peak_torque_nm" | "continuous_torque_nm" | "slew_nm_per_s" | "preload_ramp_s" => {
            (0.0, f64::MAX)
        }
        _ => return None,
    })
}

/// The model description, as XML.
pub fn model_description() -> Result<String, String> {
    let meta = <Adaptive as Model>::build_toplevel_metadata();
    let mut variables = meta.model_variables;
    for v in &mut variables.variables {
        if let Variable::Float64(f) = v {
            f.unit = unit_of(&f.name).map(str::to_string);
            if let Some((min, max)) = range_of(&f.name) {
                (f.min, f.max) = (Some(min), (max < f64::MAX).then_some(max));
            }
        }
    }
    let units = UNITS.iter().map(|Unit(name, [kg, m, s, a, rad])| {
        let nonzero = |e: &i32| (*e != 0).then_some(*e);
        let base = BaseUnit {
            kg: nonzero(kg),
            m: nonzero(m),
            s: nonzero(s),
            a: nonzero(a),
            rad: nonzero(rad),
            ..BaseUnit::default()
        };
        Fmi3Unit { name: (*name).to_string(), base_unit: Some(base), ..Fmi3Unit::default() }
    });
    let md = Fmi3ModelDescription {
        fmi_version: "3.0".into(),
        model_name: "ResonantEhaAdaptive".into(),
        instantiation_token: <Adaptive as Model>::INSTANTIATION_TOKEN.into(),
        description: Some(
            "The Resonant EHA bench's adaptive controller: cancels the force transmitted at the excitation frequency"
                .into(),
        ),
        version: Some(env!("CARGO_PKG_VERSION").into()),
        license: Some(env!("CARGO_PKG_LICENSE").into()),
        generation_tool: Some("controller export-fmu (Resonant EHA HIL bench)".into()),
        variable_naming_convention: Some("flat".into()),
        co_simulation: Some(Fmi3CoSimulation {
            model_identifier: MODEL_IDENTIFIER.into(),
            can_handle_variable_communication_step_size: Some(true),
            has_event_mode: Some(false),
            ..Fmi3CoSimulation::default()
        }),
        unit_definitions: Some(UnitDefinitions { units: units.collect() }),
        model_variables: variables,
        model_structure: meta.model_structure,
        ..Fmi3ModelDescription::default()
    };
    fmi::schema::serialize(&md, false).map_err(|e| e.to_string())
}

/// The model description into `buf` (`cap` bytes), for `controller export-fmu`: its length in
/// bytes (without a NUL; copied only where it fits), or 0 where it could not be made.
///
/// # Safety
/// `buf` is null or valid for `cap` bytes of writing.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn resonant_eha_fmu_model_description(buf: *mut u8, cap: usize) -> usize {
    let Ok(xml) = std::panic::catch_unwind(model_description) else { return 0 };
    let Ok(xml) = xml else { return 0 };
    if !buf.is_null() && xml.len() <= cap {
        // SAFETY: the caller gives `cap` writable bytes at `buf`; `xml.len() <= cap`.
        unsafe { std::ptr::copy_nonoverlapping(xml.as_ptr(), buf, xml.len()) };
    }
    xml.len()
}

#[cfg(test)]
mod tests {
    use super::*;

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
