//! Adaptive cancellation of the transmitted force at the excitation frequency: harmonic
//! (phasor-domain) control with an online-identified secondary path.
//!
//! # The controller
//! The torque is `T(t) = T0 + Im(τ·e^{jθ(t)})`: a preload T0 and a sinusoid of complex
//! amplitude τ = Ta·e^{jφ} locked to the excitation's phase θ (x = X·sin θ). Once per
//! measured period of the excitation the controller takes the load-cell force's fundamental
//! phasor E (a single-bin DFT over exactly that period, so no leakage) and moves τ by a Newton
//! step on the force's response:
//!
//! `τ ← τ − μ·E / Ĝ`
//!
//! where Ĝ is its estimate of the secondary path G(jω) = dE/dτ, the torque-to-force response at
//! the excitation frequency. Ĝ starts from the linear model of eq 5 (the torque term,
//! `−(A/D)·k2/(k2 − I·ω² + j·c2·ω)` in this model's sign convention) and is refined online by
//! secant identification `Ĝ ← Ĝ + β·((E_n − E_{n−1})/(τ_n − τ_{n−1}) − Ĝ)` whenever τ moved
//! enough to measure the slope. A period after each change is skipped (the rotor-on-fluid mode
//! near 41 Hz rings), and τ moves to its new value smoothly over one period.
//!
//! # Stability
//! Near its optimum the map τ ↦ E is close to affine, E = E0 + G·τ (the Coulomb friction of
//! pump and seal makes it only slightly amplitude-dependent), so one update gives
//! `E_{n+1} = (1 − μ·G/Ĝ)·E_n`: the iteration contracts as long as `|1 − μ·G/Ĝ| < 1`, i.e. for
//! μ ≤ 1 whenever Ĝ is within ±90° of G in phase and within a factor 2/μ in magnitude. The
//! linear model already meets that with wide margins (its phase error against the nonlinear
//! rig is a few degrees), and the secant identification removes the residual error, so with the
//! default μ = 0.7 the error falls by about 3x per update; each update takes two periods
//! (settle, measure): at 10 Hz that is 5 updates per second, which converges from a cold start
//! within 2 s. The output limits (peak, RMS, slew) only ever shrink τ, which cannot destabilise
//! the iteration; while τ is clipped, E stays non-zero and is reported.
//!
//! # Frequency
//! Given (`freq_hz`), θ = 2π·f·t on the plant's simulated clock (the paper's common waveform
//! clock); otherwise estimated from the test-machine LVDT: each upward zero crossing (with
//! hysteresis and linear interpolation) ends a period, whose length gives the frequency, and
//! θ runs on from the crossing at that frequency. A change of frequency (the rotor's ±10 %) is
//! followed within one period; the identification keeps Ĝ, which varies slowly with frequency
//! away from the hydraulic resonance.

use std::f64::consts::{PI, TAU};

use nalgebra::Complex;

use crate::ModeError;
use bridge::SensorSample;
use bridge::params::{ParamSpec, Range};

/// The linear model of the torque-to-force path (eq 5), in the plant's sign convention (a
/// positive torque pumps into line 1 and lowers the net force).
#[derive(Debug, Clone, PartialEq)]
pub struct SecondaryPath {
    /// Piston area A, m².
    pub area_m2: f64,
    /// Pump displacement D, m³ per revolution.
    pub displacement_m3_per_rev: f64,
    /// Motor-pump inertia I, kg·m².
    pub inertia_kg_m2: f64,
    /// Torsional damping c2, N·m·s/rad.
    pub damping_nm_s_per_rad: f64,
    /// Fluid bulk modulus B, Pa.
    pub bulk_modulus_pa: f64,
    /// Fluid volume on one side V_To, m³.
    pub line_volume_m3: f64,
}

impl Default for SecondaryPath {
    /// Table 3 of the paper.
    fn default() -> Self {
        Self {
            area_m2: 550e-6,
            displacement_m3_per_rev: 1.52e-6,
            inertia_kg_m2: 1.4e-4,
            damping_nm_s_per_rad: 2e-3,
            bulk_modulus_pa: 700e6,
            line_volume_m3: 8.9e-6,
        }
    }
}

impl SecondaryPath {
    /// Force phasor per torque phasor at `freq_hz`, N/(N·m).
    pub fn gain(&self, freq_hz: f64) -> Complex<f64> {
        let d = self.displacement_m3_per_rev / TAU;
        let ratio = self.area_m2 / d;
        let k2 = 2.0 * self.bulk_modulus_pa * d * d / self.line_volume_m3; // eq 3
        let w = TAU * freq_hz;
        // Eq 5's torque term, with T = −T_Mo.
        -Complex::new(ratio * k2, 0.0) / Complex::new(k2 - self.inertia_kg_m2 * w * w, self.damping_nm_s_per_rad * w)
    }
}

