//! One FMU instance, FMI 2.0 or 3.0 co-simulation, behind the few calls the law makes: the
//! model description read once at load, then initialise, set inputs, step, read the output.
//! Nothing here allocates after [`Instance::load`].

use std::path::Path;

use fmi::fmi2::instance::{CoSimulation as _, Common as _};
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
use fmi::schema::traits::FmiModelDescription as _;
use fmi::traits::FmiImport;

use super::map::Variable;
use super::{FmuError, unpack};

/// The largest model description read, bytes.
pub const MAX_DESCRIPTION_BYTES: u64 = 16 << 20;

/// A status other than OK or warning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The call failed; the FMU is as before it (`Discard`).
    Discard,
    /// The call failed (`Error`).
    Error,
    /// The FMU cannot go on (`Fatal`).
    Fatal,
}

impl Status {
    /// The status as the FMI version spells it (`fmi2Error`, `fmi3Discard`).
    pub fn name(self, version: u8) -> String {
        let s = match self {
            Status::Discard => "Discard",
            Status::Error => "Error",
            Status::Fatal => "Fatal",
        };
        format!("fmi{version}{s}")
    }
}

impl From<fmi::fmi2::Fmi2Error> for Status {
    fn from(e: fmi::fmi2::Fmi2Error) -> Self {
        match e {
            fmi::fmi2::Fmi2Error::Discard => Status::Discard,
            fmi::fmi2::Fmi2Error::Fatal => Status::Fatal,
            _ => Status::Error,
        }
    }
}

impl From<fmi::fmi3::Fmi3Error> for Status {
    fn from(e: fmi::fmi3::Fmi3Error) -> Self {
        match e {
            fmi::fmi3::Fmi3Error::Discard => Status::Discard,
            fmi::fmi3::Fmi3Error::Fatal => Status::Fatal,
            _ => Status::Error,
        }
    }
}

/// A loaded FMU and its one co-simulation instance (the instance is dropped first: it frees
/// itself through the library the import keeps on disk).
#[allow(clippy::large_enum_variant)] // one per process, made once: its size costs nothing
pub enum Instance {
    /// FMI 2.0.
    V2(fmi::fmi2::instance::InstanceCS, fmi::fmi2::import::Fmi2Import),
    /// FMI 3.0.
    V3(fmi::fmi3::instance::InstanceCS, fmi::fmi3::import::Fmi3Import),
}

impl Instance {
    /// Unpacks the FMU into a fresh folder inside `unpack_in` (removed with the import) and
    /// instantiates it for co-simulation.
    pub fn load(fmu: &Path, unpack_in: &Path) -> Result<(Self, Vec<Variable>), FmuError> {
        let model = |why: String| FmuError::Model { path: fmu.to_path_buf(), why };
        let dir = tempfile::Builder::new()
            .prefix(unpack::FOLDER_PREFIX)
            .tempdir_in(unpack_in)
            .map_err(|e| model(format!("a folder to unpack into, in {}: {e}", unpack_in.display())))?;
        unpack::unpack(fmu, dir.path())?;
        let xml_path = dir.path().join("modelDescription.xml");
        let xml = bridge_runtime::files::read_capped(&xml_path, MAX_DESCRIPTION_BYTES)
            .map_err(|e| model(format!("modelDescription.xml: {e}")))?;
        let version = fmi::schema::minimal::MinModelDescription::deserialize(&xml)
            .map_err(|e| model(format!("modelDescription.xml: {e}")))?
            .major_version()
            .map_err(|e| model(e.to_string()))?;
        match version {
            fmi::schema::MajorVersion::FMI2 => {
                let import = fmi::fmi2::import::Fmi2Import::new(dir, &xml).map_err(|e| model(e.to_string()))?;
                if import.model_description().co_simulation.is_none() {
                    return Err(model(not_cs(import.model_description().model_exchange.is_some())));
                }
                let vars = super::description::fmi2_variables(import.model_description(), &xml);
                let inst = import.instantiate_cs("controller", false, false).map_err(|e| model(e.to_string()))?;
                Ok((Instance::V2(inst, import), vars))
            }
            fmi::schema::MajorVersion::FMI3 => {
                let import = fmi::fmi3::import::Fmi3Import::new(dir, &xml).map_err(|e| model(e.to_string()))?;
                if import.model_description().co_simulation.is_none() {
                    return Err(model(not_cs(import.model_description().model_exchange.is_some())));
                }
                let vars = super::description::fmi3_variables(import.model_description());
                let inst = import
                    .instantiate_cs("controller", false, false, false, false, &[])
                    .map_err(|e| model(e.to_string()))?;
                Ok((Instance::V3(inst, import), vars))
            }
            other => Err(model(format!("FMI {other:?} is not supported: FMI 2.0 or 3.0 co-simulation"))),
        }
    }

