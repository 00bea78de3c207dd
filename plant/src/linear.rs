//! Linear analysis of Section 2 (eqs 1-14): the Resonant EHA as an inerter in parallel with a
//! spring, with and without the transmission compliance of the fluid.

use std::f64::consts::PI;

use nalgebra::{Complex, Matrix2};
use serde::Serialize;

use crate::params::Params;

/// The parameters of the linear model (Table 1 is one such set).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct LinearParams {
    /// Which set this is, for reports.
    pub name: String,
    /// Piston area A, m².
    pub area_m2: f64,
    /// Pump displacement D, m³ per revolution.
    pub displacement_m3_per_rev: f64,
    /// Motor-pump inertia I, kg·m².
    pub inertia_kg_m2: f64,
    /// Strut stiffness k, N/m.
    pub stiffness_n_per_m: f64,
    /// Damping parallel to the strut c_1, N·s/m.
    pub strut_damping_n_s_per_m: f64,
    /// Torsional damping of pump and motor c_2, N·m·s/rad.
    pub torsional_damping_nm_s_per_rad: f64,
    /// Effective bulk modulus B, Pa.
    pub bulk_modulus_pa: f64,
    /// Fluid volume between pump and piston on one side V_To, m³.
    pub line_volume_m3: f64,
}

impl LinearParams {
    /// Table 1 of the paper (the example of Section 2.3), with B = 900 MPa and V_To = 8.9 cm³ as
    /// stated in its text. Table 1 gives one combined damping c = 60 kN·s/m; it is taken here as
    /// strut damping c_1 (c_2 = 0), which is what eqs 8-11 and the damping ratio use.
    pub fn table1() -> Self {
        Self {
            name: "Table 1".into(),
            area_m2: 550e-6,
            displacement_m3_per_rev: 1.5e-6,
            inertia_kg_m2: 1.4e-4,
            stiffness_n_per_m: 20e6,
            strut_damping_n_s_per_m: 60e3,
            torsional_damping_nm_s_per_rad: 0.0,
            bulk_modulus_pa: 900e6,
            line_volume_m3: 8.9e-6,
        }
    }

    /// The linear part of a nonlinear parameter set: no strut damping (a flex plate), the motor's
    /// viscous friction as c_2, Coulomb friction and leakage left out, V_To = chamber 1 volume.
    pub fn from_params(p: &Params, name: &str) -> Self {
        Self {
            name: name.into(),
            area_m2: p.cylinder.area_m2,
            displacement_m3_per_rev: p.pump.displacement_m3_per_rev,
            inertia_kg_m2: p.motor.inertia_kg_m2,
            stiffness_n_per_m: p.flex_plate.stiffness_n_per_m,
            strut_damping_n_s_per_m: 0.0,
            torsional_damping_nm_s_per_rad: p.motor.viscous_friction_nm_s_per_rad,
            bulk_modulus_pa: p.fluid.bulk_modulus_pa,
            line_volume_m3: p.cylinder.chamber1_volume_m3,
        }
    }

    /// D in m³/rad.
    fn d(&self) -> f64 {
        self.displacement_m3_per_rev / (2.0 * PI)
    }

    /// A/D, rad/m (eq 1).
    pub fn gear_ratio_rad_per_m(&self) -> f64 {
        self.area_m2 / self.d()
    }

    /// Equivalent mass m_Eq = (A/D)² I, kg (eq 13).
    pub fn equivalent_mass_kg(&self) -> f64 {
        self.gear_ratio_rad_per_m().powi(2) * self.inertia_kg_m2
    }

    /// Combined damping c = c_1 + (A/D)² c_2 referred to the output, N·s/m.
    pub fn combined_damping_n_s_per_m(&self) -> f64 {
        self.strut_damping_n_s_per_m + self.gear_ratio_rad_per_m().powi(2) * self.torsional_damping_nm_s_per_rad
    }

    /// Natural frequency ω_n = (D/A)·sqrt(k/I), Hz (eq 12).
    pub fn natural_frequency_hz(&self) -> f64 {
        (self.stiffness_n_per_m / self.inertia_kg_m2).sqrt() / self.gear_ratio_rad_per_m() / (2.0 * PI)
    }

    /// Damping ratio ζ = c / (2·sqrt(k·m_Eq)).
    pub fn damping_ratio(&self) -> f64 {
        self.combined_damping_n_s_per_m() / (2.0 * (self.stiffness_n_per_m * self.equivalent_mass_kg()).sqrt())
    }

