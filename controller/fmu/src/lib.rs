//! Our adaptive controller as an FMI 3.0 co-simulation FMU, for Simulink, Modelica tools, FMPy
//! and this bench's own `--controller-fmu`: the library `controller export-fmu` packs with its
//! model description.
//!
//! The same law as `controller run --mode adaptive` (`controller::Controller`), sampled at the
//! communication step: the inputs are the contract's fields (named as the contract names them),
//! and the output `torque_demand_nm` after each step is the law's answer to the inputs set before
//! it; initialisation answers the inputs set in it (the first sample). The law's live-tunable
//! numbers are tunable parameters, the drive's ratings and the preload ramp fixed ones; their
//! start values are our defaults or those an export baked in ([`baked`]).
//!
//! - [`baked`]: the start values an export baked into the FMU's resources;
//! - [`description`]: the model description, units and ranges declared.

use bridge::{Channels, SensorSample};
use controller::ControlLaw;
use controller::cli::{ModeArgs, ModeName};
use fmi::fmi3::Fmi3Error;
use fmi_export::FmuModel;
use fmi_export::fmi3::{CSDoStepResult, Context, DefaultLoggingCategory, UserModel};
use fmu_library::refuse;

pub mod baked;
pub mod description;

/// The FMU's `modelIdentifier`: this library's name.
pub const MODEL_IDENTIFIER: &str = controller::fmu::export::LIBRARY.model_identifier;

/// Adaptive cancellation of the transmitted force at the excitation frequency (the paper's
/// procedure made adaptive), as `controller run --mode adaptive` runs it.
#[derive(FmuModel, Default, Debug)]
#[model(co_simulation = true, model_exchange = false, user_model = false)]
pub struct Adaptive {
    /// Simulated time at the end of the plant's tick, s (the sample's `sim_time_s`).
    #[variable(causality = Input, start = 0.0)]
    sim_time_s: f64,
    /// Load cell force, the net transmitted force of eq 27, N.
    #[variable(causality = Input, start = 0.0)]
    load_cell_force_n: f64,
    /// Pressure in line 1, absolute, Pa.
    #[variable(causality = Input, start = 0.0)]
    p1_pa: f64,
    /// Pressure in line 2, absolute, Pa.
    #[variable(causality = Input, start = 0.0)]
    p2_pa: f64,
    /// Resolver angle of the motor rotor within one revolution, rad.
    #[variable(causality = Input, start = 0.0)]
    resolver_angle_rad: f64,
    /// Test machine displacement (its LVDT), m.
    #[variable(causality = Input, start = 0.0)]
    test_machine_position_m: f64,
    /// Cylinder extension, m.
    #[variable(causality = Input, start = 0.0)]
    cylinder_extension_m: f64,
    /// Motor speed, rad/s.
    #[variable(causality = Input, start = 0.0)]
    motor_speed_rad_per_s: f64,
    /// Motor current, A.
    #[variable(causality = Input, start = 0.0)]
    motor_current_a: f64,
    /// Torque the drive applied during the tick, N·m.
    #[variable(causality = Input, start = 0.0)]
    applied_torque_nm: f64,
    /// Torque demand to the drive: the law's answer to the inputs, N·m.
    #[variable(causality = Output, initial = Calculated)]
    torque_demand_nm: f64,
    /// Newton step μ of each update, in (0, 1].
    #[variable(causality = Parameter, variability = Tunable, start = baked::start(|m| m.gain))]
    gain: f64,
    /// Weight of each secant measurement of the secondary path, in [0, 1] (0: the linear
    /// model's estimate, eq 5).
    #[variable(causality = Parameter, variability = Tunable, start = baked::start(|m| m.identification))]
    identification: f64,
    /// Mean torque T0 (the preload), N·m, within the drive's continuous rating.
    #[variable(causality = Parameter, variability = Tunable, start = baked::start(|m| m.mean_torque_nm))]
    mean_torque_nm: f64,
    /// The excitation frequency if known, Hz; 0: estimated from the test machine's LVDT.
    #[variable(causality = Parameter, variability = Fixed, start = baked::start(|m| m.torque_freq_hz.unwrap_or(0.0)))]
    torque_freq_hz: f64,
    /// The drive's peak torque, N·m.
    #[variable(causality = Parameter, variability = Fixed, start = baked::start(|m| m.peak_torque_nm))]
    peak_torque_nm: f64,
    /// The drive's continuous (RMS) torque, N·m.
    #[variable(causality = Parameter, variability = Fixed, start = baked::start(|m| m.continuous_torque_nm))]
    continuous_torque_nm: f64,
    /// The largest rate of change of the torque demand, N·m/s.
    #[variable(causality = Parameter, variability = Fixed, start = baked::start(|m| m.slew_nm_per_s))]
    slew_nm_per_s: f64,
    /// Ramp time of the preload at start, s.
    #[variable(causality = Parameter, variability = Fixed, start = baked::start(|m| m.preload_ramp_s))]
    preload_ramp_s: f64,
    /// The law, made when initialisation ends (from the parameters then).
    #[variable(skip = true)]
    law: Option<controller::Controller>,
    /// Samples answered.
    #[variable(skip = true)]
    seq: u64,
}

