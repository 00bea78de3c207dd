//! Measured, not guessed: what publishing, receiving and recording latencies allocate once the
//! ends are open. Our code allocates nothing; iceoryx2 0.10's `loan_uninit` allocates one 48-byte
//! `Rc` per sample it loans (its sample's shared state), freed when the sample is sent: a
//! thread-cache hit in glibc's malloc (no lock, no system call), but an allocation all the same,
//! so the test pins it at exactly one per published sample to catch any other.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use std::alloc::{GlobalAlloc, Layout, System};

use bridge::latency::LatencyHistogram;
use bridge::pacing::WaitMode;
use bridge::sample::{Command, SensorSample};
use bridge::{ControllerEnd, Namespace, PlantEnd, clock};

struct Counting;

thread_local! {
    /// This thread's allocations: the test harness's own threads, and other tests running at the
    /// same time, allocate too, whenever they like.
    static ALLOCATED: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

fn count_one() {
    let _ = ALLOCATED.try_with(|n| n.set(n.get() + 1));
}

/// Allocations made by this thread while `f` runs.
fn allocations_in<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let before = ALLOCATED.with(std::cell::Cell::get);
    let r = f();
    (r, ALLOCATED.with(std::cell::Cell::get) - before)
}

// SAFETY: forwards to the system allocator, counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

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
