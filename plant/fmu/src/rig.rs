//! The FMU's behaviour: its parameters made a parameter set (checked as a parameter file is),
//! the test machine's excitation, and each step one tick of the plant.

use std::f64::consts::TAU;

use fmi::fmi3::Fmi3Error;
use fmi_export::fmi3::{CSDoStepResult, Context, DefaultLoggingCategory, UserModel};
use fmu_library::refuse;
use plant::excitation::Tone;
use plant::{Excitation, Output, Params, Plant};

use crate::ResonantEha;

/// `excitation`: the test machine's sine of `freq_hz` and `amplitude_mm`.
pub const SINE: &str = "sine";
/// `excitation`: the test machine at `test_machine_position_input_m`.
pub const INPUT: &str = "input";
/// The longest communication step taken, s (a longer one is refused: split it).
pub const MAX_STEP_S: f64 = 60.0;

/// `plant run`'s sine: its frequency (Hz) and amplitude (mm) by default.
pub fn default_excitation() -> (f64, f64) {
    plant::cli::RunArgs::defaults().map_or((f64::NAN, f64::NAN), |a| (a.excitation.freq_hz, a.excitation.amplitude_mm))
}

/// The rig between two steps.
#[derive(Debug)]
pub struct Rig {
    plant: Plant,
    /// The sine's frequency (Hz) and amplitude (mm) the excitation has now.
    sine: (f64, f64),
    /// Half the cylinder's stroke, the sine's largest amplitude, mm.
    half_stroke_mm: f64,
    /// The position input at the last communication point: (time, s; position, m).
    last_input: Option<(f64, f64)>,
}

impl ResonantEha {
    /// The parameter set the parameters make, checked as a parameter file is.
    pub fn params(&self) -> Result<Params, String> {
        let mut p = Params::table3();
        p.flex_plate.stiffness_n_per_m = self.flex_plate_stiffness_n_per_m;
        let c = &mut p.cylinder;
        (c.area_m2, c.chamber1_volume_m3, c.chamber2_volume_m3) =
            (self.cylinder_area_m2, self.cylinder_chamber1_volume_m3, self.cylinder_chamber2_volume_m3);
        (c.leakage_m3_per_s_pa, c.coulomb_friction_n) =
            (self.cylinder_leakage_m3_per_s_pa, self.cylinder_coulomb_friction_n);
        (c.transition_damping_n_s_per_m, c.stroke_m) =
            (self.cylinder_transition_damping_n_s_per_m, self.cylinder_stroke_m);
        let q = &mut p.pump;
        (q.displacement_m3_per_rev, q.external_leakage_m3_per_s_pa) =
            (self.pump_displacement_m3_per_rev, self.pump_external_leakage_m3_per_s_pa);
        (q.internal_leakage_pos_m3_per_s_pa, q.internal_leakage_neg_m3_per_s_pa) =
            (self.pump_internal_leakage_pos_m3_per_s_pa, self.pump_internal_leakage_neg_m3_per_s_pa);
        let m = &mut p.motor;
        (m.inertia_kg_m2, m.torque_constant_nm_per_a) = (self.motor_inertia_kg_m2, self.motor_torque_constant_nm_per_a);
        (m.viscous_friction_nm_s_per_rad, m.transition_damping_nm_s_per_rad) =
            (self.motor_viscous_friction_nm_s_per_rad, self.motor_transition_damping_nm_s_per_rad);
        (m.coulomb_friction_pos_nm, m.coulomb_friction_neg_nm) =
            (self.motor_coulomb_friction_pos_nm, self.motor_coulomb_friction_neg_nm);
        let d = &mut p.drive;
        (d.peak_torque_nm, d.continuous_torque_nm, d.thermal_time_constant_s) =
            (self.drive_peak_torque_nm, self.drive_continuous_torque_nm, self.drive_thermal_time_constant_s);
        let f = &mut p.fluid;
        (f.bulk_modulus_pa, f.system_pressure_pa, f.min_pressure_pa) =
            (self.fluid_bulk_modulus_pa, self.fluid_system_pressure_pa, self.fluid_min_pressure_pa);
        (p.accumulator.hose_volume_m3, p.accumulator.hose_bulk_modulus_pa) =
            (self.accumulator_hose_volume_m3, self.accumulator_hose_bulk_modulus_pa);
        let r = &mut p.relief;
        (r.enabled, r.cracking_pressure_pa, r.flow_gain_m3_per_s_pa) =
            (self.relief_enabled, self.relief_cracking_pressure_pa, self.relief_flow_gain_m3_per_s_pa);
        let s = &mut p.sensors;
        (s.resolver_quantisation, s.resolver_resolution_arcmin) =
            (self.sensors_resolver_quantisation, self.sensors_resolver_resolution_arcmin);
        (s.load_cell_noise_n, s.seed) = (self.sensors_load_cell_noise_n, u64::from(self.sensors_seed));
        (s.pressure_range_pa, s.load_cell_range_n) = (self.sensors_pressure_range_pa, self.sensors_load_cell_range_n);
        p.integration.max_substep_s = self.integration_max_substep_s;
        p.validate().map_err(|e| e.to_string())?;
        Ok(p)
    }

