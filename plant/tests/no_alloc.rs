//! Measured, not guessed: a plant tick and the force measure allocate nothing.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use plant::measure::Harmonic;
use plant::{Excitation, Params, Plant};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator, counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_tick_allocates_nothing() {
    let mut p = Params::table3();
    p.sensors.load_cell_noise_n = 1.0;
    p.sensors.resolver_quantisation = true;
    p.relief.enabled = true;
    let mut plant = Plant::new(&p, Excitation::Sine { amplitude_m: 0.18e-3, freq_hz: 20.0 });
    let mut force = Harmonic::new(20.0);
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..20_000 {
        let out = plant.step(1.0, 1e-4);
        force.push(out.sim_time_s, out.channels.load_cell_force_n);
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert_eq!(after - before, 0);
    assert!(force.summary().rms > 0.0);
}
