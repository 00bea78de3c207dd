//! The nonlinear model of Section 4 (eqs 15-27) and its fixed-step integration.
//!
//! # States
//! Motor angle θ and speed ω, and the fluid held in line 1, line 2 and the hose accumulator. The
//! fluid is held as its volume at the system pressure P_ref ("fluid content" v, m³; the mass is
//! ρ_ref·v); the pressures follow from it algebraically,
//! `P = P_ref + B·(v/V - 1)` with V the volume the fluid occupies (V_1 = V_1i + A·x,
//! V_2 = V_2i - A·x, V_Ho). Differentiating gives `Ṗ_1 = (B/V_1)·(v̇_1 - (v_1/V_1)·A·ẋ)`, which is
//! eq 22 with the factor v_1/V_1 = 1 + (P_1 - P_ref)/B (within 0.5 % of 1 here) on the piston
//! term. The pressures and the paper's form are thus the same model to first order in
//! (P - P_ref)/B, and in this form every flow that leaves one volume enters another, so the sum of
//! the contents is a linear invariant that RK4 keeps to rounding: fluid mass is conserved by
//! construction, leakage or not.
//!
//! # Integration
//! Classic RK4 at a fixed internal step h inside each plant tick (the torque is held over the
//! tick: zero-order hold, like a digital drive). h is the configured maximum step, shortened
//! when the stiffest linear mode demands it: the friction stick band of eq 17, where the rotor
//! sees the damping c_Mf and λ ≈ -c_Mf/I (4300 s⁻¹ with the defaults), and the rotor-on-fluid
//! mode √(k_2/I) (256 rad/s). h·|λ| is kept below 0.5, far inside RK4's real-axis stability limit
//! of 2.78, so the step is stable; the default h = 25 µs gives h·|λ| = 0.11.

use std::f64::consts::TAU;

use bridge::{Channels, sensor_flags};

use crate::drive::Drive;
use crate::excitation::Excitation;
use crate::params::Params;
use crate::random::Random;

/// h·|λ_max| the step selection keeps to (RK4 is stable to 2.78 on the negative real axis).
const STEP_STIFFNESS_LIMIT: f64 = 0.5;

/// State vector: θ, ω, v_1, v_2, v_Ac.
type State = [f64; 5];

/// The model's constants, derived once from [`Params`].
#[derive(Debug, Clone)]
struct Constants {
    k: f64,
    area: f64,
    d: f64,
    inertia: f64,
    kt: f64,
    c_sh: f64,
    t_pos: f64,
    t_neg: f64,
    c_mf: f64,
    k_il_pos: f64,
    k_il_neg: f64,
    k_el: f64,
    k_lc: f64,
    f_c: f64,
    c_cf: f64,
    b: f64,
    p_ref: f64,
    p_min: f64,
    v1i: f64,
    v2i: f64,
    b_ho: f64,
    v_ho: f64,
    relief: bool,
    p_crack: f64,
    relief_gain: f64,
    /// 1/I and 1/V_Ho, so that a derivative divides only once.
    inv_inertia: f64,
    inv_v_ho: f64,
}

/// The pressures and forces at one instant, from the state and the excitation.
#[derive(Debug, Clone, Copy)]
struct Algebraic {
    p1: f64,
    p2: f64,
    p_ac: f64,
    relief_flow: f64,
    floored: bool,
}

