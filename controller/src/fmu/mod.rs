//! A co-simulation FMU (FMI 2.0 or 3.0) as the controller under test: a [`ControlLaw`] that our
//! runner drives like any other (handshake, numbering, stamps, accounting, live tuning, summary).
//!
//! For each sample it answers, the mapped fields of the sample are set as the FMU's inputs, one
//! step covers the simulated time since the previous answer (one tick, or several after skipped
//! samples), so that the FMU's time follows `sim_time_s`, and the mapped output is the answer.
//! The first sample of a plant run is met by the FMU's initialisation instead, at that sample's
//! time: its outputs then are those of the inputs just set. A step that fails (error, discard,
//! a NaN output, a panic of the import) is counted, the last demand held and flagged; a fatal
//! status ends the controller.

mod description;
pub mod export;
mod instance;
pub mod map;
pub mod unpack;

use std::path::{Path, PathBuf};

use bridge::params::{ParamSpec, Range};
use bridge::{SensorSample, command_flags};

pub use map::{FmuParam, MapFile};

use crate::law::{ControlLaw, Demand};
use instance::{Instance, Status};

/// Why an FMU cannot be the controller: each is bad input (exit 2), found before the run.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// The archive could not be unpacked within the caps.
    #[error("FMU {}: {why}", path.display())]
    Archive {
        /// The FMU.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// The model description refuses this use.
    #[error("FMU {}: {why}", path.display())]
    Model {
        /// The FMU.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// A variable named by the map, the contract or a parameter does not fit.
    #[error("FMU variable `{name}` {why}")]
    Variable {
        /// Its name.
        name: String,
        /// Why.
        why: String,
    },
    /// The map file could not be read.
    #[error("map file {}: {why}", path.display())]
    Map {
        /// The map file.
        path: PathBuf,
        /// Why.
        why: String,
    },
}

/// What the FMU's errors came to, kept without allocating in the loop: put in words only when
/// the summary or the runner asks.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct FmuErrors {
    /// Steps that failed: an error or discard status, a NaN output, a panic in the import.
    count: u64,
    /// The last of them: its status (none: a non-finite output), the call, the sample's time.
    last: Option<(Option<Status>, &'static str, f64)>,
    /// Whether the last was fatal: the FMU cannot go on.
    fatal: bool,
}

/// An FMU ready to run: unpacked, loaded, its ports and parameters resolved.
pub struct FmuLaw {
    instance: Instance,
    name: String,
    inputs: Vec<(u32, usize)>,
    input_vrs: Vec<u32>,
    input_values: Vec<f64>,
    output: u32,
    /// What initialisation sets first: the parameters given (--fmu-param), then the tunables'
    /// values now (a live change outlives a new plant run's reset).
    init_params: Vec<(u32, f64)>,
    /// The tunable parameters: their spec, value reference and value now.
    tunables: Vec<(ParamSpec, u32, f64)>,
    specs: Vec<ParamSpec>,
    /// The FMU's time: where its last step ended (none before a run's first sample).
    time_s: Option<f64>,
    last_torque_nm: f64,
    errors: FmuErrors,
}

/// How to load an FMU: the file, its map, its parameters' start values, and the folder it is
/// unpacked into (removed when the law is dropped).
#[derive(Debug, Clone)]
pub struct FmuSource<'a> {
    /// The .fmu file.
    pub fmu: &'a Path,
    /// The map file, if its ports are not named as the contract's fields.
    pub map: Option<&'a MapFile>,
    /// Start values of parameters, set before initialisation.
    pub params: &'a [FmuParam],
    /// The folder to unpack into (a fresh folder is made inside it).
    pub unpack_in: &'a Path,
}

impl FmuLaw {
    /// Unpacks, loads and checks the FMU: every refusal is an [`FmuError`], before the run.
    pub fn load(src: &FmuSource<'_>) -> Result<Self, FmuError> {
        let (instance, vars) = Instance::load(src.fmu, src.unpack_in)?;
        let ports = map::ports(&vars, src.map)?;
        let start_params = map::parameters(&vars, src.params)?;
        let value_now = |v: &map::Variable| {
            start_params.iter().find(|(vr, _)| *vr == v.vr).map_or(v.start.unwrap_or(f64::NAN), |(_, x)| *x)
        };
        let tunables: Vec<(ParamSpec, u32, f64)> = vars
            .iter()
            .filter(|v| v.causality == map::Causality::Parameter && v.tunable && v.is_float)
            .map(|v| (tunable_spec(v), v.vr, value_now(v)))
            .collect();
        let specs = tunables.iter().map(|(s, _, _)| *s).collect();
        // Room for every tunable, so that a live change never reallocates in the loop.
        let mut init_params = Vec::with_capacity(start_params.len() + tunables.len());
        init_params.extend_from_slice(&start_params);
        init_params.extend(tunables.iter().filter(|(_, _, v)| v.is_finite()).map(|(_, vr, v)| (*vr, *v)));
        let (input_vrs, input_values) =
            (ports.inputs.iter().map(|(vr, _)| *vr).collect(), vec![0.0; ports.inputs.len()]);
        Ok(Self {
            name: format!("fmu {}", instance.model_name()),
            instance,
            inputs: ports.inputs,
            input_vrs,
            input_values,
            output: ports.output,
            init_params,
            tunables,
            specs,
            time_s: None,
            last_torque_nm: 0.0,
            errors: FmuErrors::default(),
        })
    }

