//! Which FMU variable is which contract field: by name where the FMU names its ports as the
//! contract does, else from a map file (`[map]`, `FMU variable = "contract field"`); and the
//! parameters the user sets (`--fmu-param`) checked against their declared range.

use std::collections::BTreeMap;
use std::path::Path;

use bridge::SensorSample;

use super::FmuError;

/// The contract field of a controller's answer.
pub const OUTPUT_FIELD: &str = "torque_demand_nm";

/// The largest map file read, bytes.
pub const MAX_MAP_BYTES: u64 = 64 << 10;

/// A sample's fields an FMU input can take, by their contract names: the time, the channels
/// (by [`bridge::Channels::NAMES`], in order), the applied torque.
pub const INPUT_FIELDS: [&str; 10] = {
    let mut fields = [""; 10];
    fields[0] = "sim_time_s";
    let mut i = 0;
    while i < bridge::Channels::NAMES.len() {
        fields[i + 1] = bridge::Channels::NAMES[i];
        i += 1;
    }
    fields[9] = "applied_torque_nm";
    fields
};

/// The value of the input field `INPUT_FIELDS[i]` in `s`.
#[inline]
pub fn input_value(s: &SensorSample, i: usize) -> f64 {
    match i {
        0 => s.sim_time_s,
        9 => s.applied_torque_nm,
        _ => s.channels.as_array().get(i - 1).copied().unwrap_or(f64::NAN),
    }
}

/// What the bench needs to know of one FMU variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name in the model description.
    pub name: String,
    /// Its value reference.
    pub vr: u32,
    /// Its causality.
    pub causality: Causality,
    /// Whether it may change between two steps (FMI `variability="tunable"`).
    pub tunable: bool,
    /// Whether it is a Float64 (FMI 3) or Real (FMI 2).
    pub is_float: bool,
    /// Its declared range, if any.
    pub min: Option<f64>,
    /// Its declared range, if any.
    pub max: Option<f64>,
    /// Its declared unit, if any.
    pub unit: Option<String>,
    /// Its start value, if it declares one.
    pub start: Option<f64>,
}

/// A variable's causality, as far as the bench cares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// An input.
    Input,
    /// An output.
    Output,
    /// A parameter.
    Parameter,
    /// Anything else (local, independent, calculated parameter, structural parameter).
    Other,
}

/// The map file: `[map]`, FMU variable = contract field.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// FMU variable name → contract field name.
    pub map: BTreeMap<String, String>,
}

impl MapFile {
    /// Reads a map file.
    pub fn load(path: &Path) -> Result<Self, FmuError> {
        let bad = |why: String| FmuError::Map { path: path.to_path_buf(), why };
        let text = bridge_runtime::files::read_capped(path, MAX_MAP_BYTES).map_err(|e| bad(e.to_string()))?;
        toml::from_str(&text).map_err(|e| bad(bridge_runtime::cli::one_line(&e.to_string())))
    }
}

/// The FMU's inputs and output, resolved to value references.
#[derive(Debug, Clone, PartialEq)]
pub struct Ports {
    /// The inputs set before each step: (value reference, index into [`INPUT_FIELDS`]).
    pub inputs: Vec<(u32, usize)>,
    /// The output read after each step: the torque demand.
    pub output: u32,
}

