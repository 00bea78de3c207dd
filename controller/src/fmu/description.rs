//! What the bench needs of an FMU's variables, from its model description: names, value
//! references, causality, whether tunable, whether a float, the declared range and unit.

use fmi::schema::fmi2::{Fmi2ModelDescription, ScalarVariableElement, Variability as V2};
use fmi::schema::fmi3::{AbstractVariableTrait as _, Causality as C3, Fmi3ModelDescription, Variability as V3};

use super::map::{Causality, Variable};

/// The variables of an FMI 2.0 model; `xml` is its text, for the Reals' `min`, `max` and
/// `unit`, which the schema crate does not read.
pub fn fmi2_variables(md: &Fmi2ModelDescription, xml: &str) -> Vec<Variable> {
    let ranges = fmi2_real_attributes(xml);
    md.get_model_variables()
        .map(|v| {
            use fmi::schema::fmi2::Causality as C;
            let causality = match v.causality {
                C::Input => Causality::Input,
                C::Output => Causality::Output,
                C::Parameter => Causality::Parameter,
                _ => Causality::Other,
            };
            let attrs = ranges.iter().find(|r| r.name == v.name);
            Variable {
                name: v.name.clone(),
                vr: v.value_reference,
                causality,
                tunable: v.variability == Some(V2::Tunable),
                is_float: matches!(v.elem, ScalarVariableElement::Real(_)),
                min: attrs.and_then(|a| a.min),
                max: attrs.and_then(|a| a.max),
                unit: attrs.and_then(|a| a.unit.clone()),
                start: match &v.elem {
                    ScalarVariableElement::Real(r) => r.start,
                    _ => None,
                },
            }
        })
        .collect()
}

/// The variables of an FMI 3.0 model (its Float64s carry their range and unit; other types are
/// listed as not floats, so that a map naming one is refused by name).
pub fn fmi3_variables(md: &Fmi3ModelDescription) -> Vec<Variable> {
    let causality = |c: C3| match c {
        C3::Input => Causality::Input,
        C3::Output => Causality::Output,
        C3::Parameter => Causality::Parameter,
        _ => Causality::Other,
    };
    let mut vars: Vec<Variable> = md
        .model_variables
        .float64()
        .into_iter()
        .map(|v| Variable {
            name: v.name.clone(),
            vr: v.value_reference,
            causality: causality(v.causality()),
            tunable: v.variability() == V3::Tunable,
            is_float: true,
            min: v.min,
            max: v.max,
            unit: v.unit.clone(),
            start: v.start.as_ref().and_then(|s| s.0.first().copied()),
        })
        .collect();
    for v in md.model_variables.iter_abstract() {
        if !vars.iter().any(|f| f.name == v.name()) {
            vars.push(Variable {
                name: v.name().to_string(),
                vr: v.value_reference(),
                causality: causality(v.causality()),
                tunable: v.variability() == V3::Tunable,
                is_float: false,
                min: None,
                max: None,
                unit: None,
                start: None,
            });
        }
    }
    vars
}

/// A ScalarVariable's Real attributes.
#[derive(Debug, Default, PartialEq)]
struct RealAttributes {
    name: String,
    min: Option<f64>,
    max: Option<f64>,
    unit: Option<String>,
}

/// The `min`, `max` and `unit` of each `<ScalarVariable name=..><Real .../>` of an FMI 2.0
/// model description (a malformed document gives what was read before the fault: the schema
/// crate has refused it already).
fn fmi2_real_attributes(xml: &str) -> Vec<RealAttributes> {
    use xmlparser::Token;
    let (mut out, mut element) = (Vec::new(), String::new());
    for token in xmlparser::Tokenizer::from(xml) {
        let Ok(token) = token else { break };
        match token {
            Token::ElementStart { local, .. } => {
                element = local.as_str().to_string();
                if element == "ScalarVariable" {
                    out.push(RealAttributes::default());
                }
            }
            Token::Attribute { local, value, .. } => {
                let Some(last) = out.last_mut() else { continue };
                match (element.as_str(), local.as_str()) {
                    ("ScalarVariable", "name") => last.name = value.as_str().to_string(),
                    ("Real", "min") => last.min = value.as_str().parse().ok(),
                    ("Real", "max") => last.max = value.as_str().parse().ok(),
                    ("Real", "unit") => last.unit = Some(value.as_str().to_string()),
                    _ => {}
                }
            }
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use fmi::schema::traits::FmiModelDescription as _;

    use super::*;

    #[test]
    fn an_fmi3_float_with_a_unit_of_its_own_is_read_with_it() {
        let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{x}">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="load_cell_force_n" valueReference="1" causality="input" unit="N" quantity="Force" start="0"/>
    <Float64 name="gain" valueReference="2" causality="parameter" variability="tunable" unit="1" min="0" max="1" start="0.5"/>
    <Int32 name="n" valueReference="3" causality="parameter" variability="fixed" start="1"/>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;
        let md = Fmi3ModelDescription::deserialize(xml).unwrap();
        let vars = fmi3_variables(&md);
        let by = |n: &str| vars.iter().find(|v| v.name == n).unwrap();
        assert_eq!(by("load_cell_force_n").unit.as_deref(), Some("N"));
        let gain = by("gain");
        assert_eq!((gain.tunable, gain.min, gain.max, gain.start), (true, Some(0.0), Some(1.0), Some(0.5)));
        assert!(!by("n").is_float);
    }

    #[test]
    fn an_fmi2_reals_range_and_unit_are_read_by_name() {
        let xml = r#"<fmiModelDescription><ModelVariables>
            <ScalarVariable name="a" valueReference="0"><Real unit="N" min="-1" max="2.5"/></ScalarVariable>
            <ScalarVariable name="b" valueReference="1"><Integer min="0"/></ScalarVariable>
        </ModelVariables></fmiModelDescription>"#;
        let a = fmi2_real_attributes(xml);
        assert_eq!(a.len(), 2);
        assert_eq!(a[0], RealAttributes { name: "a".into(), min: Some(-1.0), max: Some(2.5), unit: Some("N".into()) });
        assert_eq!(a[1], RealAttributes { name: "b".into(), ..RealAttributes::default() });
    }
}