impl Adaptive {
    /// The law's settings from the parameters' values.
    fn mode(&self) -> Result<controller::Mode, String> {
        let mut m = baked::defaults()?;
        m.mode = Some(ModeName::Adaptive);
        (m.gain, m.identification, m.mean_torque_nm) = (self.gain, self.identification, self.mean_torque_nm);
        m.torque_freq_hz = (self.torque_freq_hz != 0.0).then_some(self.torque_freq_hz);
        (m.peak_torque_nm, m.continuous_torque_nm) = (self.peak_torque_nm, self.continuous_torque_nm);
        (m.slew_nm_per_s, m.preload_ramp_s) = (self.slew_nm_per_s, self.preload_ramp_s);
        check_fixed(&m)?;
        m.mode(ModeName::Adaptive, 0.0).map_err(|e| e.to_string())
    }

    /// The tunable parameters' values now, in the law's names.
    fn tunable(&self) -> [(&'static str, f64); 3] {
        [("gain", self.gain), ("identification", self.identification), ("mean-torque-nm", self.mean_torque_nm)]
    }

    /// Hands the law the tunable parameters that changed since the last step, each within its
    /// range.
    fn retune(&mut self) -> Result<(), String> {
        let values = self.tunable();
        let Some(law) = self.law.as_mut() else { return Err("the law was not initialised".into()) };
        for (name, value) in values {
            if law.parameter(name) == Some(value) {
                continue;
            }
            let spec = law.parameters().iter().find(|p| p.name == name).copied();
            let spec = spec.ok_or_else(|| format!("the law has no parameter `{name}`"))?;
            spec.range.check(value).map_err(|why| format!("{name} = {value}: {why}"))?;
            law.set_parameter(name, value);
        }
        Ok(())
    }

    /// The law's answer to the inputs: the sample they make.
    fn answer(&mut self) -> Result<(), String> {
        let sample = SensorSample {
            seq: self.seq,
            sim_time_s: self.sim_time_s,
            channels: Channels {
                load_cell_force_n: self.load_cell_force_n,
                p1_pa: self.p1_pa,
                p2_pa: self.p2_pa,
                resolver_angle_rad: self.resolver_angle_rad,
                test_machine_position_m: self.test_machine_position_m,
                cylinder_extension_m: self.cylinder_extension_m,
                motor_speed_rad_per_s: self.motor_speed_rad_per_s,
                motor_current_a: self.motor_current_a,
            },
            applied_torque_nm: self.applied_torque_nm,
            ..SensorSample::default()
        };
        let Some(law) = self.law.as_mut() else { return Err("the law was not initialised".into()) };
        self.torque_demand_nm = ControlLaw::step(law, &sample).torque_nm;
        self.seq += 1;
        Ok(())
    }
}

/// The fixed parameters' ranges: those their flags parse with.
fn check_fixed(m: &ModeArgs) -> Result<(), String> {
    let positive = bridge::params::Range::Positive;
    for (name, v) in [("peak_torque_nm", m.peak_torque_nm), ("continuous_torque_nm", m.continuous_torque_nm)]
        .into_iter()
        .chain([("slew_nm_per_s", m.slew_nm_per_s)])
        .chain(m.torque_freq_hz.map(|f| ("torque_freq_hz", f)))
    {
        positive.check(v).map_err(|why| format!("{name} = {v}: {why}"))?;
    }
    bridge::params::Range::NonNegative
        .check(m.preload_ramp_s)
        .map(|_| ())
        .map_err(|why| format!("preload_ramp_s = {}: {why}", m.preload_ramp_s))
}

impl UserModel for Adaptive {
    type LoggingCategory = DefaultLoggingCategory;

    /// Initialisation ends: the law is made from the parameters and answers the inputs set.
    fn configurate(&mut self, context: &dyn Context<Self>) -> Result<(), Fmi3Error> {
        if let Some(why) = baked::error() {
            return Err(refuse(context, "the baked start values", why));
        }
        let mode = self.mode().map_err(|why| refuse(context, "the parameters", &why))?;
        let law = controller::Controller::new(mode);
        for p in law.parameters() {
            let v = law.parameter(p.name).unwrap_or(f64::NAN);
            p.range.check(v).map_err(|why| refuse(context, "the parameters", &format!("{} = {v}: {why}", p.name)))?;
        }
        (self.law, self.seq) = (Some(law), 0);
        self.answer().map_err(|why| refuse(context, "the first answer", &why))
    }

    /// One sample: the tunable parameters taken, the inputs answered.
    fn do_step(
        &mut self,
        context: &mut dyn Context<Self>,
        current_communication_point: f64,
        communication_step_size: f64,
        _no_set_fmu_state_prior_to_current_point: bool,
    ) -> Result<CSDoStepResult, Fmi3Error> {
        let end = current_communication_point + communication_step_size;
        if !end.is_finite() || communication_step_size < 0.0 {
            return Err(refuse(context, "doStep", "a step of finite, non-negative length"));
        }
        self.retune().map_err(|why| refuse(context, "a tunable parameter", &why))?;
        self.answer().map_err(|why| refuse(context, "doStep", &why))?;
        context.set_time(end);
        Ok(CSDoStepResult::completed(end))
    }
}

/// The FMI 3.0 C API of [`Adaptive`] (`fmi3InstantiateCoSimulation`, `fmi3DoStep`, ...), as
/// fmi-export makes it.
#[allow(missing_docs, clippy::all)]
mod api {
    fmi_export::export_fmu!(super::Adaptive);
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_library_is_named_as_the_fmu_says() {
        assert_eq!(env!("CARGO_CRATE_NAME"), super::MODEL_IDENTIFIER);
    }
}