impl Constants {
    fn new(p: &Params) -> Self {
        Self {
            k: p.flex_plate.stiffness_n_per_m,
            area: p.cylinder.area_m2,
            d: p.displacement_m3_per_rad(),
            inertia: p.motor.inertia_kg_m2,
            kt: p.motor.torque_constant_nm_per_a,
            c_sh: p.motor.viscous_friction_nm_s_per_rad,
            t_pos: p.motor.coulomb_friction_pos_nm,
            t_neg: p.motor.coulomb_friction_neg_nm,
            c_mf: p.motor.transition_damping_nm_s_per_rad,
            k_il_pos: p.pump.internal_leakage_pos_m3_per_s_pa,
            k_il_neg: p.pump.internal_leakage_neg_m3_per_s_pa,
            k_el: p.pump.external_leakage_m3_per_s_pa,
            k_lc: p.cylinder.leakage_m3_per_s_pa,
            f_c: p.cylinder.coulomb_friction_n,
            c_cf: p.cylinder.transition_damping_n_s_per_m,
            b: p.fluid.bulk_modulus_pa,
            p_ref: p.fluid.system_pressure_pa,
            p_min: p.fluid.min_pressure_pa,
            v1i: p.cylinder.chamber1_volume_m3,
            v2i: p.cylinder.chamber2_volume_m3,
            b_ho: p.accumulator.hose_bulk_modulus_pa,
            v_ho: p.accumulator.hose_volume_m3,
            relief: p.relief.enabled,
            p_crack: p.relief.cracking_pressure_pa,
            relief_gain: p.relief.flow_gain_m3_per_s_pa,
            inv_inertia: 1.0 / p.motor.inertia_kg_m2,
            inv_v_ho: 1.0 / p.accumulator.hose_volume_m3,
        }
    }

    /// The largest internal step that keeps h·|λ| below [`STEP_STIFFNESS_LIMIT`] for the
    /// stiffest linearised mode of the rotor and the fluid.
    fn stable_step(&self) -> f64 {
        // Rotor on the fluid (x held): I·θ'' + c·θ' + k_2·θ = 0, with c the steepest friction
        // slope: c_Mf in the stick band (only where there is Coulomb friction), c_Sh outside it.
        let k2 = self.b * self.d * self.d * (1.0 / self.v1i + 1.0 / self.v2i); // eq 3
        let c = if self.t_pos > 0.0 || self.t_neg > 0.0 { self.c_mf.max(self.c_sh) } else { self.c_sh };
        let (a, w2) = (c / self.inertia, k2 / self.inertia);
        let disc = a * a - 4.0 * w2;
        let rotor = if disc >= 0.0 { 0.5 * (a + disc.sqrt()) } else { w2.sqrt() };
        // Pressure relaxation through leakage and the relief valves: B·K/V.
        let v_min = self.v1i.min(self.v2i);
        let k_max =
            self.k_il_pos.max(self.k_il_neg) + self.k_lc + self.k_el + if self.relief { self.relief_gain } else { 0.0 };
        let leak = 2.0 * self.b * k_max / v_min + self.b_ho * 2.0 * self.k_el / self.v_ho;
        STEP_STIFFNESS_LIMIT / rotor.max(leak)
    }

    /// Pressures from the fluid contents and the piston position.
    #[inline(always)]
    fn algebraic(&self, y: &State, x: f64) -> Algebraic {
        let v1 = self.v1i + self.area * x;
        let v2 = self.v2i - self.area * x;
        let inv = 1.0 / (v1 * v2); // one division for both chambers
        let p1_raw = self.p_ref + self.b * (y[2] * v2 * inv - 1.0);
        let p2_raw = self.p_ref + self.b * (y[3] * v1 * inv - 1.0);
        let p1 = p1_raw.max(self.p_min);
        let p2 = p2_raw.max(self.p_min);
        let p_ac = (self.p_ref + self.b_ho * (y[4] * self.inv_v_ho - 1.0)).max(self.p_min); // eq 20
        let dp = p1 - p2;
        let relief_flow = if self.relief && dp.abs() > self.p_crack {
            self.relief_gain * (dp.abs() - self.p_crack).copysign(dp)
        } else {
            0.0
        };
        Algebraic { p1, p2, p_ac, relief_flow, floored: p1_raw < self.p_min || p2_raw < self.p_min }
    }

    /// Motor-pump friction torque T_f (eq 17).
    #[inline(always)]
    fn motor_friction(&self, w: f64) -> f64 {
        let band = self.c_mf * w;
        if band >= self.t_pos {
            self.t_pos + self.c_sh * w
        } else if band <= -self.t_neg {
            -self.t_neg + self.c_sh * w
        } else {
            band
        }
    }

    /// Cylinder seal friction F_f (eq 25).
    #[inline(always)]
    fn cylinder_friction(&self, xd: f64) -> f64 {
        (self.c_cf * xd).clamp(-self.f_c, self.f_c)
    }

