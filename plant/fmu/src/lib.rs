//! The Resonant EHA rig as an FMI 3.0 co-simulation FMU, for Simulink, Modelica tools, FMPy and
//! the FMU slots of HIL platforms: the library `plant export-fmu` packs with its model
//! description.
//!
//! The same model as `plant simulate` and `plant run` ([`plant::Plant`], eqs 15-27): each
//! `doStep` is one of the plant's ticks of the communication step's length, the torque demand
//! held over it through the drive model, the step split into the model's own substeps. The
//! outputs are the contract's channels, the applied torque and the sample's flags; the
//! parameters are the parameter file's, named as the file names them (`cylinder.area_m2`), their
//! start values Table 3's or those an export baked in ([`baked`]).
//!
//! - [`baked`]: the start values an export baked into the FMU's resources;
//! - [`description`]: the model description, units and ranges declared;
//! - [`rig`]: the parameters made a parameter set, the excitation, and the steps.

use fmi_export::FmuModel;

pub mod baked;
pub mod description;
pub mod rig;

/// The FMU's `modelIdentifier`: this library's name.
pub const MODEL_IDENTIFIER: &str = plant::fmu::LIBRARY.model_identifier;

/// The Resonant EHA rig: a brushless motor driving a gear pump into a double-ended cylinder in
/// parallel with a flex plate, shaken by a test machine, a load cell measuring the transmitted
/// force.
#[derive(FmuModel, Default, Debug)]
#[model(co_simulation = true, model_exchange = false, user_model = false)]
pub struct ResonantEha {
    /// Torque demand to the drive, N·m, held over each step (the drive clips it at its ratings).
    #[variable(causality = Input, start = 0.0)]
    torque_demand_nm: f64,
    /// With `excitation` = "input": the test machine's position at each communication point, m
    /// (within a step the FMU moves it on at the slope of the last two points).
    #[variable(causality = Input, start = 0.0)]
    test_machine_position_input_m: f64,
    /// Load cell force, the net transmitted force of eq 27, N.
    #[variable(causality = Output, initial = Calculated)]
    load_cell_force_n: f64,
    /// Pressure in line 1, absolute, Pa.
    #[variable(causality = Output, initial = Calculated)]
    p1_pa: f64,
    /// Pressure in line 2, absolute, Pa.
    #[variable(causality = Output, initial = Calculated)]
    p2_pa: f64,
    /// Resolver angle of the motor rotor within one revolution, rad.
    #[variable(causality = Output, initial = Calculated)]
    resolver_angle_rad: f64,
    /// Test machine displacement (its LVDT), m.
    #[variable(causality = Output, initial = Calculated)]
    test_machine_position_m: f64,
    /// Cylinder extension, m.
    #[variable(causality = Output, initial = Calculated)]
    cylinder_extension_m: f64,
    /// Motor speed, rad/s.
    #[variable(causality = Output, initial = Calculated)]
    motor_speed_rad_per_s: f64,
    /// Motor current, A.
    #[variable(causality = Output, initial = Calculated)]
    motor_current_a: f64,
    /// Torque the drive applied over the last step, N·m.
    #[variable(causality = Output, initial = Calculated)]
    applied_torque_nm: f64,
    /// The sample's flags the plant raises (the contract's `sensor_flags`: drive limits,
    /// relief valve open, pressure floor, outside the model's envelope).
    #[variable(causality = Output, variability = Discrete, initial = Calculated)]
    flags: u32,
    /// What drives the test machine: "sine" (`freq_hz`, `amplitude_mm`) or "input"
    /// (`test_machine_position_input_m`).
    #[variable(causality = Parameter, variability = Fixed, start = String::from(rig::SINE))]
    excitation: String,
    /// The test machine's sine frequency, Hz (a change takes effect at the next step, phase
    /// continuous).
    #[variable(causality = Parameter, variability = Tunable, start = rig::default_excitation().0)]
    freq_hz: f64,
    /// The test machine's sine amplitude, mm (a change takes effect at the next step).
    #[variable(causality = Parameter, variability = Tunable, start = rig::default_excitation().1)]
    amplitude_mm: f64,
    /// Flex plate stiffness k, N/m (Table 3: 14.6 kN/mm).
    #[variable(name = "flex_plate.stiffness_n_per_m", causality = Parameter, variability = Fixed, start = baked::start(|p| p.flex_plate.stiffness_n_per_m))]
    flex_plate_stiffness_n_per_m: f64,
    /// Piston (annulus) area A, m² (Table 3: 550 mm²).
    #[variable(name = "cylinder.area_m2", causality = Parameter, variability = Fixed, start = baked::start(|p| p.cylinder.area_m2))]
    cylinder_area_m2: f64,
    /// Initial volume of chamber 1 and its connection, m³ (Table 3: 8.9 cm³).
    #[variable(name = "cylinder.chamber1_volume_m3", causality = Parameter, variability = Fixed, start = baked::start(|p| p.cylinder.chamber1_volume_m3))]
    cylinder_chamber1_volume_m3: f64,
    /// Initial volume of chamber 2 and its connection, m³ (Table 3: 8.9 cm³).
    #[variable(name = "cylinder.chamber2_volume_m3", causality = Parameter, variability = Fixed, start = baked::start(|p| p.cylinder.chamber2_volume_m3))]
    cylinder_chamber2_volume_m3: f64,
    /// Internal (cross-piston) leakage K_Lc, m³/(s·Pa).
    #[variable(name = "cylinder.leakage_m3_per_s_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.cylinder.leakage_m3_per_s_pa))]
    cylinder_leakage_m3_per_s_pa: f64,
    /// Seal Coulomb friction F_C, N (Table 3: 550 N).
    #[variable(name = "cylinder.coulomb_friction_n", causality = Parameter, variability = Fixed, start = baked::start(|p| p.cylinder.coulomb_friction_n))]
    cylinder_coulomb_friction_n: f64,
    /// Transitional friction coefficient c_Cf near zero velocity, N·s/m (eq 25).
    #[variable(name = "cylinder.transition_damping_n_s_per_m", causality = Parameter, variability = Fixed, start = baked::start(|p| p.cylinder.transition_damping_n_s_per_m))]
    cylinder_transition_damping_n_s_per_m: f64,
    /// Stroke of the cylinder, m (Table 2: 10 mm).
    #[variable(name = "cylinder.stroke_m", causality = Parameter, variability = Fixed, start = baked::start(|p| p.cylinder.stroke_m))]
    cylinder_stroke_m: f64,
    /// Pump displacement D, m³ per revolution (Table 3: 1.52 cm³/rev).
    #[variable(name = "pump.displacement_m3_per_rev", causality = Parameter, variability = Fixed, start = baked::start(|p| p.pump.displacement_m3_per_rev))]
    pump_displacement_m3_per_rev: f64,
    /// Pump internal leakage K_Il for P1 > P2, m³/(s·Pa).
    #[variable(name = "pump.internal_leakage_pos_m3_per_s_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.pump.internal_leakage_pos_m3_per_s_pa))]
    pump_internal_leakage_pos_m3_per_s_pa: f64,
    /// Pump internal leakage K_Il for P1 < P2, m³/(s·Pa).
    #[variable(name = "pump.internal_leakage_neg_m3_per_s_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.pump.internal_leakage_neg_m3_per_s_pa))]
    pump_internal_leakage_neg_m3_per_s_pa: f64,
    /// Pump external (case drain) leakage K_El of each line, m³/(s·Pa).
    #[variable(name = "pump.external_leakage_m3_per_s_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.pump.external_leakage_m3_per_s_pa))]
    pump_external_leakage_m3_per_s_pa: f64,
    /// Inertia I of rotor, coupling and pump, kg·m² (Table 3: 1.4e-4).
    #[variable(name = "motor.inertia_kg_m2", causality = Parameter, variability = Fixed, start = baked::start(|p| p.motor.inertia_kg_m2))]
    motor_inertia_kg_m2: f64,
    /// Torque constant K_t, N·m/A (Table 3: 0.355).
    #[variable(name = "motor.torque_constant_nm_per_a", causality = Parameter, variability = Fixed, start = baked::start(|p| p.motor.torque_constant_nm_per_a))]
    motor_torque_constant_nm_per_a: f64,
    /// Viscous friction c_Sh, N·m·s/rad (Table 3: 2e-3).
    #[variable(name = "motor.viscous_friction_nm_s_per_rad", causality = Parameter, variability = Fixed, start = baked::start(|p| p.motor.viscous_friction_nm_s_per_rad))]
    motor_viscous_friction_nm_s_per_rad: f64,
    /// Coulomb friction T_+C for positive speed, N·m (Table 3: 60 mN·m).
    #[variable(name = "motor.coulomb_friction_pos_nm", causality = Parameter, variability = Fixed, start = baked::start(|p| p.motor.coulomb_friction_pos_nm))]
    motor_coulomb_friction_pos_nm: f64,
    /// Coulomb friction T_-C for negative speed, a magnitude, N·m (Table 3: 120 mN·m).
    #[variable(name = "motor.coulomb_friction_neg_nm", causality = Parameter, variability = Fixed, start = baked::start(|p| p.motor.coulomb_friction_neg_nm))]
    motor_coulomb_friction_neg_nm: f64,
    /// Transitional friction coefficient c_Mf near zero speed, N·m·s/rad (eq 17).
    #[variable(name = "motor.transition_damping_nm_s_per_rad", causality = Parameter, variability = Fixed, start = baked::start(|p| p.motor.transition_damping_nm_s_per_rad))]
    motor_transition_damping_nm_s_per_rad: f64,
    /// The drive's peak torque, N·m (demands beyond it are clipped).
    #[variable(name = "drive.peak_torque_nm", causality = Parameter, variability = Fixed, start = baked::start(|p| p.drive.peak_torque_nm))]
    drive_peak_torque_nm: f64,
    /// The drive's continuous torque, RMS, N·m (it folds back to it above).
    #[variable(name = "drive.continuous_torque_nm", causality = Parameter, variability = Fixed, start = baked::start(|p| p.drive.continuous_torque_nm))]
    drive_continuous_torque_nm: f64,
    /// Time constant of the drive's RMS (I²t) estimate, s.
    #[variable(name = "drive.thermal_time_constant_s", causality = Parameter, variability = Fixed, start = baked::start(|p| p.drive.thermal_time_constant_s))]
    drive_thermal_time_constant_s: f64,
    /// Effective bulk modulus B of the oil, Pa (Table 3: 700 MPa).
    #[variable(name = "fluid.bulk_modulus_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.fluid.bulk_modulus_pa))]
    fluid_bulk_modulus_pa: f64,
    /// System (pre-charge) pressure P_Ac, absolute, Pa (Table 3: 80 bar).
    #[variable(name = "fluid.system_pressure_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.fluid.system_pressure_pa))]
    fluid_system_pressure_pa: f64,
    /// Floor on the line pressures, absolute, Pa.
    #[variable(name = "fluid.min_pressure_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.fluid.min_pressure_pa))]
    fluid_min_pressure_pa: f64,
    /// Hose (accumulator) volume V_Ho, m³ (Table 3: 55 cm³).
    #[variable(name = "accumulator.hose_volume_m3", causality = Parameter, variability = Fixed, start = baked::start(|p| p.accumulator.hose_volume_m3))]
    accumulator_hose_volume_m3: f64,
    /// Effective bulk modulus of the hose B_Ho, Pa (Table 3: 180 MPa).
    #[variable(name = "accumulator.hose_bulk_modulus_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.accumulator.hose_bulk_modulus_pa))]
    accumulator_hose_bulk_modulus_pa: f64,
    /// Fit the cross-line relief valves.
    #[variable(name = "relief.enabled", causality = Parameter, variability = Fixed, start = baked::flag(|p| p.relief.enabled))]
    relief_enabled: bool,
    /// Relief cracking pressure difference |P1 - P2|, Pa.
    #[variable(name = "relief.cracking_pressure_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.relief.cracking_pressure_pa))]
    relief_cracking_pressure_pa: f64,
    /// Relief flow per pressure above cracking, m³/(s·Pa).
    #[variable(name = "relief.flow_gain_m3_per_s_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.relief.flow_gain_m3_per_s_pa))]
    relief_flow_gain_m3_per_s_pa: f64,
    /// Quantise the resolver angle to its resolution.
    #[variable(name = "sensors.resolver_quantisation", causality = Parameter, variability = Fixed, start = baked::flag(|p| p.sensors.resolver_quantisation))]
    sensors_resolver_quantisation: bool,
    /// Resolver resolution, arcmin (Table 2: ±10 arcmin).
    #[variable(name = "sensors.resolver_resolution_arcmin", causality = Parameter, variability = Fixed, start = baked::start(|p| p.sensors.resolver_resolution_arcmin))]
    sensors_resolver_resolution_arcmin: f64,
    /// Standard deviation of white load-cell noise, N (0: none).
    #[variable(name = "sensors.load_cell_noise_n", causality = Parameter, variability = Fixed, start = baked::start(|p| p.sensors.load_cell_noise_n))]
    sensors_load_cell_noise_n: f64,
    /// Seed of the noise generator.
    #[variable(name = "sensors.seed", causality = Parameter, variability = Fixed, start = baked::seed())]
    sensors_seed: u32,
    /// Range of the line pressure sensors, absolute, Pa (Section 3.2: 200 bar).
    #[variable(name = "sensors.pressure_range_pa", causality = Parameter, variability = Fixed, start = baked::start(|p| p.sensors.pressure_range_pa))]
    sensors_pressure_range_pa: f64,
    /// Range of the load cell, ± N.
    #[variable(name = "sensors.load_cell_range_n", causality = Parameter, variability = Fixed, start = baked::start(|p| p.sensors.load_cell_range_n))]
    sensors_load_cell_range_n: f64,
    /// Largest internal (RK4) substep, s (the model shortens it further where it is stiff).
    #[variable(name = "integration.max_substep_s", causality = Parameter, variability = Fixed, start = baked::start(|p| p.integration.max_substep_s))]
    integration_max_substep_s: f64,
    /// The rig, made when initialisation ends (from the parameters then).
    #[variable(skip = true)]
    rig: Option<rig::Rig>,
}

/// The FMI 3.0 C API of [`ResonantEha`] (`fmi3InstantiateCoSimulation`, `fmi3DoStep`, ...), as
/// fmi-export makes it.
#[allow(missing_docs, clippy::all)]
mod api {
    fmi_export::export_fmu!(super::ResonantEha);
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_library_is_named_as_the_fmu_says() {
        assert_eq!(env!("CARGO_CRATE_NAME"), super::MODEL_IDENTIFIER);
    }
}
