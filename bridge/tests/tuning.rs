//! Live tuning through the parameter service, end to end in one process: a law that declares a
//! parameter but does not say its value is still tuned, and the value before is recorded as not
//! said (null in the summaries), never as a number.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use std::time::Duration;

use bridge::pacing::WaitMode;
use bridge::params::{ParamRequest, ParamSpec, Range, param_status};
use bridge::service::{ParamClient, collect_replies};
use bridge::tuning::{Tunable, Tuning};
use bridge::{ControllerEnd, Namespace};

/// A law that lets `k` change but never says what it is.
struct Unsaid(f64);

const SPECS: [ParamSpec; 1] = [ParamSpec { name: "k", unit: "1", range: Range::Fraction }];

impl Tunable for Unsaid {
    fn parameters(&self) -> &[ParamSpec] {
        &SPECS
    }

    fn parameter(&self, _name: &str) -> Option<f64> {
        None
    }

    fn set_parameter(&mut self, _name: &str, value: f64, _tick: u64) -> bool {
        self.0 = value;
        true
    }
}

#[test]
fn a_value_the_law_does_not_say_is_recorded_as_not_said() {
    bridge::service::init_logging();
    let ns = Namespace::new(&format!("tuning-{}", std::process::id())).unwrap();
    let end = ControllerEnd::open(&ns, WaitMode::Spin).unwrap();
    let mut tuning = Tuning::new(end.serve_parameters(&ns).unwrap());
    let client = ParamClient::open(&ns).unwrap();
    let mut law = Unsaid(0.1);
    let pending = client.send(ParamRequest::set("k", 0.5, None)).unwrap();
    tuning.look(&law, 7);
    tuning.apply_due(&mut law, 7);
    tuning.answer_applied();
    let replies = collect_replies(pending, Duration::from_secs(5)).unwrap();
    let r = replies[0].1[0];
    assert_eq!((r.status, r.value, r.tick, law.0), (param_status::APPLIED, 0.5, 7, 0.5));
    assert_eq!((r.previous_said(), r.was().as_str()), (None, "(was not said)"));
    let changes = tuning.changes(law.parameters());
    assert_eq!(changes[0].previous, None);
    let json = serde_json::to_value(&changes).unwrap();
    assert_eq!(json[0]["previous"], serde_json::Value::Null, "{json}");
    let back: Vec<bridge::params::ParameterChange> = serde_json::from_value(json).unwrap();
    assert_eq!(back, changes);
}
