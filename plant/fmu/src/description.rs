//! The FMU's model description (`modelDescription.xml`): the variables as the derive declares
//! them, with their units (`UnitDefinitions`, read off the unit each name ends in, as our names
//! carry them) and the parameters' ranges (a parameter file's), and the co-simulation interface.
//! `plant export-fmu` asks the library for it through [`resonant_eha_plant_model_description`],
//! so that the description is made by the code it describes.

use fmi::schema::fmi3::{BaseUnit, Fmi3CoSimulation, Fmi3ModelDescription, Fmi3Unit, UnitDefinitions, Variable};
use fmi_export::fmi3::Model;
use plant::Params;

use crate::{MODEL_IDENTIFIER, ResonantEha, baked};

/// A unit: the name's ending that carries it, its name, its exponents of kg, m, s, A, rad, and
/// its factor to those.
struct Unit(&'static str, &'static str, [i32; 5], f64);

/// The units the names end in, the longest ending first where two share one.
const UNITS: [Unit; 21] = [
    Unit("_m3_per_s_pa", "m3/(s.Pa)", [-1, 4, 1, 0, 0], 1.0),
    Unit("_m3_per_rev", "m3/rev", [0, 3, 0, 0, -1], 1.0 / std::f64::consts::TAU),
    Unit("_nm_s_per_rad", "N.m.s/rad", [1, 2, -1, 0, -1], 1.0),
    Unit("_nm_per_a", "N.m/A", [1, 2, -2, -1, 0], 1.0),
    Unit("_n_s_per_m", "N.s/m", [1, 0, -1, 0, 0], 1.0),
    Unit("_n_per_m", "N/m", [1, 0, -2, 0, 0], 1.0),
    Unit("_rad_per_s", "rad/s", [0, 0, -1, 0, 1], 1.0),
    Unit("_kg_m2", "kg.m2", [1, 2, 0, 0, 0], 1.0),
    Unit("_arcmin", "arcmin", [0, 0, 0, 0, 1], std::f64::consts::PI / 10_800.0),
    Unit("_m2", "m2", [0, 2, 0, 0, 0], 1.0),
    Unit("_m3", "m3", [0, 3, 0, 0, 0], 1.0),
    Unit("_nm", "N.m", [1, 2, -2, 0, 0], 1.0),
    Unit("_pa", "Pa", [1, -1, -2, 0, 0], 1.0),
    Unit("_rad", "rad", [0, 0, 0, 0, 1], 1.0),
    Unit("_hz", "Hz", [0, 0, -1, 0, 0], 1.0),
    Unit("_mm", "mm", [0, 1, 0, 0, 0], 1e-3),
    Unit("_n", "N", [1, 1, -2, 0, 0], 1.0),
    Unit("_m", "m", [0, 1, 0, 0, 0], 1.0),
    Unit("_s", "s", [0, 0, 1, 0, 0], 1.0),
    Unit("_a", "A", [0, 0, 0, 1, 0], 1.0),
    Unit("_kg", "kg", [1, 0, 0, 0, 0], 1.0),
];

/// The unit a name ends in, if it ends in one (the independent variable `time`: s).
pub fn unit_of(name: &str) -> Option<&'static str> {
    if name == "time" {
        return Some("s");
    }
    UNITS.iter().find(|Unit(ending, ..)| name.ends_with(ending)).map(|u| u.1)
}

/// Each parameter's declared min and max: the parameter file's rules (positive ones are
/// declared from 0, the bound FMI can state), the sine's as `plant run` checks it.
fn range_of(name: &str) -> Option<(f64, Option<f64>)> {
    let p = Params::table3();
    let hz = bridge::cli::EXCITATION_HZ;
    match name {
        "freq_hz" => Some((*hz.start(), Some(*hz.end()))),
        "amplitude_mm" => Some((0.0, Some(baked::start(|p| p.cylinder.stroke_m) * 0.5e3))),
        "integration.max_substep_s" => Some((plant::params::MIN_STABLE_STEP_S, None)),
        _ => p.positive().iter().chain(p.non_negative().iter()).any(|(n, _)| *n == name).then_some((0.0, None)),
    }
}

/// The model description, as XML.
pub fn model_description() -> Result<String, String> {
    let meta = <ResonantEha as Model>::build_toplevel_metadata();
    let mut variables = meta.model_variables;
    for v in &mut variables.variables {
        if let Variable::Float64(f) = v {
            f.unit = unit_of(&f.name).map(str::to_string);
            if let Some((min, max)) = range_of(&f.name) {
                (f.min, f.max) = (Some(min), max);
            }
        }
    }
    let units = UNITS.iter().map(|Unit(_, name, [kg, m, s, a, rad], factor)| {
        let nonzero = |e: &i32| (*e != 0).then_some(*e);
        let base = BaseUnit {
            kg: nonzero(kg),
            m: nonzero(m),
            s: nonzero(s),
            a: nonzero(a),
            rad: nonzero(rad),
            factor: (*factor != 1.0).then_some(*factor),
            ..BaseUnit::default()
        };
        Fmi3Unit { name: (*name).to_string(), base_unit: Some(base), ..Fmi3Unit::default() }
    });
    let md = Fmi3ModelDescription {
        fmi_version: "3.0".into(),
        model_name: "ResonantEha".into(),
        instantiation_token: <ResonantEha as Model>::INSTANTIATION_TOKEN.into(),
        description: Some(
            "The Resonant EHA rig (An electro-hydrostatic actuator for hybrid active-passive vibration isolation): motor, gear pump, cylinder, flex plate, test machine, load cell"
                .into(),
        ),
        version: Some(env!("CARGO_PKG_VERSION").into()),
        license: Some(env!("CARGO_PKG_LICENSE").into()),
        generation_tool: Some("plant export-fmu (Resonant EHA HIL bench)".into()),
        variable_naming_convention: Some("structured".into()),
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

/// The model description into `buf` (`cap` bytes), for `plant export-fmu`: its length in bytes
/// (without a NUL; copied only where it fits), or 0 where it could not be made.
///
/// # Safety
/// `buf` is null or valid for `cap` bytes of writing.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn resonant_eha_plant_model_description(buf: *mut u8, cap: usize) -> usize {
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

    /// The dotted keys of a parameter file, `section.key`.
    fn file_keys() -> Vec<String> {
        let table: toml::Table = toml::from_str(&Params::table3().to_toml()).unwrap();
        let mut keys = Vec::new();
        for (section, fields) in table {
            for key in fields.as_table().unwrap().keys() {
                keys.push(format!("{section}.{key}"));
            }
        }
        keys.sort();
        keys
    }

    #[test]
    fn every_key_of_the_parameter_file_is_a_parameter_and_every_number_has_its_unit() {
        let xml = model_description().unwrap();
        let md: Fmi3ModelDescription = fmi::schema::deserialize(&xml).unwrap();
        let vars = &md.model_variables.variables;
        let name = |v: &Variable| match v {
            Variable::Float64(f) => f.name.clone(),
            Variable::Boolean(b) => b.name.clone(),
            Variable::UInt32(u) => u.name.clone(),
            other => format!("{other:?}"),
        };
        let mut dotted: Vec<String> = vars.iter().map(name).filter(|n| n.contains('.')).collect();
        dotted.sort();
        assert_eq!(dotted, file_keys());
        for v in vars {
            if let Variable::Float64(f) = v {
                assert!(f.unit.is_some(), "{} has no unit", f.name);
            }
        }
        assert!(xml.contains(r#"name="cylinder.area_m2""#) && xml.contains(r#"unit="m2""#), "{xml}");
    }
}
