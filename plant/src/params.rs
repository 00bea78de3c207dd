//! Parameters of the rig: Table 3 of the paper as the default set, loadable from TOML.
//!
//! Every field is SI unless its name carries its unit (`_per_rev`, `_arcmin`). A parameter file
//! only needs the fields it changes: missing sections and fields take the Table 3 defaults.
//! Unknown keys, non-finite values, and zero or negative values where the physics forbids them
//! are rejected with a one-line error that names the field.

use std::f64::consts::PI;
use std::path::Path;

use serde::{Deserialize, Serialize};

/// Why a parameter set could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    /// The file could not be read, or is not valid TOML for this schema.
    #[error(transparent)]
    Config(#[from] crate::config_file::ConfigError),
    /// A value is out of its physical range.
    #[error("parameter `{field}` {rule}, got {value}")]
    Invalid {
        /// Dotted name of the field, as in the TOML file.
        field: &'static str,
        /// What the value must be.
        rule: &'static str,
        /// The value found.
        value: f64,
    },
    /// The set is too stiff to integrate within the substep bound.
    #[error(
        "the parameters are too stiff to integrate: their stable step is {step_s:e} s, at least {MIN_STABLE_STEP_S:e} s is needed (at most 10^4 substeps a 1 kHz tick): check the bulk moduli, leakages, volumes and the rotor's inertia"
    )]
    TooStiff {
        /// The stable step of the set, s.
        step_s: f64,
    },
}

/// The smallest stable integration step a parameter set may need, s (the substep floor).
pub const MIN_STABLE_STEP_S: f64 = 1e-7;

/// The flex plate (the strut stiffness in the helicopter), eq 26.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlexPlate {
    /// Stiffness k, N/m (Table 3: 14.6 kN/mm).
    pub stiffness_n_per_m: f64,
}

/// The double-ended cylinder, eqs 22-25.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Cylinder {
    /// Piston (annulus) area A, m² (Table 3: 550 mm²).
    pub area_m2: f64,
    /// Initial volume of chamber 1 plus its connection, V_1i, m³ (Table 3: 8.9 cm³).
    pub chamber1_volume_m3: f64,
    /// Initial volume of chamber 2 plus its connection, V_2i, m³ (Table 3: 8.9 cm³).
    pub chamber2_volume_m3: f64,
    /// Internal (cross-piston) leakage K_Lc, m³/(s·Pa). Default 1e-13: the printed Table 3 value
    /// 1e-11 reproduces none of the paper's results (see the crate docs).
    pub leakage_m3_per_s_pa: f64,
    /// Seal Coulomb friction F_C, N (Table 3: 550 N).
    pub coulomb_friction_n: f64,
    /// Transitional friction coefficient c_Cf near zero velocity, N·s/m (eq 25; not given in the
    /// paper: the default puts the transition at 0.1 mm/s).
    pub transition_damping_n_s_per_m: f64,
    /// Stroke of the cylinder, m (Table 2: 10 mm): the excitation amplitude must stay within
    /// half of it.
    pub stroke_m: f64,
}

/// The gear pump, eqs 16, 18, 19, 21.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Pump {
    /// Volumetric displacement D, m³ per revolution (Table 3: 1.52 cm³/rev).
    pub displacement_m3_per_rev: f64,
    /// Internal leakage K_Il for P1 > P2, m³/(s·Pa) (Table 3: 1.0e-13).
    pub internal_leakage_pos_m3_per_s_pa: f64,
    /// Internal leakage K_Il for P1 < P2, m³/(s·Pa) (Table 3: 1.8e-13).
    pub internal_leakage_neg_m3_per_s_pa: f64,
    /// External (case drain) leakage K_El of each line, m³/(s·Pa) (Table 3: 1.0e-13).
    pub external_leakage_m3_per_s_pa: f64,
}

/// Motor rotor, shaft and pump gears, eqs 15 and 17.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Motor {
    /// Combined inertia I of rotor, coupling and pump, kg·m² (Table 3: 1.4e-4).
    pub inertia_kg_m2: f64,
    /// Torque constant K_t, N·m/A (Table 3: 0.355).
    pub torque_constant_nm_per_a: f64,
    /// Viscous friction c_Sh, N·m·s/rad (Table 3: 2e-3; the text of Section 3.3 says 0.7e-3).
    pub viscous_friction_nm_s_per_rad: f64,
    /// Coulomb friction T_+C for positive speed, N·m (Table 3: 60 mN·m).
    pub coulomb_friction_pos_nm: f64,
    /// Coulomb friction T_-C for negative speed, N·m, as a magnitude (Table 3: 120 mN·m).
    pub coulomb_friction_neg_nm: f64,
    /// Transitional friction coefficient c_Mf near zero speed, N·m·s/rad (eq 17; not given in
    /// the paper: the default puts the transition at 0.1 rad/s for T_+C).
    pub transition_damping_nm_s_per_rad: f64,
}