    /// The state derivative for motor torque `torque` at excitation (x, ẋ).
    #[inline(always)]
    fn derivative(&self, y: &State, x: f64, torque: f64) -> State {
        let a = self.algebraic(y, x);
        let dp = a.p1 - a.p2;
        let k_il = if dp >= 0.0 { self.k_il_pos } else { self.k_il_neg };
        let q_internal = k_il * dp;
        let q_e1 = self.k_el * (a.p1 - a.p_ac);
        let q_e2 = self.k_el * (a.p2 - a.p_ac);
        let q_piston = self.k_lc * dp;
        let w = y[1];
        // Eq 18 (Q_1, delivered into line 1) and eq 22 (what line 1 keeps); eq 19 (Q_2, drawn
        // from line 2) and eq 23 (what line 2 keeps). The piston's swept volume A·ẋ enters
        // through V_1, V_2 in the pressures.
        let q1 = self.d * w - q_internal - q_e1; // eq 18
        let q2 = self.d * w - q_internal + q_e2; // eq 19
        let v1_dot = q1 - q_piston - a.relief_flow; // eq 22
        let v2_dot = -q2 + q_piston + a.relief_flow; // eq 23
        let v_ac_dot = q_e1 + q_e2; // eq 21
        // Eq 15 with eq 16: I·ω̇ = K_t·i - T_f - D·(P1 - P2).
        let w_dot = (torque - self.motor_friction(w) - self.d * dp) * self.inv_inertia;
        [w, w_dot, v1_dot, v2_dot, v_ac_dot]
    }
}

#[inline(always)]
fn axpy(y: &State, h: f64, k: &State) -> State {
    [y[0] + h * k[0], y[1] + h * k[1], y[2] + h * k[2], y[3] + h * k[3], y[4] + h * k[4]]
}

/// What the plant gives out after each tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Output {
    /// Simulated time at the end of the tick, s.
    pub sim_time_s: f64,
    /// The measured channels.
    pub channels: Channels,
    /// Torque the drive applied, N·m.
    pub applied_torque_nm: f64,
    /// [`sensor_flags`] bits raised by the plant itself (drive limits, relief, pressure floor).
    pub flags: u32,
}

/// The rig: the nonlinear model, the test machine and the sensors. `step` is pure physics: no
/// clock, no I/O, no allocation.
#[derive(Debug, Clone)]
pub struct Plant {
    c: Constants,
    excitation: Excitation,
    drive: Drive,
    y: State,
    t: f64,
    max_step: f64,
    resolver_step_rad: Option<f64>,
    load_cell_noise_n: f64,
    noise: Random,
    /// The pressure sensors' range, Pa absolute: readings saturate there.
    pressure_range_pa: f64,
    load_cell_range_n: f64,
}

/// The largest step the explicit integration stays stable at for `params`, s (positive
/// parameters assumed: [`Params::validate`] calls it after checking them).
pub(crate) fn stable_step_s(params: &Params) -> f64 {
    Constants::new(params).stable_step()
}

impl Plant {
    /// The rig at rest at the system pressure, at t = 0. `params` must have been validated
    /// ([`Params::validate`]; loading does it), `excitation` too.
    pub fn new(params: &Params, excitation: Excitation) -> Self {
        let c = Constants::new(params);
        let (x0, _) = excitation.eval(0.0);
        let y = [0.0, 0.0, c.v1i + c.area * x0, c.v2i - c.area * x0, c.v_ho];
        let max_step = params.integration.max_substep_s.min(c.stable_step());
        let resolver_step_rad = params
            .sensors
            .resolver_quantisation
            .then(|| (params.sensors.resolver_resolution_arcmin / 60.0).to_radians());
        Self {
            c,
            excitation,
            drive: Drive::new(&params.drive),
            y,
            t: 0.0,
            max_step,
            resolver_step_rad,
            load_cell_noise_n: params.sensors.load_cell_noise_n,
            pressure_range_pa: params.sensors.pressure_range_pa,
            load_cell_range_n: params.sensors.load_cell_range_n,
            noise: Random::new(params.sensors.seed),
        }
    }

    /// The internal step in use, s (at most this; a tick is split into equal substeps).
    pub fn max_substep_s(&self) -> f64 {
        self.max_step
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.t
    }