    /// The rig at rest, its excitation as the parameters say.
    fn make(&self) -> Result<Rig, String> {
        let params = self.params()?;
        let half_stroke_mm = params.cylinder.stroke_m * 0.5e3;
        let sine = sine((self.freq_hz, self.amplitude_mm), half_stroke_mm)?;
        let excitation = match self.excitation.as_str() {
            SINE => Excitation::Sine { amplitude_m: sine.1 * 1e-3, freq_hz: sine.0 },
            INPUT => line(finite("test_machine_position_input_m", self.test_machine_position_input_m)?, 0.0, 0.0),
            other => return Err(format!("excitation = {other:?}: must be \"{SINE}\" or \"{INPUT}\"")),
        };
        let last_input = Some((0.0, self.test_machine_position_input_m));
        Ok(Rig { plant: Plant::new(&params, excitation), sine, half_stroke_mm, last_input })
    }

    /// One tick of `dt` seconds (0: the outputs now), the inputs and the tunable parameters taken.
    fn tick(&mut self, dt: f64) -> Result<(), String> {
        let demand = finite("torque_demand_nm", self.torque_demand_nm)?;
        let (input, asked) = (self.test_machine_position_input_m, (self.freq_hz, self.amplitude_mm));
        let driven = self.excitation == INPUT;
        let Some(rig) = self.rig.as_mut() else { return Err("the rig was not initialised".into()) };
        let t = rig.plant.time_s();
        if driven {
            let x = finite("test_machine_position_input_m", input)?;
            // First-order hold: on at the slope since the last communication point.
            let v = match rig.last_input {
                Some((t0, x0)) if t > t0 => (x - x0) / (t - t0),
                _ => 0.0,
            };
            *rig.plant.excitation_mut() = line(x, v, t);
            rig.last_input = Some((t, x));
        } else if asked != rig.sine {
            rig.sine = sine(asked, rig.half_stroke_mm)?;
            retune(&mut rig.plant, rig.sine, t);
        }
        let out = rig.plant.step(demand, dt);
        self.show(&out);
        Ok(())
    }

    fn show(&mut self, out: &Output) {
        let c = &out.channels;
        (self.load_cell_force_n, self.p1_pa, self.p2_pa) = (c.load_cell_force_n, c.p1_pa, c.p2_pa);
        (self.resolver_angle_rad, self.test_machine_position_m) = (c.resolver_angle_rad, c.test_machine_position_m);
        (self.cylinder_extension_m, self.motor_speed_rad_per_s) = (c.cylinder_extension_m, c.motor_speed_rad_per_s);
        (self.motor_current_a, self.applied_torque_nm, self.flags) =
            (c.motor_current_a, out.applied_torque_nm, out.flags);
    }
}

/// The sine's frequency (Hz) and amplitude (mm), within `plant run`'s ranges.
fn sine((f, a): (f64, f64), half_stroke_mm: f64) -> Result<(f64, f64), String> {
    let hz = bridge_runtime::cli::EXCITATION_HZ;
    if !hz.contains(&f) {
        return Err(format!("freq_hz = {f}: must be within {} to {} Hz", hz.start(), hz.end()));
    }
    if !(0.0..=half_stroke_mm).contains(&a) {
        return Err(format!("amplitude_mm = {a}: must be within 0 and half the stroke, {half_stroke_mm} mm"));
    }
    Ok((f, a))
}

/// The test machine on a line through `x` at `t`, of slope `v`.
fn line(x: f64, v: f64, t: f64) -> Excitation {
    Excitation::Line { position_m: x, velocity_m_per_s: v, from_s: t }
}

/// A sine changed at `t` to `(freq_hz, amplitude_mm)`, phase continuous.
fn retune(plant: &mut Plant, (freq_hz, amplitude_mm): (f64, f64), t: f64) {
    let phase = match plant.excitation() {
        Excitation::Sine { freq_hz: f, .. } => TAU * f * t,
        Excitation::MultiSine { tones } => tones.first().map_or(0.0, |o| TAU * o.freq_hz * t + o.phase_rad),
        _ => 0.0,
    };
    let tone =
        Tone { amplitude_m: amplitude_mm * 1e-3, freq_hz, phase_rad: (phase - TAU * freq_hz * t).rem_euclid(TAU) };
    *plant.excitation_mut() = Excitation::MultiSine { tones: vec![tone] };
}

/// `value`, if finite.
fn finite(name: &str, value: f64) -> Result<f64, String> {
    if value.is_finite() { Ok(value) } else { Err(format!("{name} = {value}: must be finite")) }
}

impl UserModel for ResonantEha {
    type LoggingCategory = DefaultLoggingCategory;

    /// Initialisation ends: the rig is made from the parameters, its outputs those at rest.
    fn configurate(&mut self, context: &dyn Context<Self>) -> Result<(), Fmi3Error> {
        if let Some(why) = crate::baked::error() {
            return Err(refuse(context, "the baked parameter set", why));
        }
        self.rig = Some(self.make().map_err(|why| refuse(context, "the parameters", &why))?);
        self.tick(0.0).map_err(|why| refuse(context, "the inputs", &why))
    }

    /// One tick of the step's length, split into the model's substeps.
    fn do_step(
        &mut self,
        context: &mut dyn Context<Self>,
        current_communication_point: f64,
        communication_step_size: f64,
        _no_set_fmu_state_prior_to_current_point: bool,
    ) -> Result<CSDoStepResult, Fmi3Error> {
        let h = communication_step_size;
        if !(h.is_finite() && h > 0.0 && h <= MAX_STEP_S) {
            return Err(refuse(
                context,
                "doStep",
                &format!("a step of {h} s: it must be above 0 and at most {MAX_STEP_S} s"),
            ));
        }
        self.tick(h).map_err(|why| refuse(context, "doStep", &why))?;
        let end = current_communication_point + h;
        context.set_time(end);
        Ok(CSDoStepResult::completed(end))
    }
}
