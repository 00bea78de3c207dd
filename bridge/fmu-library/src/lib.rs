//! What the bench's FMU libraries share (`controller/fmu`, our adaptive law; `plant/fmu`, the
//! rig): the frame of their model descriptions (FMI 3.0 co-simulation, units declared, the
//! parameters' ranges), the C function through which an export asks a staged library for its
//! description (`bridge_runtime::fmu_pack`), and an error logged through the importer's callback.

use fmi::fmi3::{Fmi3Error, Fmi3Status};
use fmi::schema::fmi3::{BaseUnit, Fmi3CoSimulation, Fmi3ModelDescription, Fmi3Unit, UnitDefinitions, Variable};
use fmi_export::fmi3::{Context, DefaultLoggingCategory, Model, UserModel};

/// A unit: its name, its exponents of kg, m, s, A and rad, and its factor to them.
#[derive(Debug, Clone, Copy)]
pub struct Unit {
    /// Its name, as the variables' `unit` gives it.
    pub name: &'static str,
    /// The exponents of kg, m, s, A, rad.
    pub exponents: [i32; 5],
    /// The factor to the base units (1 for SI).
    pub factor: f64,
}

/// A parameter's declared min and max (none: unbounded above).
pub type Range = (f64, Option<f64>);

/// Who a model is and what it declares beyond the derive's variables.
pub struct Frame<'a> {
    /// `modelName`.
    pub model_name: &'a str,
    /// `description`.
    pub description: &'a str,
    /// `generationTool`.
    pub generation_tool: &'a str,
    /// `variableNamingConvention`: `flat` or `structured`.
    pub naming: &'a str,
    /// `modelIdentifier`: the library's name.
    pub model_identifier: &'a str,
    /// `version` and `license`: the crate's.
    pub version: &'a str,
    /// The crate's license.
    pub license: &'a str,
    /// The units the variables use.
    pub units: &'a [Unit],
    /// Each float's unit (none: a number without one).
    pub unit_of: &'a dyn Fn(&str) -> Option<&'static str>,
    /// Each parameter's min and max (none: not declared).
    pub range_of: &'a dyn Fn(&str) -> Option<Range>,
}

/// The model description of `M`, framed by `f`, as XML.
pub fn model_description<M: Model>(f: &Frame) -> Result<String, String> {
    let meta = M::build_toplevel_metadata();
    let mut variables = meta.model_variables;
    for v in &mut variables.variables {
        if let Variable::Float64(x) = v {
            x.unit = (f.unit_of)(&x.name).map(str::to_string);
            if let Some((min, max)) = (f.range_of)(&x.name) {
                (x.min, x.max) = (Some(min), max);
            }
        }
    }
    let units = f.units.iter().map(|u| {
        let [kg, m, s, a, rad] = u.exponents.map(|e| (e != 0).then_some(e));
        let factor = (u.factor != 1.0).then_some(u.factor);
        let base = BaseUnit { kg, m, s, a, rad, factor, ..BaseUnit::default() };
        Fmi3Unit { name: u.name.to_string(), base_unit: Some(base), ..Fmi3Unit::default() }
    });
    let md = Fmi3ModelDescription {
        fmi_version: "3.0".into(),
        model_name: f.model_name.into(),
        instantiation_token: M::INSTANTIATION_TOKEN.into(),
        description: Some(f.description.into()),
        version: Some(f.version.into()),
        license: Some(f.license.into()),
        generation_tool: Some(f.generation_tool.into()),
        variable_naming_convention: Some(f.naming.into()),
        co_simulation: Some(Fmi3CoSimulation {
            model_identifier: f.model_identifier.into(),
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

/// What a library's description function does with `describe`'s XML: writes it into `buf`
/// (`cap` bytes) where it fits, and returns its length in bytes (without a NUL), or 0 where it
/// could not be made (an error, or a panic caught here).
///
/// # Safety
/// `buf` is null or valid for `cap` bytes of writing.
pub unsafe fn write_description(
    buf: *mut u8,
    cap: usize,
    describe: impl FnOnce() -> Result<String, String> + std::panic::UnwindSafe,
) -> usize {
    let Ok(Ok(xml)) = std::panic::catch_unwind(describe) else { return 0 };
    if !buf.is_null() && xml.len() <= cap {
        // SAFETY: the caller gives `cap` writable bytes at `buf`; `xml.len() <= cap`.
        unsafe { std::ptr::copy_nonoverlapping(xml.as_ptr(), buf, xml.len()) };
    }
    xml.len()
}

/// An error of `what` (`why`), logged through the importer's callback: the status to return.
pub fn refuse<M: UserModel<LoggingCategory = DefaultLoggingCategory>>(
    context: &dyn Context<M>,
    what: &str,
    why: &str,
) -> Fmi3Error {
    let status: Fmi3Status = Fmi3Error::Error.into();
    context.log(status, DefaultLoggingCategory::default(), format_args!("{what}: {why}"));
    Fmi3Error::Error
}