/// The adaptive controller's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveConfig {
    /// Preload T0, N·m.
    pub mean_nm: f64,
    /// Excitation frequency, Hz; `None`: estimated from the test-machine LVDT.
    pub freq_hz: Option<f64>,
    /// Newton step μ (0 < μ ≤ 1).
    pub gain: f64,
    /// Weight β of each secant measurement of the secondary path (0 ≤ β ≤ 1; 0: Ĝ stays the
    /// linear model's).
    pub identification: f64,
    /// Ramp time of the preload from 0 at start, s.
    pub preload_ramp_s: f64,
    /// Peak torque of the drive, N·m.
    pub peak_nm: f64,
    /// Continuous (RMS) torque of the drive, N·m.
    pub continuous_nm: f64,
    /// Largest rate of change of the torque demand, N·m/s.
    pub slew_nm_per_s: f64,
    /// The secondary-path model Ĝ starts from.
    pub path: SecondaryPath,
}

impl Default for AdaptiveConfig {
    fn default() -> Self {
        Self {
            mean_nm: 1.0,
            freq_hz: None,
            gain: 0.7,
            identification: 0.5,
            preload_ramp_s: 0.1,
            peak_nm: 6.0,
            continuous_nm: 2.1,
            slew_nm_per_s: 2000.0,
            path: SecondaryPath::default(),
        }
    }
}

impl AdaptiveConfig {
    /// Checks the numbers.
    pub fn validate(&self) -> Result<(), ModeError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let fraction = |v: f64| v.is_finite() && v > 0.0 && v <= 1.0;
        ModeError::check("peak_nm", self.peak_nm, positive(self.peak_nm), "positive and finite")?;
        ModeError::check("continuous_nm", self.continuous_nm, positive(self.continuous_nm), "positive and finite")?;
        ModeError::check("slew_nm_per_s", self.slew_nm_per_s, positive(self.slew_nm_per_s), "positive and finite")?;
        ModeError::check("gain", self.gain, fraction(self.gain), "within (0, 1]")?;
        let weight_ok = (0.0..=1.0).contains(&self.identification);
        ModeError::check("identification", self.identification, weight_ok, "within [0, 1]")?;
        let ramp_ok = self.preload_ramp_s.is_finite() && self.preload_ramp_s >= 0.0;
        ModeError::check("preload_ramp_s", self.preload_ramp_s, ramp_ok, "zero or positive")?;
        let mean_ok = self.mean_nm.is_finite() && self.mean_nm.abs() < self.continuous_nm.min(self.peak_nm);
        ModeError::check("mean_nm", self.mean_nm, mean_ok, "finite and below the continuous and peak torques")?;
        match self.freq_hz {
            Some(f) => ModeError::check("freq_hz", f, positive(f), "positive and finite"),
            None => Ok(()),
        }
    }

    /// The secondary-path estimate Ĝ starts from (and keeps, with `identification` 0): the linear
    /// model at the given frequency, or at 20 Hz when the frequency is estimated.
    pub fn initial_path(&self) -> Complex<f64> {
        self.path.gain(self.freq_hz.unwrap_or(20.0))
    }

    /// The largest |τ| the drive allows with this preload ([`bridge::drive::DriveRating`]).
    pub fn max_amplitude_nm(&self) -> f64 {
        bridge::drive::DriveRating { peak_nm: self.peak_nm, continuous_nm: self.continuous_nm }
            .dynamic_capacity_nm(self.mean_nm)
    }
}

/// The excitation's phase: from the shared clock, or from the LVDT's zero crossings.
#[derive(Debug, Clone)]
struct Phase {
    given_hz: Option<f64>,
    /// Estimated frequency, Hz (0 until two crossings were seen).
    freq_hz: f64,
    last_crossing_s: Option<f64>,
    previous: Option<(f64, f64)>,
    armed: bool,
    peak_m: f64,
    /// Periods completed (given frequency: whole cycles of the clock).
    periods: u64,
}

impl Phase {
    fn new(given_hz: Option<f64>) -> Self {
        Self {
            given_hz,
            freq_hz: given_hz.unwrap_or(0.0),
            last_crossing_s: None,
            previous: None,
            armed: false,
            peak_m: 0.0,
            periods: 0,
        }
    }