/// Resolves the ports of `vars`: by `map` where given, else by the contract's names.
pub fn ports(vars: &[Variable], map: Option<&MapFile>) -> Result<Ports, FmuError> {
    let pairs: Vec<(&str, &str)> = match map {
        Some(m) => m.map.iter().map(|(v, f)| (v.as_str(), f.as_str())).collect(),
        None => vars
            .iter()
            .filter(|v| INPUT_FIELDS.contains(&v.name.as_str()) || v.name == OUTPUT_FIELD)
            .map(|v| (v.name.as_str(), v.name.as_str()))
            .collect(),
    };
    let mut inputs = Vec::new();
    let mut output = None;
    for (name, field) in pairs {
        let var = vars
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| FmuError::Variable { name: name.to_string(), why: "the FMU has no such variable".into() })?;
        let refuse = |why: String| FmuError::Variable { name: name.to_string(), why };
        if !var.is_float {
            return Err(refuse("is not a Float64 (FMI 3) or Real (FMI 2)".into()));
        }
        if field == OUTPUT_FIELD {
            if var.causality != Causality::Output {
                return Err(refuse(format!("gives {OUTPUT_FIELD}, but is not an output")));
            }
            if output.replace(var.vr).is_some() {
                return Err(refuse(format!("is a second variable mapped to {OUTPUT_FIELD}")));
            }
        } else if let Some(i) = INPUT_FIELDS.iter().position(|f| *f == field) {
            if var.causality != Causality::Input {
                return Err(refuse(format!("takes {field}, but is not an input")));
            }
            inputs.push((var.vr, i));
        } else {
            return Err(refuse(format!(
                "is mapped to `{field}`, which is no contract field (inputs: {}; the output: {OUTPUT_FIELD})",
                INPUT_FIELDS.join(", ")
            )));
        }
    }
    let output = output.ok_or_else(|| FmuError::Variable {
        name: OUTPUT_FIELD.into(),
        why: match map {
            Some(_) => "no FMU output is mapped to it (`Out1 = \"torque_demand_nm\"` under [map])".into(),
            None => "the FMU has no output of that name: give a map file (--fmu-map)".into(),
        },
    })?;
    Ok(Ports { inputs, output })
}

/// A parameter's start value given on the command line: `NAME=VALUE`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(try_from = "String", into = "String")]
pub struct FmuParam {
    /// The parameter's name in the FMU.
    pub name: String,
    /// Its start value.
    pub value: f64,
}

impl std::str::FromStr for FmuParam {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (name, value) = s.split_once('=').ok_or_else(|| format!("`{s}` is not NAME=VALUE"))?;
        let value: f64 = value.trim().parse().map_err(|_| format!("`{value}` is not a number"))?;
        if name.trim().is_empty() || !value.is_finite() {
            return Err(format!("`{s}`: a name and a finite value"));
        }
        Ok(Self { name: name.trim().to_string(), value })
    }
}

impl TryFrom<String> for FmuParam {
    type Error = String;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<FmuParam> for String {
    fn from(p: FmuParam) -> Self {
        format!("{}={}", p.name, p.value)
    }
}

/// The value references of `params`, each checked: a parameter of the FMU, a float, within its
/// declared min and max.
pub fn parameters(vars: &[Variable], params: &[FmuParam]) -> Result<Vec<(u32, f64)>, FmuError> {
    params
        .iter()
        .map(|p| {
            let refuse = |why: String| FmuError::Variable { name: p.name.clone(), why };
            let v =
                vars.iter().find(|v| v.name == p.name).ok_or_else(|| refuse("the FMU has no such variable".into()))?;
            if v.causality != Causality::Parameter || !v.is_float {
                return Err(refuse("is not a Float64/Real parameter".into()));
            }
            check_range(v, p.value).map_err(refuse)?;
            Ok((v.vr, p.value))
        })
        .collect()
}

/// Whether `value` lies within `v`'s declared min and max.
pub fn check_range(v: &Variable, value: f64) -> Result<(), String> {
    let (lo, hi) = (v.min.unwrap_or(f64::NEG_INFINITY), v.max.unwrap_or(f64::INFINITY));
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(format!("{value} is outside its declared range [{lo}, {hi}]"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parameter_is_name_equals_a_finite_number() {
        assert_eq!("k=1e-4".parse::<FmuParam>(), Ok(FmuParam { name: "k".into(), value: 1e-4 }));
        assert_eq!(" T0 = -2 ".parse::<FmuParam>().map(|p| p.value), Ok(-2.0));
        for bad in ["k", "=1", "k=x", "k=NaN", "k=inf"] {
            assert!(bad.parse::<FmuParam>().is_err(), "{bad}");
        }
        let p = FmuParam { name: "gain".into(), value: 0.1 + 0.2 };
        assert_eq!(String::from(p.clone()).parse::<FmuParam>(), Ok(p), "it hands on exactly");
    }

    #[test]
    fn every_input_field_reads_its_channel() {
        let mut s = SensorSample { sim_time_s: 1.5, applied_torque_nm: -2.0, ..SensorSample::default() };
        s.channels = bridge::Channels::from_array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        let values: Vec<f64> = (0..INPUT_FIELDS.len()).map(|i| input_value(&s, i)).collect();
        assert_eq!(values, [1.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, -2.0]);
        assert_eq!((INPUT_FIELDS[1], INPUT_FIELDS[9]), ("load_cell_force_n", "applied_torque_nm"));
    }
}