    /// Resonant frequency ω_r = ω_n·sqrt(1 - 2ζ²), Hz (eq 14); `None` when 2ζ² >= 1.
    pub fn resonant_frequency_hz(&self) -> Option<f64> {
        let z = self.damping_ratio();
        let r = 1.0 - 2.0 * z * z;
        (r > 0.0).then(|| self.natural_frequency_hz() * r.sqrt())
    }

    /// Torsional transmission stiffness k_2 = 2·B·D²/V_To, N·m/rad (eq 3).
    pub fn torsional_stiffness_nm_per_rad(&self) -> f64 {
        2.0 * self.bulk_modulus_pa * self.d().powi(2) / self.line_volume_m3
    }

    /// k_2 referred to the linear output, (A/D)²·k_2, N/m.
    pub fn output_transmission_stiffness_n_per_m(&self) -> f64 {
        self.gear_ratio_rad_per_m().powi(2) * self.torsional_stiffness_nm_per_rad()
    }

    /// Torque amplitude of a loss-free, purely active system, (D/A)·k·X, N·m.
    pub fn loss_free_torque_nm(&self, amplitude_m: f64) -> f64 {
        self.stiffness_n_per_m * amplitude_m / self.gear_ratio_rad_per_m()
    }

    /// Required torque per displacement T_Mo/X for zero net force, N·m/m (eq 6, with the strut
    /// stiffness written k where the paper prints k_1).
    pub fn required_torque_per_displacement(&self, freq_hz: f64) -> Complex<f64> {
        let s = Complex::new(0.0, 2.0 * PI * freq_hz);
        let (r, i, k, c1, c2, k2) = self.coefficients();
        let poly = s.powi(3) * (c1 * i / k2)
            + s.powi(2) * (r * r * i + c2 * c1 / k2 + k * i / k2)
            + s * (c2 * k / k2 + c1 + c2 * r * r)
            + k;
        -poly / r // eq 6
    }

    /// Required torque per displacement with a rigid fluid, N·m/m (eq 10).
    pub fn required_torque_per_displacement_rigid(&self, freq_hz: f64) -> Complex<f64> {
        let w = 2.0 * PI * freq_hz;
        let (r, i, k, ..) = self.coefficients();
        let c = self.combined_damping_n_s_per_m();
        -Complex::new(k - r * r * i * w * w, c * w) / r // eq 10
    }

    /// Passive force per displacement F_Fu/X with zero motor torque, N/m (eq 7).
    pub fn passive_force_per_displacement(&self, freq_hz: f64) -> Complex<f64> {
        let s = Complex::new(0.0, 2.0 * PI * freq_hz);
        let (r, i, k, c1, c2, k2) = self.coefficients();
        let rotor = s * s * i + s * c2;
        rotor * (r * r * k2) / (rotor + k2) + s * c1 + k // eq 7
    }

    /// Passive force per displacement with a rigid fluid, N/m (eq 11).
    pub fn passive_force_per_displacement_rigid(&self, freq_hz: f64) -> Complex<f64> {
        let w = 2.0 * PI * freq_hz;
        let (r, i, k, ..) = self.coefficients();
        Complex::new(k - r * r * i * w * w, self.combined_damping_n_s_per_m() * w) // eq 11
    }

    /// The rotor-on-fluid mode with the piston held (eq 4 with x = 0): its eigenvalues, from the
    /// state-space matrix of (θ, ω), rad/s.
    pub fn locked_piston_eigenvalues(&self) -> [Complex<f64>; 2] {
        let (_, i, _, _, c2, k2) = self.coefficients();
        let a = Matrix2::new(0.0, 1.0, -k2 / i, -c2 / i);
        let e = a.complex_eigenvalues();
        [e[0], e[1]]
    }

    /// The frequency below `max_hz` at which |f(freq)| is least, Hz (golden-section refined grid
    /// search: |eq 6| and |eq 7| each have one minimum in the band of interest).
    pub fn minimum_frequency_hz(f: impl Fn(f64) -> Complex<f64>, max_hz: f64) -> f64 {
        let n = 2000;
        let mut best = (0.0, f64::INFINITY);
        for j in 1..=n {
            let fr = max_hz * j as f64 / n as f64;
            let m = f(fr).norm();
            if m < best.1 {
                best = (fr, m);
            }
        }
        let (mut lo, mut hi) = (best.0 - max_hz / n as f64, best.0 + max_hz / n as f64);
        for _ in 0..60 {
            let a = lo + (hi - lo) * 0.382;
            let b = lo + (hi - lo) * 0.618;
            if f(a).norm() < f(b).norm() {
                hi = b;
            } else {
                lo = a;
            }
        }
        0.5 * (lo + hi)
    }

