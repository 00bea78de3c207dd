//! Measured, not guessed: what publishing, receiving and recording latencies allocate once the
//! ends are open. Our code allocates nothing; iceoryx2 0.10's `loan_uninit` allocates one 48-byte
//! `Rc` per sample it loans (its sample's shared state), freed when the sample is sent: a
//! thread-cache hit in glibc's malloc (no lock, no system call), but an allocation all the same,
//! so the test pins it at exactly one per published sample to catch any other.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use bridge::pacing::WaitMode;
use bridge::sample::{Command, SensorSample};
use bridge::{ControllerEnd, Namespace, PlantEnd, clock};
use bridge_runtime::alloc_count::{Counting, allocations_in};
use bridge_runtime::latency::LatencyHistogram;

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_exchange_allocates_nothing_but_iceoryx2s_one_loan_per_publish() {
    bridge::service::init_logging();
    let ns = Namespace::new(&format!("noalloc-{}", std::process::id())).unwrap();
    let plant = PlantEnd::open(&ns, WaitMode::Spin).unwrap();
    let controller = ControllerEnd::open(&ns, WaitMode::Spin).unwrap();
    let mut histogram = LatencyHistogram::new();
    let exchange = |k: u64, histogram: &mut LatencyHistogram| {
        let t = clock::now_ns();
        plant.publish(&SensorSample { seq: k, tick_time_ns: t, ..SensorSample::default() }).unwrap();
        let s = loop {
            if let Some(s) = controller.receive_sample().unwrap() {
                break s;
            }
        };
        controller.send(&Command { answers_seq: s.seq, seq: k, ..Command::default() }).unwrap();
        let c = loop {
            if let Some(c) = plant.receive_command().unwrap() {
                break c;
            }
        };
        assert_eq!(c.answers_seq, k);
        histogram.record(clock::now_ns() - t);
    };
    // The first exchanges set up the connections (that allocates, once).
    for k in 0..100 {
        exchange(k, &mut histogram);
    }
    let ((), allocations) = allocations_in(|| {
        for k in 100..10_100 {
            exchange(k, &mut histogram);
        }
    });
    // Two publishes per round trip (sample and command), one iceoryx2 loan each.
    assert_eq!(allocations, 2 * 10_000, "{allocations} allocations in 10 000 round trips");
    assert_eq!(histogram.count(), 10_100);
}

/// A law with one parameter, in (0, 1].
struct OneGain(f64);

const GAIN: [bridge::params::ParamSpec; 1] =
    [bridge::params::ParamSpec { name: "gain", unit: "1", range: bridge::params::Range::Fraction }];

impl bridge_runtime::tuning::Tunable for OneGain {
    fn parameters(&self) -> &[bridge::params::ParamSpec] {
        &GAIN
    }

    fn parameter(&self, _name: &str) -> Option<f64> {
        Some(self.0)
    }

    fn set_parameter(&mut self, _name: &str, value: f64, _tick: u64) -> bool {
        self.0 = value;
        true
    }
}

#[test]
fn refusing_a_peers_value_out_of_range_allocates_no_more_than_a_read() {
    use bridge::params::ParamRequest;
    bridge::service::init_logging();
    let ns = Namespace::new(&format!("noalloc-tune-{}", std::process::id())).unwrap();
    let end = ControllerEnd::open(&ns, WaitMode::Spin).unwrap();
    let mut tuning = bridge_runtime::tuning::Tuning::new(
        bridge_runtime::parameter_services::ParamServer::controller(&end, &ns).unwrap(),
    );
    let client = bridge_runtime::parameter_services::ParamClient::open(&ns).unwrap();
    let law = OneGain(0.5);
    let mut looked = |request: ParamRequest| {
        let pending = client.send(request).unwrap();
        let ((), n) = allocations_in(|| tuning.look(&law, 1));
        let replies =
            bridge_runtime::parameter_services::collect_replies(pending, std::time::Duration::from_secs(5)).unwrap();
        (replies[0].1[0].status, n)
    };
    // The first look connects to the client (iceoryx2 allocates then, once).
    looked(ParamRequest::get("gain"));
    let (read, read_allocations) = looked(ParamRequest::get("gain"));
    let (refused, refused_allocations) = looked(ParamRequest::set("gain", 7.0, None));
    assert_eq!((read, refused), (bridge::params::param_status::OK, bridge::params::param_status::OUT_OF_RANGE));
    assert_eq!(refused_allocations, read_allocations, "the refusal allocates beyond the reply");
}