    /// Takes one LVDT reading; returns whether a period just ended.
    fn update(&mut self, t: f64, x: f64) -> bool {
        if let Some(f) = self.given_hz {
            let cycles = (t * f).floor() as u64;
            let ended = cycles > self.periods;
            self.periods = cycles;
            return ended;
        }
        self.peak_m = self.peak_m.max(x.abs()) * (1.0 - 1e-5);
        let hysteresis = 0.1 * self.peak_m;
        let mut ended = false;
        if x < -hysteresis {
            self.armed = true;
        }
        if let Some((t0, x0)) = self.previous
            && self.armed
            && x0 < 0.0
            && x >= 0.0
            && x > x0
        {
            let crossing = t0 + (t - t0) * (-x0 / (x - x0));
            if let Some(last) = self.last_crossing_s
                && crossing > last
            {
                self.freq_hz = 1.0 / (crossing - last);
                self.periods += 1;
                ended = true;
            }
            self.last_crossing_s = Some(crossing);
            self.armed = false;
        }
        self.previous = Some((t, x));
        ended
    }

    /// θ at time `t`, rad, if known.
    fn theta(&self, t: f64) -> Option<f64> {
        match (self.given_hz, self.last_crossing_s) {
            (Some(f), _) => Some(TAU * f * t),
            (None, Some(c)) if self.freq_hz > 0.0 => Some(TAU * self.freq_hz * (t - c)),
            _ => None,
        }
    }
}

/// What the adaptive controller is doing, for reports and tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveState {
    /// Its current torque phasor τ = Ta·e^{jφ} (φ relative to x), N·m.
    pub tau: Complex<f64>,
    /// Its secondary-path estimate Ĝ, N/(N·m).
    pub path: Complex<f64>,
    /// The last measured force fundamental E (peak amplitude and phase), N.
    pub error: Complex<f64>,
    /// The frequency it locks to, Hz.
    pub freq_hz: f64,
    /// Updates of τ made.
    pub updates: u64,
    /// Whether the drive limits clip τ.
    pub limited: bool,
}

/// The adaptive controller.
#[derive(Debug, Clone)]
pub struct Adaptive {
    cfg: AdaptiveConfig,
    /// What live tuning may change, with the ranges of these settings.
    specs: [ParamSpec; 3],
    phase: Phase,
    /// τ being moved to, and where it moves from.
    tau: Complex<f64>,
    tau_from: Complex<f64>,
    move_start_s: f64,
    path: Complex<f64>,
    last_update: Option<(Complex<f64>, Complex<f64>)>,
    /// The current period's force DFT: Σ F·(sin θ + j·cos θ), and sample count.
    acc: Complex<f64>,
    acc_n: u64,
    /// Periods to skip before the next measured one.
    skip: u32,
    error: Complex<f64>,
    updates: u64,
    limited: bool,
    last_output: Option<(f64, f64)>,
    start_s: Option<f64>,
}

/// What live tuning may change of the adaptive law: its flags' names (`--gain`,
/// `--identification`, `--mean-torque-nm`) and the ranges they are checked with (the preload's
/// below the drive's ratings, as [`AdaptiveConfig::validate`] has it).
pub fn tunable(cfg: &AdaptiveConfig) -> [ParamSpec; 3] {
    let most = cfg.continuous_nm.min(cfg.peak_nm);
    [
        ParamSpec { name: "gain", unit: "1", range: Range::Fraction },
        ParamSpec { name: "identification", unit: "1", range: Range::FractionOrZero },
        ParamSpec { name: "mean-torque-nm", unit: "N*m", range: Range::Open(-most, most) },
    ]
}

impl Adaptive {
    /// The [`tunable`] parameters of its settings.
    pub fn parameters(&self) -> &[ParamSpec] {
        &self.specs
    }

    /// A [`tunable`] parameter's value.
    pub fn parameter(&self, name: &str) -> Option<f64> {
        match name {
            "gain" => Some(self.cfg.gain),
            "identification" => Some(self.cfg.identification),
            "mean-torque-nm" => Some(self.cfg.mean_nm),
            _ => None,
        }
    }

    /// Sets a [`tunable`] parameter (checked against its range by the caller): the next update
    /// uses it (the preload the next demand, through the slew limit).
    pub fn set_parameter(&mut self, name: &str, value: f64) {
        match name {
            "gain" => self.cfg.gain = value,
            "identification" => self.cfg.identification = value,
            "mean-torque-nm" => self.cfg.mean_nm = value,
            _ => {}
        }
    }