    fn coefficients(&self) -> (f64, f64, f64, f64, f64, f64) {
        (
            self.gear_ratio_rad_per_m(),
            self.inertia_kg_m2,
            self.stiffness_n_per_m,
            self.strut_damping_n_s_per_m,
            self.torsional_damping_nm_s_per_rad,
            self.torsional_stiffness_nm_per_rad(),
        )
    }

    /// The report of `plant linear`: the figures of Section 2 and the Bode data of eqs 6-11.
    pub fn report(&self, amplitude_m: f64, freq_hz: f64) -> LinearReport {
        let eig = self.locked_piston_eigenvalues();
        let bode = (1..=200)
            .map(|j| {
                let f = 0.5 * j as f64;
                let t = self.required_torque_per_displacement(f);
                let tr = self.required_torque_per_displacement_rigid(f);
                let p = self.passive_force_per_displacement(f);
                let pr = self.passive_force_per_displacement_rigid(f);
                BodePoint {
                    freq_hz: f,
                    torque_per_displacement_nm_per_m: t.norm(),
                    torque_phase_deg: t.arg().to_degrees(),
                    torque_per_displacement_rigid_nm_per_m: tr.norm(),
                    torque_phase_rigid_deg: tr.arg().to_degrees(),
                    passive_force_per_displacement_n_per_m: p.norm(),
                    passive_force_phase_deg: p.arg().to_degrees(),
                    passive_force_per_displacement_rigid_n_per_m: pr.norm(),
                    passive_force_phase_rigid_deg: pr.arg().to_degrees(),
                }
            })
            .collect();
        LinearReport {
            params: self.clone(),
            gear_ratio_rad_per_m: self.gear_ratio_rad_per_m(),
            equivalent_mass_kg: self.equivalent_mass_kg(),
            natural_frequency_hz: self.natural_frequency_hz(),
            damping_ratio: self.damping_ratio(),
            resonant_frequency_hz: self.resonant_frequency_hz(),
            torsional_stiffness_nm_per_rad: self.torsional_stiffness_nm_per_rad(),
            output_transmission_stiffness_kn_per_mm: self.output_transmission_stiffness_n_per_m() * 1e-6,
            locked_piston_mode_hz: eig[0].norm() / (2.0 * PI),
            locked_piston_mode_damping_ratio: -eig[0].re / eig[0].norm(),
            minimum_torque_frequency_hz: Self::minimum_frequency_hz(
                |f| self.required_torque_per_displacement(f),
                100.0,
            ),
            minimum_passive_force_frequency_hz: Self::minimum_frequency_hz(
                |f| self.passive_force_per_displacement(f),
                100.0,
            ),
            loss_free_torque: LossFree {
                freq_hz,
                amplitude_mm: amplitude_m * 1e3,
                torque_nm: self.loss_free_torque_nm(amplitude_m),
                required_torque_eq6_nm: self.required_torque_per_displacement(freq_hz).norm() * amplitude_m,
            },
            bode,
        }
    }
}

/// The torque of a loss-free active system at one operating point, against eq 6.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct LossFree {
    /// Excitation frequency, Hz.
    pub freq_hz: f64,
    /// Displacement amplitude X, mm.
    pub amplitude_mm: f64,
    /// (D/A)·k·X, N·m.
    pub torque_nm: f64,
    /// |eq 6|·X at this frequency: what the hybrid system needs, N·m.
    pub required_torque_eq6_nm: f64,
}

/// One frequency of the Bode data.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
#[allow(missing_docs)] // names carry their meaning and unit
pub struct BodePoint {
    pub freq_hz: f64,
    pub torque_per_displacement_nm_per_m: f64,
    pub torque_phase_deg: f64,
    pub torque_per_displacement_rigid_nm_per_m: f64,
    pub torque_phase_rigid_deg: f64,
    pub passive_force_per_displacement_n_per_m: f64,
    pub passive_force_phase_deg: f64,
    pub passive_force_per_displacement_rigid_n_per_m: f64,
    pub passive_force_phase_rigid_deg: f64,
}

