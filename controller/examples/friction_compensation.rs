//! A user's controller on the bench's runner: the preload plus velocity feedback that cancels the
//! motor's viscous friction, T = T0 + b·ω (ω the drive's speed feedback, b the friction of
//! Table 3). With less damping the motor-pump inertia isolates the force better near its
//! resonance. The runner does everything else (handshake, numbering, stamps, accounting,
//! signals, summary, live tuning). Run it by hand with `--namespace NS`, or let the bench start it:
//! `hil run --controller-cmd target/release/examples/friction_compensation`.

use std::process::ExitCode;

use bridge::SensorSample;
use bridge::params::{ParamSpec, Range};
use controller::{ControlLaw, Demand};

/// What live tuning may change (`hil tune set friction-nm-s-per-rad=0.003`), and within what.
const TUNABLE: [ParamSpec; 2] = [
    ParamSpec { name: "mean-torque-nm", unit: "N*m", range: Range::Closed(-18.0, 18.0) },
    ParamSpec { name: "friction-nm-s-per-rad", unit: "N*m*s/rad", range: Range::Closed(0.0, 0.1) },
];

/// T = T0 + b·ω.
struct FrictionCompensation {
    /// The preload T0, N·m.
    mean_nm: f64,
    /// The viscous friction b cancelled, N·m·s/rad.
    friction_nm_s_per_rad: f64,
}

impl ControlLaw for FrictionCompensation {
    fn step(&mut self, s: &SensorSample) -> Demand {
        Demand::torque(self.mean_nm + self.friction_nm_s_per_rad * s.channels.motor_speed_rad_per_s)
    }

    fn name(&self) -> &str {
        "friction-compensation"
    }

    fn parameters(&self) -> &[ParamSpec] {
        &TUNABLE
    }

    fn parameter(&self, name: &str) -> Option<f64> {
        match name {
            "mean-torque-nm" => Some(self.mean_nm),
            "friction-nm-s-per-rad" => Some(self.friction_nm_s_per_rad),
            _ => None,
        }
    }

    fn set_parameter(&mut self, name: &str, value: f64) {
        match name {
            "mean-torque-nm" => self.mean_nm = value,
            "friction-nm-s-per-rad" => self.friction_nm_s_per_rad = value,
            _ => {}
        }
    }
}

fn main() -> ExitCode {
    controller::serve("friction_compensation", FrictionCompensation { mean_nm: 1.0, friction_nm_s_per_rad: 2e-3 })
}