    /// A cold controller.
    pub fn new(cfg: AdaptiveConfig) -> Self {
        let path = cfg.initial_path();
        Self {
            specs: tunable(&cfg),
            phase: Phase::new(cfg.freq_hz),
            cfg,
            tau: Complex::new(0.0, 0.0),
            tau_from: Complex::new(0.0, 0.0),
            move_start_s: 0.0,
            path,
            last_update: None,
            acc: Complex::new(0.0, 0.0),
            acc_n: 0,
            skip: 1,
            error: Complex::new(0.0, 0.0),
            updates: 0,
            limited: false,
            last_output: None,
            start_s: None,
        }
    }

    /// What it is doing.
    pub fn state(&self) -> AdaptiveState {
        AdaptiveState {
            tau: self.tau,
            path: self.path,
            error: self.error,
            freq_hz: self.phase.freq_hz,
            updates: self.updates,
            limited: self.limited,
        }
    }

    /// The settings.
    pub fn config(&self) -> &AdaptiveConfig {
        &self.cfg
    }

    /// The torque demand for one (finite) sample; the flag says whether a limit acted.
    pub fn step(&mut self, s: &SensorSample) -> (f64, bool) {
        let t = s.sim_time_s;
        let start = *self.start_s.get_or_insert(t);
        if self.phase.update(t, s.channels.test_machine_position_m) {
            self.end_of_period(t);
        }
        let theta = self.phase.theta(t);
        if let Some(th) = theta {
            let (sin, cos) = th.sin_cos();
            self.acc += Complex::new(sin, cos) * s.channels.load_cell_force_n;
            self.acc_n += 1;
        }
        // τ moves to its new value over one period, so the change excites little ringing.
        let period = if self.phase.freq_hz > 0.0 { 1.0 / self.phase.freq_hz } else { 0.05 };
        let blend = ((t - self.move_start_s) / period).clamp(0.0, 1.0);
        let tau = self.tau_from + (self.tau - self.tau_from) * blend;
        let ramp = if self.cfg.preload_ramp_s > 0.0 { ((t - start) / self.cfg.preload_ramp_s).min(1.0) } else { 1.0 };
        let dynamic = theta.map_or(0.0, |th| (tau * Complex::new(th.cos(), th.sin())).im);
        let mut demand = ramp * self.cfg.mean_nm + dynamic;
        let mut limited = false;
        if demand.abs() > self.cfg.peak_nm {
            demand = demand.clamp(-self.cfg.peak_nm, self.cfg.peak_nm);
            limited = true;
        }
        if let Some((t_last, last)) = self.last_output {
            let max_step = self.cfg.slew_nm_per_s * (t - t_last).max(0.0);
            if (demand - last).abs() > max_step {
                demand = last + max_step.copysign(demand - last);
                limited = true;
            }
        }
        self.last_output = Some((t, demand));
        (demand, limited || self.limited)
    }

    fn end_of_period(&mut self, t: f64) {
        let n = std::mem::take(&mut self.acc_n);
        let acc = std::mem::replace(&mut self.acc, Complex::new(0.0, 0.0));
        if n < 8 {
            return;
        }
        let start = self.start_s.unwrap_or(t);
        if t - start < self.cfg.preload_ramp_s {
            return; // the preload is still ramping in
        }
        if self.skip > 0 {
            self.skip -= 1;
            return;
        }
        let e = acc * (2.0 / n as f64);
        self.error = e;
        // Secant identification of the secondary path, when τ moved enough to see the slope.
        if let Some((tau_prev, e_prev)) = self.last_update {
            let dtau = self.tau - tau_prev;
            if dtau.norm() > 0.01 {
                let measured = (e - e_prev) / dtau;
                if measured.norm().is_finite() && measured.norm() > 0.0 {
                    self.path += (measured - self.path) * self.cfg.identification;
                }
            }
        }
        self.last_update = Some((self.tau, e));
        let mut next = self.tau - e * (self.cfg.gain / self.path);
        let max = self.cfg.max_amplitude_nm();
        self.limited = next.norm() > max;
        if self.limited {
            next *= max / next.norm();
        }
        if !(next.re.is_finite() && next.im.is_finite()) {
            return;
        }
        let period = if self.phase.freq_hz > 0.0 { 1.0 / self.phase.freq_hz } else { 0.05 };
        let blend = ((t - self.move_start_s) / period).clamp(0.0, 1.0);
        self.tau_from += (self.tau - self.tau_from) * blend;
        self.tau = next;
        self.move_start_s = t;
        self.updates += 1;
        self.skip = 1;
    }
}

/// The phase of a phasor, degrees in (-180, 180].
pub fn phase_deg(z: Complex<f64>) -> f64 {
    z.arg() * 180.0 / PI
}