/// Everything `plant linear` reports.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
#[allow(missing_docs)] // names carry their meaning and unit
pub struct LinearReport {
    pub params: LinearParams,
    pub gear_ratio_rad_per_m: f64,
    pub equivalent_mass_kg: f64,
    pub natural_frequency_hz: f64,
    pub damping_ratio: f64,
    pub resonant_frequency_hz: Option<f64>,
    pub torsional_stiffness_nm_per_rad: f64,
    pub output_transmission_stiffness_kn_per_mm: f64,
    pub locked_piston_mode_hz: f64,
    pub locked_piston_mode_damping_ratio: f64,
    pub minimum_torque_frequency_hz: f64,
    pub minimum_passive_force_frequency_hz: f64,
    pub loss_free_torque: LossFree,
    pub bode: Vec<BodePoint>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn table1_matches_section_2_3() {
        let l = LinearParams::table1();
        assert!(close(l.natural_frequency_hz(), 26.1, 0.05), "f_n {}", l.natural_frequency_hz());
        assert!(close(l.damping_ratio(), 0.246, 0.0005), "zeta {}", l.damping_ratio());
        let fr = l.resonant_frequency_hz().unwrap_or(0.0);
        assert!(close(fr, 24.5, 0.05), "f_r {fr}");
        assert!(close(l.torsional_stiffness_nm_per_rad(), 11.5, 0.05), "k2 {}", l.torsional_stiffness_nm_per_rad());
        assert!(close(l.output_transmission_stiffness_n_per_m() * 1e-6, 61.0, 0.5));
    }

    #[test]
    fn table3_matches_the_prototype() {
        let l = LinearParams::from_params(&Params::table3(), "Table 3");
        assert!(close(l.gear_ratio_rad_per_m(), 2273.5, 0.1), "A/D {}", l.gear_ratio_rad_per_m());
        assert!(close(l.natural_frequency_hz(), 22.6, 0.05), "f_n {}", l.natural_frequency_hz());
        assert!(close(l.loss_free_torque_nm(0.18e-3), 1.156, 0.0005), "{}", l.loss_free_torque_nm(0.18e-3));
    }

    #[test]
    fn compliance_lowers_the_minimum_torque_frequency_and_rigid_limit_is_eq_10() {
        let mut l = LinearParams::table1();
        let with = LinearParams::minimum_frequency_hz(|f| l.required_torque_per_displacement(f), 100.0);
        assert!(with < l.natural_frequency_hz() - 1.0, "{with}");
        // Eq 6 tends to eq 10 as k2 -> infinity (B -> infinity).
        l.bulk_modulus_pa *= 1e9;
        for f in [5.0, 20.0, 40.0] {
            let a = l.required_torque_per_displacement(f);
            let b = l.required_torque_per_displacement_rigid(f);
            assert!((a - b).norm() <= 1e-6 * b.norm(), "{f}: {a} vs {b}");
            let a = l.passive_force_per_displacement(f);
            let b = l.passive_force_per_displacement_rigid(f);
            assert!((a - b).norm() <= 1e-6 * b.norm(), "{f}: {a} vs {b}");
        }
    }

    #[test]
    fn passive_force_is_zero_torque_case_of_eq_5() {
        // With T = 0 eq 5 is eq 7; eq 6 is the torque that makes eq 5 zero: check it does.
        let l = LinearParams::table1();
        for f in [3.0, 17.0, 55.0] {
            let s = Complex::new(0.0, 2.0 * PI * f);
            let (r, i, _, _, c2, k2) = l.coefficients();
            let t = l.required_torque_per_displacement(f);
            let force = l.passive_force_per_displacement(f) + t * (r * k2) / (s * s * i + s * c2 + k2);
            assert!(force.norm() < 1e-6 * l.stiffness_n_per_m, "{f}: {force}");
        }
    }

    #[test]
    fn locked_piston_mode_is_sqrt_k2_over_i() {
        let l = LinearParams::table1();
        let e = l.locked_piston_eigenvalues();
        let wn = (l.torsional_stiffness_nm_per_rad() / l.inertia_kg_m2).sqrt();
        assert!(close(e[0].norm(), wn, 1e-6 * wn));
    }
}