/// The servo drive's limits (Table 2: Kollmorgen KBMS 17x01C on an AKD drive).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Drive {
    /// Peak torque, N·m: demands beyond it are clipped (6 N·m).
    pub peak_torque_nm: f64,
    /// Continuous torque, N·m RMS (2.1 N·m): when the RMS torque over the thermal time constant
    /// exceeds it, the drive folds the torque back to this value until the RMS falls again.
    pub continuous_torque_nm: f64,
    /// Time constant of the RMS (I²t) estimate, s.
    pub thermal_time_constant_s: f64,
}

impl Drive {
    /// The ratings a controller plans with.
    pub fn rating(&self) -> bridge::drive::DriveRating {
        bridge::drive::DriveRating { peak_nm: self.peak_torque_nm, continuous_nm: self.continuous_torque_nm }
    }
}

/// The hydraulic fluid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Fluid {
    /// Effective bulk modulus B of the oil in lines and chambers, Pa (Table 3: 700 MPa).
    pub bulk_modulus_pa: f64,
    /// System (pre-charge) pressure P_Ac, absolute, Pa (Table 3: 80 bar). All volumes start here.
    pub system_pressure_pa: f64,
    /// Floor on the line pressures, absolute, Pa: below it the chamber holds vapour and the
    /// pressure stays at the floor (no negative absolute pressure).
    pub min_pressure_pa: f64,
}

/// The flexible hose on the case drain that acts as accumulator, eq 20.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Accumulator {
    /// Hose volume V_Ho, m³ (Table 3: 55 cm³).
    pub hose_volume_m3: f64,
    /// Effective bulk modulus of the hose B_Ho, Pa (Table 3: 180 MPa).
    pub hose_bulk_modulus_pa: f64,
}

/// Cross-line relief valves (Figure 4; not fitted to the prototype, so off by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Relief {
    /// Fit the valves.
    pub enabled: bool,
    /// Cracking pressure difference |P1 - P2|, Pa.
    pub cracking_pressure_pa: f64,
    /// Flow per pressure above cracking, m³/(s·Pa).
    pub flow_gain_m3_per_s_pa: f64,
}

/// Sensor imperfections, off by default so runs are deterministic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sensors {
    /// Quantise the resolver angle to its resolution.
    pub resolver_quantisation: bool,
    /// Resolver resolution, arcmin (Table 2: ±10 arcmin).
    pub resolver_resolution_arcmin: f64,
    /// Standard deviation of white load-cell noise, N (0 = none).
    pub load_cell_noise_n: f64,
    /// Seed of the noise generator (the same seed gives the same noise).
    pub seed: u64,
    /// Range of the line pressure sensors, Pa absolute (Section 3.2: 200 bar): readings saturate
    /// there, and a pressure beyond it is outside the model's envelope (flagged).
    pub pressure_range_pa: f64,
    /// Range of the load cell, ± N: readings saturate there, and a force beyond it is outside
    /// the model's envelope (flagged). The paper names the load cell (an Instron 2518-101,
    /// Section 3.2) but not its range: 25 kN is this model's choice, above the 7 kN the
    /// prototype is built for; set your load cell's.
    pub load_cell_range_n: f64,
}

/// Numerical integration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Integration {
    /// Largest internal (RK4) step, s. The plant also shortens the step so that the stiffest
    /// linear mode stays well inside RK4's stability region (see [`crate::model`]).
    pub max_substep_s: f64,
}

impl Integration {
    /// The tick is split into substeps of at most `max_substep_s`: bounded so that no tick of
    /// any rate the plant keeps (1 kHz and up) takes more than 10^4 of them.
    fn validate(&self) -> Result<(), ParamError> {
        if self.max_substep_s < MIN_STABLE_STEP_S {
            return Err(ParamError::Invalid {
                field: "integration.max_substep_s",
                rule: "must be at least 1e-7 s (at most 10^4 substeps in a 1 kHz tick)",
                value: self.max_substep_s,
            });
        }
        Ok(())
    }
}

