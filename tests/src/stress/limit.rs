//! Lock-step's limit. A step is a round trip plus the plant's step plus the law's step, all on
//! the critical path: [`step_costs`] measures the two steps in this process (the run's plant,
//! excitation and law, batch by batch, one clock read a batch), the round trip is the bare
//! iceoryx2 back-to-back ping-pong's of the same run; what lock-step loses beyond their sum is
//! the loops' own bookkeeping.

use std::hint::black_box;

use bridge::SensorSample;
use bridge::clock;
use controller::Controller;
use plant::Plant;

use crate::spec::Prepared;

/// Steps a batch.
const BATCH: usize = 1000;
/// Batches (the figures are their medians).
const BATCHES: usize = 21;

/// The plant's step and the law's step, ns, medians of batches.
#[derive(Debug, Clone, Copy)]
pub struct StepCosts {
    /// The plant's step at the run's rate.
    pub plant_step_ns: f64,
    /// The law's step (our controller's `step`, a sample in, a command out).
    pub law_step_ns: f64,
}

/// Measures the run's plant and law, in this process, on its samples.
pub fn step_costs(p: &Prepared) -> anyhow::Result<StepCosts> {
    let rate_hz = p.launch.plant.rate_hz;
    let dt = 1.0 / rate_hz;
    let mut plant = Plant::new(&p.params, p.launch.plant.excitation.excitation(rate_hz)?);
    let mut law = Controller::new(p.mode.clone());
    let mut samples = Vec::with_capacity(BATCH);
    let (mut plant_ns, mut law_ns) = (Vec::with_capacity(BATCHES), Vec::with_capacity(BATCHES));
    let mut demand_nm = 0.0;
    for _ in 0..BATCHES + 1 {
        samples.clear();
        let start = clock::now_ns();
        for k in 0..BATCH {
            let out = plant.step(black_box(demand_nm), dt);
            samples.push(SensorSample {
                seq: k as u64,
                sim_time_s: out.sim_time_s,
                channels: out.channels,
                applied_torque_nm: out.applied_torque_nm,
                flags: out.flags,
                ..SensorSample::default()
            });
        }
        let stepped = clock::now_ns();
        for s in &samples {
            demand_nm = black_box(law.step(s)).torque_demand_nm;
        }
        let answered = clock::now_ns();
        plant_ns.push((stepped - start) as f64 / BATCH as f64);
        law_ns.push((answered - stepped) as f64 / BATCH as f64);
    }
    // The first batch warms the caches up.
    Ok(StepCosts { plant_step_ns: median(&mut plant_ns[1..]), law_step_ns: median(&mut law_ns[1..]) })
}

/// The median of `v` (NaN for none).
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Steps per second at the limit: 1 / (round trip + plant step + law step).
pub fn limit_per_s(round_trip_ns: f64, c: StepCosts) -> f64 {
    1e9 / (round_trip_ns + c.plant_step_ns + c.law_step_ns)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limit_adds_the_three_costs() {
        let c = StepCosts { plant_step_ns: 400.0, law_step_ns: 100.0 };
        assert_eq!(limit_per_s(1500.0, c), 500_000.0);
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert!(median(&mut []).is_nan());
    }
}
