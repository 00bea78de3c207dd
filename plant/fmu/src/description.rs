//! The FMU's model description (`modelDescription.xml`): the variables as the derive declares
//! them, with their units (`UnitDefinitions`, read off the unit each name ends in, as our names
//! carry them) and the parameters' ranges (a parameter file's), and the co-simulation interface.
//! `plant export-fmu` asks the library for it through [`resonant_eha_plant_model_description`],
//! so that the description is made by the code it describes.

use fmu_library::{Frame, Unit};
use plant::Params;

use crate::{MODEL_IDENTIFIER, ResonantEha, baked};

/// A unit of SI exponents of kg, m, s, A, rad.
const fn si(name: &'static str, exponents: [i32; 5]) -> Unit {
    Unit { name, exponents, factor: 1.0 }
}

/// The units the names end in (the ending, the unit), the longest ending first where two share
/// one.
const UNITS: [(&str, Unit); 21] = [
    ("_m3_per_s_pa", si("m3/(s.Pa)", [-1, 4, 1, 0, 0])),
    ("_m3_per_rev", Unit { name: "m3/rev", exponents: [0, 3, 0, 0, -1], factor: 1.0 / std::f64::consts::TAU }),
    ("_nm_s_per_rad", si("N.m.s/rad", [1, 2, -1, 0, -1])),
    ("_nm_per_a", si("N.m/A", [1, 2, -2, -1, 0])),
    ("_n_s_per_m", si("N.s/m", [1, 0, -1, 0, 0])),
    ("_n_per_m", si("N/m", [1, 0, -2, 0, 0])),
    ("_rad_per_s", si("rad/s", [0, 0, -1, 0, 1])),
    ("_kg_m2", si("kg.m2", [1, 2, 0, 0, 0])),
    ("_arcmin", Unit { name: "arcmin", exponents: [0, 0, 0, 0, 1], factor: std::f64::consts::PI / 10_800.0 }),
    ("_m2", si("m2", [0, 2, 0, 0, 0])),
    ("_m3", si("m3", [0, 3, 0, 0, 0])),
    ("_nm", si("N.m", [1, 2, -2, 0, 0])),
    ("_pa", si("Pa", [1, -1, -2, 0, 0])),
    ("_rad", si("rad", [0, 0, 0, 0, 1])),
    ("_hz", si("Hz", [0, 0, -1, 0, 0])),
    ("_mm", Unit { name: "mm", exponents: [0, 1, 0, 0, 0], factor: 1e-3 }),
    ("_n", si("N", [1, 1, -2, 0, 0])),
    ("_m", si("m", [0, 1, 0, 0, 0])),
    ("_s", si("s", [0, 0, 1, 0, 0])),
    ("_a", si("A", [0, 0, 0, 1, 0])),
    ("_kg", si("kg", [1, 0, 0, 0, 0])),
];

/// The unit a name ends in, if it ends in one (the independent variable `time`: s).
pub fn unit_of(name: &str) -> Option<&'static str> {
    if name == "time" {
        return Some("s");
    }
    UNITS.iter().find(|(ending, _)| name.ends_with(ending)).map(|(_, u)| u.name)
}

/// Each parameter's declared min and max: the parameter file's rules (positive ones are
/// declared from 0, the bound FMI can state), the sine's as `plant run` checks it.
fn range_of(name: &str) -> Option<(f64, Option<f64>)> {
    let p = Params::table3();
    let hz = bridge_runtime::cli::EXCITATION_HZ;
    match name {
        "freq_hz" => Some((*hz.start(), Some(*hz.end()))),
        "amplitude_mm" => Some((0.0, Some(baked::start(|p| p.cylinder.stroke_m) * 0.5e3))),
        "integration.max_substep_s" => Some((plant::params::MIN_STABLE_STEP_S, None)),
        _ => p.positive().iter().chain(p.non_negative().iter()).any(|(n, _)| *n == name).then_some((0.0, None)),
    }
}

/// The model description, as XML.
pub fn model_description() -> Result<String, String> {
    let units = UNITS.map(|(_, u)| u);
    fmu_library::model_description::<ResonantEha>(&Frame {
        model_name: "ResonantEha",
        description: "The Resonant EHA rig (An electro-hydrostatic actuator for hybrid active-passive vibration isolation): motor, gear pump, cylinder, flex plate, test machine, load cell",
        generation_tool: "plant export-fmu (Resonant EHA HIL bench)",
        naming: "structured",
        model_identifier: MODEL_IDENTIFIER,
        version: env!("CARGO_PKG_VERSION"),
        license: env!("CARGO_PKG_LICENSE"),
        units: &units,
        unit_of: &unit_of,
        range_of: &range_of,
    })
}

/// The model description into `buf` (`cap` bytes), for `plant export-fmu`: its length in bytes
/// (without a NUL; copied only where it fits), or 0 where it could not be made.
///
/// # Safety
/// `buf` is null or valid for `cap` bytes of writing.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn resonant_eha_plant_model_description(buf: *mut u8, cap: usize) -> usize {
    // SAFETY: the caller's promise, passed on.
    unsafe { fmu_library::write_description(buf, cap, model_description) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi::schema::fmi3::{Fmi3ModelDescription, Variable};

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