    /// The imposed displacement.
    pub fn excitation(&self) -> &Excitation {
        &self.excitation
    }

    /// The imposed displacement, to change between ticks (live tuning).
    pub fn excitation_mut(&mut self) -> &mut Excitation {
        &mut self.excitation
    }

    /// Advances the rig by one tick of `dt` seconds with the drive's torque demand held over it
    /// (zero-order hold), and returns the sensors at the end of the tick.
    pub fn step(&mut self, torque_demand_nm: f64, dt: f64) -> Output {
        let (torque, mut flags) = self.drive.apply(torque_demand_nm, dt);
        let n = (dt / self.max_step).ceil().max(1.0);
        let h = dt / n;
        let t0 = self.t;
        let mut xs = self.excitation.samples(t0, 0.5 * h, 2 * n as u32);
        let mut x_start = xs.first();
        for _ in 0..n as u32 {
            let x_half = xs.advance();
            let x_end = xs.advance();
            let y = &self.y;
            let k1 = self.c.derivative(y, x_start, torque);
            let k2 = self.c.derivative(&axpy(y, 0.5 * h, &k1), x_half, torque);
            let k3 = self.c.derivative(&axpy(y, 0.5 * h, &k2), x_half, torque);
            let k4 = self.c.derivative(&axpy(y, h, &k3), x_end, torque);
            for i in 0..5 {
                self.y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            x_start = x_end;
        }
        self.t = t0 + dt;
        let (x, xd) = xs.end().unwrap_or_else(|| self.excitation.eval(self.t));
        let a = self.c.algebraic(&self.y, x);
        if a.relief_flow != 0.0 {
            flags |= sensor_flags::RELIEF_OPEN;
        }
        if a.floored {
            flags |= sensor_flags::PRESSURE_FLOOR;
        }
        let f_eha = self.c.area * (a.p1 - a.p2) - self.c.cylinder_friction(xd); // eq 24
        let mut force = self.c.k * x - f_eha; // eqs 26, 27
        if self.load_cell_noise_n > 0.0 {
            force += self.load_cell_noise_n * self.noise.gaussian();
        }
        // The model's envelope: a line pressure beyond the sensors' range (the paper's 200 bar
        // sensors), a force beyond the load cell's, or a state no longer finite. Flagged; the
        // readings saturate like the sensors.
        let range = self.pressure_range_pa;
        let in_range = a.p1 <= range && a.p2 <= range; // false for NaN too
        let force_range = self.load_cell_range_n;
        let force_in_range = force.abs() <= force_range;
        let force = force.clamp(-force_range, force_range);
        if !in_range || !force_in_range || !self.y.iter().all(|v| v.is_finite()) {
            flags |= sensor_flags::OUT_OF_ENVELOPE;
        }
        let mut angle = self.y[0].rem_euclid(TAU);
        if let Some(q) = self.resolver_step_rad {
            angle = ((angle / q).round() * q).rem_euclid(TAU);
        }
        Output {
            sim_time_s: self.t,
            channels: Channels {
                load_cell_force_n: force,
                p1_pa: a.p1.min(range),
                p2_pa: a.p2.min(range),
                resolver_angle_rad: angle,
                test_machine_position_m: x,
                cylinder_extension_m: x,
                motor_speed_rad_per_s: self.y[1],
                motor_current_a: torque / self.c.kt,
            },
            applied_torque_nm: torque,
            flags,
        }
    }

    /// Accumulator (hose) pressure, absolute, Pa.
    pub fn accumulator_pressure_pa(&self) -> f64 {
        let x = self.excitation.eval(self.t).0;
        self.c.algebraic(&self.y, x).p_ac
    }

    /// Unwrapped motor angle θ, rad.
    pub fn motor_angle_rad(&self) -> f64 {
        self.y[0]
    }

    /// Spring force k·x of the flex plate alone at the current time, N (eq 26).
    pub fn spring_force_n(&self) -> f64 {
        self.c.k * self.excitation.eval(self.t).0
    }

    /// RMS torque the drive has delivered over its thermal time constant, N·m.
    pub fn drive_rms_torque_nm(&self) -> f64 {
        self.drive.rms_torque_nm()
    }
}