/// The whole parameter set of the rig.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Flex plate.
    pub flex_plate: FlexPlate,
    /// Cylinder.
    pub cylinder: Cylinder,
    /// Pump.
    pub pump: Pump,
    /// Motor.
    pub motor: Motor,
    /// Drive.
    pub drive: Drive,
    /// Fluid.
    pub fluid: Fluid,
    /// Accumulator (hose).
    pub accumulator: Accumulator,
    /// Relief valves.
    pub relief: Relief,
    /// Sensors.
    pub sensors: Sensors,
    /// Integration.
    pub integration: Integration,
}

impl Default for FlexPlate {
    fn default() -> Self {
        Self { stiffness_n_per_m: 14.6e6 }
    }
}

impl Default for Cylinder {
    fn default() -> Self {
        Self {
            area_m2: 550e-6,
            chamber1_volume_m3: 8.9e-6,
            chamber2_volume_m3: 8.9e-6,
            leakage_m3_per_s_pa: CYLINDER_LEAKAGE_CONSISTENT,
            coulomb_friction_n: 550.0,
            transition_damping_n_s_per_m: 550.0 / 1e-4,
            stroke_m: 10e-3,
        }
    }
}

impl Default for Pump {
    fn default() -> Self {
        Self {
            displacement_m3_per_rev: 1.52e-6,
            internal_leakage_pos_m3_per_s_pa: 1.0e-13,
            internal_leakage_neg_m3_per_s_pa: 1.8e-13,
            external_leakage_m3_per_s_pa: 1.0e-13,
        }
    }
}

impl Default for Motor {
    fn default() -> Self {
        Self {
            inertia_kg_m2: 1.4e-4,
            torque_constant_nm_per_a: 0.355,
            viscous_friction_nm_s_per_rad: 2e-3,
            coulomb_friction_pos_nm: 0.060,
            coulomb_friction_neg_nm: 0.120,
            transition_damping_nm_s_per_rad: 0.060 / 0.1,
        }
    }
}

impl Default for Drive {
    fn default() -> Self {
        Self { peak_torque_nm: 6.0, continuous_torque_nm: 2.1, thermal_time_constant_s: 2.0 }
    }
}

impl Default for Fluid {
    fn default() -> Self {
        Self { bulk_modulus_pa: 700e6, system_pressure_pa: 80e5, min_pressure_pa: 0.0 }
    }
}

impl Default for Accumulator {
    fn default() -> Self {
        Self { hose_volume_m3: 55e-6, hose_bulk_modulus_pa: 180e6 }
    }
}

impl Default for Relief {
    fn default() -> Self {
        Self { enabled: false, cracking_pressure_pa: 150e5, flow_gain_m3_per_s_pa: 1e-10 }
    }
}

impl Default for Sensors {
    fn default() -> Self {
        Self {
            resolver_quantisation: false,
            resolver_resolution_arcmin: 10.0,
            load_cell_noise_n: 0.0,
            seed: 1,
            pressure_range_pa: 200e5,
            load_cell_range_n: 25e3,
        }
    }
}

impl Default for Integration {
    fn default() -> Self {
        Self { max_substep_s: 25e-6 }
    }
}

/// The cylinder leakage the model uses by default, m³/(s·Pa): consistent with the paper's
/// passive and active results (see the crate docs).
pub const CYLINDER_LEAKAGE_CONSISTENT: f64 = 1e-13;
/// The cylinder leakage as printed in Table 3, m³/(s·Pa): kept reachable from the config.
pub const CYLINDER_LEAKAGE_PRINTED: f64 = 1e-11;

impl Params {
    /// Table 3 of the paper, with the consistent cylinder leakage.
    pub fn table3() -> Self {
        Self::default()
    }