    /// The FMI major version, 2 or 3.
    pub fn version(&self) -> u8 {
        match self {
            Instance::V2(..) => 2,
            Instance::V3(..) => 3,
        }
    }

    /// The model's name.
    pub fn model_name(&self) -> &str {
        match self {
            Instance::V2(_, i) => &i.model_description().model_name,
            Instance::V3(_, i) => &i.model_description().model_name,
        }
    }

    /// Initialises at `t0`: parameters' start values, then the inputs, then the end of
    /// initialisation (FMI 3: into step mode).
    pub fn initialise(
        &mut self,
        t0: f64,
        params: &[(u32, f64)],
        vrs: &[u32],
        values: &[f64],
    ) -> Result<(), (Status, &'static str)> {
        match self {
            Instance::V2(inst, _) => {
                for (vr, v) in params {
                    inst.set_real(&[*vr], &[*v]).map_err(|e| (e.into(), "set parameter"))?;
                }
                inst.setup_experiment(None, t0, None).map_err(|e| (e.into(), "setupExperiment"))?;
                inst.enter_initialization_mode().map_err(|e| (e.into(), "enterInitializationMode"))?;
                inst.set_real(vrs, values).map_err(|e| (e.into(), "set inputs"))?;
                inst.exit_initialization_mode().map_err(|e| (e.into(), "exitInitializationMode"))?;
            }
            Instance::V3(inst, _) => {
                for (vr, v) in params {
                    inst.set_float64(&[*vr], &[*v]).map_err(|e| (e.into(), "set parameter"))?;
                }
                inst.enter_initialization_mode(None, t0, None).map_err(|e| (e.into(), "enterInitializationMode"))?;
                inst.set_float64(vrs, values).map_err(|e| (e.into(), "set inputs"))?;
                inst.exit_initialization_mode().map_err(|e| (e.into(), "exitInitializationMode"))?;
            }
        }
        Ok(())
    }

    /// Sets Float64/Real variables.
    pub fn set_inputs(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Status> {
        match self {
            Instance::V2(inst, _) => inst.set_real(vrs, values).map(drop).map_err(Status::from),
            Instance::V3(inst, _) => inst.set_float64(vrs, values).map(drop).map_err(Status::from),
        }
    }

    /// One step from `t` of `h` seconds.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Status> {
        match self {
            Instance::V2(inst, _) => inst.do_step(t, h, true).map(drop).map_err(Status::from),
            Instance::V3(inst, _) => {
                let (mut event, mut terminate, mut early, mut last) = (false, false, false, t);
                inst.do_step(t, h, true, &mut event, &mut terminate, &mut early, &mut last)
                    .map(drop)
                    .map_err(Status::from)
            }
        }
    }

    /// A Float64/Real variable's value.
    pub fn output(&mut self, vr: u32) -> Result<f64, Status> {
        let mut v = [0.0];
        match self {
            Instance::V2(inst, _) => inst.get_real(&[vr], &mut v).map(drop).map_err(Status::from)?,
            Instance::V3(inst, _) => inst.get_float64(&[vr], &mut v).map(drop).map_err(Status::from)?,
        }
        Ok(v[0])
    }

    /// Back to the instantiated state, for another plant run.
    pub fn reset(&mut self) -> Result<(), Status> {
        match self {
            Instance::V2(inst, _) => inst.reset().map(drop).map_err(Status::from),
            Instance::V3(inst, _) => inst.reset().map(drop).map_err(Status::from),
        }
    }
}

/// Why an FMU without co-simulation is refused.
fn not_cs(has_me: bool) -> String {
    if has_me {
        "is model exchange only: the bench runs co-simulation FMUs, which bring their own solver (export it with FMUType 'CS')".into()
    } else {
        "declares no co-simulation interface".into()
    }
}