    /// The FMU's answer to `s`: initialisation at a run's first sample, a step after that.
    fn answer(&mut self, s: &SensorSample) -> Result<f64, (Status, &'static str)> {
        for (k, (_, field)) in self.inputs.iter().enumerate() {
            self.input_values[k] = map::input_value(s, *field);
        }
        let t = s.sim_time_s;
        match self.time_s {
            None => {
                self.instance.initialise(t, &self.init_params, &self.input_vrs, &self.input_values)?;
            }
            Some(t0) => {
                self.instance.set_inputs(&self.input_vrs, &self.input_values).map_err(|st| (st, "set inputs"))?;
                if t.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) {
                    return Err((Status::Error, "doStep: the sample's time is not after the last step's"));
                }
                self.instance.do_step(t0, t - t0).map_err(|st| (st, "doStep"))?;
            }
        }
        self.time_s = Some(t);
        self.instance.output(self.output).map_err(|st| (st, "get output"))
    }

    /// Counts a failed call (`status` none: a non-finite output).
    fn count(&mut self, status: Option<Status>, what: &'static str, t: f64) {
        self.errors.count += 1;
        self.errors.fatal |= status == Some(Status::Fatal);
        self.errors.last = Some((status, what, t));
    }

    /// The last error in words (`doStep: fmi2Error at 1.250000 s`).
    fn last_error(&self) -> Option<String> {
        let (status, what, t) = self.errors.last?;
        Some(match status {
            Some(st) => format!("{what}: {} at {t:.6} s", st.name(self.instance.version())),
            None => format!("{what}: not finite at {t:.6} s"),
        })
    }
}

/// A tunable parameter as live tuning lists it: its name, unit and declared range. The names
/// live as long as the process: one FMU is loaded per process, its few parameters once.
fn tunable_spec(v: &map::Variable) -> ParamSpec {
    let leak = |s: &str| -> &'static str { Box::leak(s.to_string().into_boxed_str()) };
    let (lo, hi) = (v.min.unwrap_or(f64::NEG_INFINITY), v.max.unwrap_or(f64::INFINITY));
    // A variable without a unit is a number without one: `1`, as live tuning writes it.
    let unit = v.unit.as_deref().filter(|u| !u.is_empty()).unwrap_or("1");
    ParamSpec { name: leak(&v.name), unit: leak(unit), range: Range::Closed(lo, hi) }
}

impl ControlLaw for FmuLaw {
    fn step(&mut self, s: &SensorSample) -> Demand {
        if self.errors.fatal {
            return Demand { torque_nm: self.last_torque_nm, flags: command_flags::OUTPUT_LIMITED };
        }
        // A panic of the import's own code is the FMU's error, never the runner's crash (a
        // fault inside the library's native code cannot be caught).
        let answered = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.answer(s)))
            .unwrap_or(Err((Status::Error, "a panic in the FMU's import")));
        match answered {
            Ok(torque_nm) if torque_nm.is_finite() => {
                self.last_torque_nm = torque_nm;
                Demand::torque(torque_nm)
            }
            Ok(_) => {
                self.count(None, "output", s.sim_time_s);
                Demand { torque_nm: self.last_torque_nm, flags: command_flags::OUTPUT_LIMITED }
            }
            Err((status, what)) => {
                self.count(Some(status), what, s.sim_time_s);
                Demand { torque_nm: self.last_torque_nm, flags: command_flags::OUTPUT_LIMITED }
            }
        }
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn run_started(&mut self) {
        if self.time_s.take().is_some()
            && let Err(st) = self.instance.reset()
        {
            self.count(Some(st), "reset", 0.0);
        }
        self.last_torque_nm = 0.0;
    }

    fn failure(&self) -> Option<String> {
        if self.errors.fatal { self.last_error() } else { None }
    }

    fn errors(&self) -> (u64, Option<String>) {
        (self.errors.count, self.last_error())
    }

    fn parameters(&self) -> &[ParamSpec] {
        &self.specs
    }

    fn parameter(&self, name: &str) -> Option<f64> {
        self.tunables.iter().find(|(p, _, _)| p.name == name).map(|(_, _, v)| *v)
    }

    fn set_parameter(&mut self, name: &str, value: f64) {
        let Some(i) = self.tunables.iter().position(|(p, _, _)| p.name == name) else { return };
        let vr = self.tunables[i].1;
        match self.instance.set_inputs(&[vr], &[value]) {
            Ok(()) => {
                self.tunables[i].2 = value;
                match self.init_params.iter_mut().find(|(r, _)| *r == vr) {
                    Some(p) => p.1 = value,
                    None => self.init_params.push((vr, value)),
                }
            }
            Err(st) => self.count(Some(st), "set parameter", self.time_s.unwrap_or(0.0)),
        }
    }
}