    /// Reads and validates a TOML parameter file.
    pub fn load(path: &Path) -> Result<Self, ParamError> {
        let text = crate::config_file::read(path)?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Parses and validates TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ParamError> {
        let params: Params = crate::config_file::parse(text, origin)?;
        params.validate()?;
        Ok(params)
    }

    /// The set as TOML text (what `plant params --print` shows).
    pub fn to_toml(&self) -> String {
        // Serialising plain structs of numbers and booleans cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// The numbers that must be positive (and finite), by their dotted names in the file.
    pub fn positive(&self) -> [(&'static str, f64); 21] {
        [
            ("flex_plate.stiffness_n_per_m", self.flex_plate.stiffness_n_per_m),
            ("cylinder.area_m2", self.cylinder.area_m2),
            ("cylinder.chamber1_volume_m3", self.cylinder.chamber1_volume_m3),
            ("cylinder.chamber2_volume_m3", self.cylinder.chamber2_volume_m3),
            ("cylinder.transition_damping_n_s_per_m", self.cylinder.transition_damping_n_s_per_m),
            ("pump.displacement_m3_per_rev", self.pump.displacement_m3_per_rev),
            ("motor.inertia_kg_m2", self.motor.inertia_kg_m2),
            ("motor.torque_constant_nm_per_a", self.motor.torque_constant_nm_per_a),
            ("motor.transition_damping_nm_s_per_rad", self.motor.transition_damping_nm_s_per_rad),
            ("drive.peak_torque_nm", self.drive.peak_torque_nm),
            ("drive.continuous_torque_nm", self.drive.continuous_torque_nm),
            ("drive.thermal_time_constant_s", self.drive.thermal_time_constant_s),
            ("fluid.bulk_modulus_pa", self.fluid.bulk_modulus_pa),
            ("fluid.system_pressure_pa", self.fluid.system_pressure_pa),
            ("accumulator.hose_volume_m3", self.accumulator.hose_volume_m3),
            ("accumulator.hose_bulk_modulus_pa", self.accumulator.hose_bulk_modulus_pa),
            ("sensors.resolver_resolution_arcmin", self.sensors.resolver_resolution_arcmin),
            ("integration.max_substep_s", self.integration.max_substep_s),
            ("sensors.pressure_range_pa", self.sensors.pressure_range_pa),
            ("sensors.load_cell_range_n", self.sensors.load_cell_range_n),
            ("cylinder.stroke_m", self.cylinder.stroke_m),
        ]
    }

    /// The numbers that must be zero or positive (and finite), by their dotted names.
    pub fn non_negative(&self) -> [(&'static str, f64); 10] {
        [
            ("cylinder.leakage_m3_per_s_pa", self.cylinder.leakage_m3_per_s_pa),
            ("cylinder.coulomb_friction_n", self.cylinder.coulomb_friction_n),
            ("pump.internal_leakage_pos_m3_per_s_pa", self.pump.internal_leakage_pos_m3_per_s_pa),
            ("pump.internal_leakage_neg_m3_per_s_pa", self.pump.internal_leakage_neg_m3_per_s_pa),
            ("pump.external_leakage_m3_per_s_pa", self.pump.external_leakage_m3_per_s_pa),
            ("motor.viscous_friction_nm_s_per_rad", self.motor.viscous_friction_nm_s_per_rad),
            ("motor.coulomb_friction_pos_nm", self.motor.coulomb_friction_pos_nm),
            ("motor.coulomb_friction_neg_nm", self.motor.coulomb_friction_neg_nm),
            ("fluid.min_pressure_pa", self.fluid.min_pressure_pa),
            ("sensors.load_cell_noise_n", self.sensors.load_cell_noise_n),
        ]
    }

    /// Checks every value against its physical range.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, value) in self.positive() {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamError::Invalid { field, rule: "must be positive and finite", value });
            }
        }
        self.integration.validate()?;
        for (field, value) in self.non_negative() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamError::Invalid { field, rule: "must be zero or positive and finite", value });
            }
        }
        if self.relief.enabled {
            for (field, value) in [
                ("relief.cracking_pressure_pa", self.relief.cracking_pressure_pa),
                ("relief.flow_gain_m3_per_s_pa", self.relief.flow_gain_m3_per_s_pa),
            ] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(ParamError::Invalid { field, rule: "must be positive and finite", value });
                }
            }
        }
        if self.drive.continuous_torque_nm > self.drive.peak_torque_nm {
            return Err(ParamError::Invalid {
                field: "drive.continuous_torque_nm",
                rule: "must not exceed drive.peak_torque_nm",
                value: self.drive.continuous_torque_nm,
            });
        }
        if self.fluid.min_pressure_pa >= self.fluid.system_pressure_pa {
            return Err(ParamError::Invalid {
                field: "fluid.min_pressure_pa",
                rule: "must be below fluid.system_pressure_pa",
                value: self.fluid.min_pressure_pa,
            });
        }
        let step_s = crate::model::stable_step_s(self);
        if step_s.is_nan() || step_s < MIN_STABLE_STEP_S {
            return Err(ParamError::TooStiff { step_s });
        }
        Ok(())
    }

    /// Pump displacement D, m³/rad.
    pub fn displacement_m3_per_rad(&self) -> f64 {
        self.pump.displacement_m3_per_rev / (2.0 * PI)
    }

    /// The gear ratio A/D of eq 1, rad/m.
    pub fn gear_ratio_rad_per_m(&self) -> f64 {
        self.cylinder.area_m2 / self.displacement_m3_per_rad()
    }
}
