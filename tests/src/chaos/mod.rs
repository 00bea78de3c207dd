//! `hil chaos`: the loop under seeded faults, one per round, and the invariants checked after
//! each. A round runs plant, controller and viz (recording) for a short real-time run in one
//! namespace that every round reuses (so a round that needed a clean-up after the last would
//! fail), applies its fault at a seeded instant, and checks what the README promises.
//!
//! - [`faults`]: the faults and how each is applied.
//! - [`round`]: one round's processes and what became of them.
//! - [`checks`]: the invariants, from a round's outcome.
//! - [`watch`]: a subscriber that checks every sample's applied torque.
//! - [`intruders`]: across hosts, the relays that must not get in.

mod checks;
mod cut;
mod faults;
mod intruders;
mod round;
mod watch;

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Result, bail};
use bridge::pacing::WaitMode;
use bridge::summary::RelaySummary;
use serde::Serialize;

pub use faults::Fault;

use crate::spec::LoopTransport;

/// What `hil chaos` runs.
#[derive(Debug, Clone)]
pub struct ChaosSpec {
    /// Rounds.
    pub rounds: usize,
    /// Seed of the faults' order, instants and lengths.
    pub seed: u64,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Plant run time of a round, s.
    pub round_s: f64,
    /// Wait mode of plant and controller.
    pub wait: WaitMode,
    /// Namespace every round uses.
    pub namespace: String,
    /// Folder of the rounds' folders and the report.
    pub dir: PathBuf,
    /// The controller under test (default: ours, passive 1 N·m).
    pub under_test: crate::spec::UnderTest,
    /// What carries the loop: one domain, or two joined by relays over Zenoh (and then the
    /// relays' faults are dealt too).
    pub transport: LoopTransport,
    /// Deal only these kinds (empty: every kind of the transport).
    pub only: Vec<Fault>,
}

impl ChaosSpec {
    /// The kinds a deck holds.
    pub fn deck(&self) -> Vec<Fault> {
        let all = Fault::deck(self.transport == LoopTransport::Zenoh);
        if self.only.is_empty() { all } else { all.into_iter().filter(|f| self.only.contains(f)).collect() }
    }
}

/// One invariant that did not hold.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct Failure {
    /// Round, from 0.
    pub round: usize,
    /// The round's fault.
    pub fault: String,
    /// The invariant.
    pub invariant: String,
    /// What was found.
    pub detail: String,
}

/// One round, as the report lists it.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct RoundReport {
    /// Round, from 0.
    pub round: usize,
    /// Its fault.
    pub fault: String,
    /// When the fault was applied, s after the plant started.
    pub at_s: f64,
    /// How long a stop lasted or a peer was away, s (0 where it does not apply).
    pub away_s: f64,
    /// Whether every invariant held (false for a skipped round).
    pub held: bool,
    /// Why the round was not run: its fault cannot be made here (a link's cut needs root).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skipped: Option<String>,
    /// What a `link_cut` round cut: `veth` (a network namespace's pair, the host's end taken
    /// down).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cut_with: Option<String>,
    /// Samples the watcher checked.
    pub samples_watched: u64,
    /// The time the loop was broken (the plant's `broken_s`: from the first missed deadline to
    /// the first answer on time again), s; none where the round's plant left no summary.
    pub outage_s: Option<f64>,
    /// Across hosts: the round's relays' summaries as they wrote them (a killed relay's is
    /// missing; its replacement's follows).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub relays: Vec<RelaySummary>,
    /// Its folder.
    pub dir: String,
}

/// What `hil chaos` reports (`chaos.json`).
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct ChaosReport {
    /// Rounds run.
    pub rounds: usize,
    /// The seed.
    pub seed: u64,
    /// Tick rate, Hz.
    pub rate_hz: f64,
    /// Plant run time of a round, s.
    pub round_s: f64,
    /// The controller under test, a user's command (none: ours, or `controller_fmu`).
    pub controller_cmd: Option<String>,
    /// The FMU under test in our runner (none: ours, or `controller_cmd`).
    pub controller_fmu: Option<std::path::PathBuf>,
    /// What carried the loop: `local` (one domain) or `zenoh` (two domains, two relays over
    /// mutual TLS, a lab made for each round in its folder).
    pub transport: LoopTransport,
    /// Rounds per fault kind.
    pub faults: BTreeMap<String, usize>,
    /// The invariants checked after every round.
    pub invariants: Vec<&'static str>,
    /// Whether every invariant held in every round.
    pub invariants_held: bool,
    /// The invariants that did not.
    pub failures: Vec<Failure>,
    /// Rounds not run, their fault impossible here (each says why in its report).
    pub skipped_rounds: usize,
    /// Each round.
    pub round_reports: Vec<RoundReport>,
}

/// The seeded generator of the faults, instants and lengths.
pub use plant::random::Random as Rng;

/// The faults in a seeded order: each kind of `kinds` once in every `kinds.len()` rounds.
pub fn schedule(rounds: usize, kinds: &[Fault], rng: &mut Rng) -> Vec<Fault> {
    let mut out = Vec::with_capacity(rounds);
    while out.len() < rounds && !kinds.is_empty() {
        let mut deck = kinds.to_vec();
        for i in (1..deck.len()).rev() {
            deck.swap(i, rng.below(i + 1));
        }
        out.extend(deck);
    }
    out.truncate(rounds);
    out
}

/// Runs every round; prints a line per round.
pub fn chaos(spec: &ChaosSpec) -> Result<ChaosReport> {
    std::fs::create_dir_all(&spec.dir)?;
    let mut rng = Rng::new(spec.seed);
    let kinds = spec.deck();
    if kinds.is_empty() {
        bail!("no fault kind to deal: --only names none of the {:?} transport's", spec.transport);
    }
    let faults = schedule(spec.rounds, &kinds, &mut rng);
    let mut report = ChaosReport {
        rounds: spec.rounds,
        seed: spec.seed,
        rate_hz: spec.rate_hz,
        round_s: spec.round_s,
        controller_cmd: spec.under_test.controller_cmd.clone(),
        controller_fmu: spec.under_test.controller_fmu.clone(),
        transport: spec.transport,
        faults: BTreeMap::new(),
        invariants: checks::INVARIANTS.to_vec(),
        invariants_held: true,
        failures: Vec::new(),
        skipped_rounds: 0,
        round_reports: Vec::new(),
    };
    for (i, fault) in faults.into_iter().enumerate() {
        if bridge::signal::termination_requested() {
            break;
        }
        let plan = round::Plan::draw(i, fault, spec, &mut rng);
        let outcome = round::run(spec, &plan)?;
        let broken = if outcome.skipped.is_some() { Vec::new() } else { checks::check(spec, &plan, &outcome) };
        *report.faults.entry(fault.name().to_string()).or_default() += 1;
        let held = broken.is_empty() && outcome.skipped.is_none();
        report.skipped_rounds += usize::from(outcome.skipped.is_some());
        let verdict = match &outcome.skipped {
            Some(why) => format!("skipped: {why}"),
            None if held => "held".to_string(),
            None => format!("BROKEN: {}", names(&broken)),
        };
        println!(
            "round {i:>4} {:<27} at {:.2} s{}: {verdict}",
            fault.name(),
            plan.at_s,
            if plan.away_s > 0.0 { format!(", {:.2} s away", plan.away_s) } else { String::new() },
        );
        report.round_reports.push(RoundReport {
            round: i,
            fault: fault.name().to_string(),
            at_s: plan.at_s,
            away_s: plan.away_s,
            held,
            skipped: outcome.skipped.clone(),
            cut_with: (fault == Fault::LinkCut && outcome.skipped.is_none()).then(|| "veth".to_string()),
            samples_watched: outcome.watch.samples,
            outage_s: checks::outage_s(&plan, &outcome),
            relays: checks::relay_summaries(&plan),
            dir: plan.dir.display().to_string(),
        });
        report.failures.extend(broken.into_iter().map(|(invariant, detail)| Failure {
            round: i,
            fault: fault.name().to_string(),
            invariant: invariant.to_string(),
            detail,
        }));
    }
    report.rounds = report.round_reports.len();
    report.invariants_held = report.failures.is_empty();
    // What the killed processes left in shared memory (as the namespace's next node would).
    if let Ok(ns) = bridge::Namespace::new(&spec.namespace) {
        crate::session::remove_what_the_dead_left(&ns, None);
    }
    Ok(report)
}

fn names(broken: &[(&'static str, String)]) -> String {
    broken.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// The table `hil chaos` prints at the end.
pub fn print(r: &ChaosReport) {
    println!("{} rounds at {} Hz, {} s each, seed {}", r.rounds, r.rate_hz, r.round_s, r.seed);
    println!("{:<28} {:>6} {:>8}", "fault", "rounds", "broken");
    for (fault, n) in &r.faults {
        let broken: std::collections::BTreeSet<usize> =
            r.failures.iter().filter(|f| &f.fault == fault).map(|f| f.round).collect();
        println!("{fault:<28} {n:>6} {:>8}", broken.len());
    }
    for f in &r.failures {
        println!("  round {} ({}): {}: {}", f.round, f.fault, f.invariant, f.detail);
    }
    if r.skipped_rounds > 0 {
        println!("{} rounds skipped: their fault cannot be made here (see each round's report)", r.skipped_rounds);
    }
    println!(
        "invariants ({}): {}",
        r.invariants.join(", "),
        if r.invariants_held { "all held" } else { "NOT ALL HELD" }
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schedule_deals_every_fault_once_per_deck_and_repeats_with_its_seed() {
        let a = schedule(2 * Fault::ALL.len(), &Fault::ALL, &mut Rng::new(7));
        let b = schedule(2 * Fault::ALL.len(), &Fault::ALL, &mut Rng::new(7));
        assert_eq!(a, b);
        for deck in a.chunks(Fault::ALL.len()) {
            for f in Fault::ALL {
                assert_eq!(deck.iter().filter(|&&d| d == f).count(), 1, "{deck:?}");
            }
        }
        assert_ne!(a, schedule(2 * Fault::ALL.len(), &Fault::ALL, &mut Rng::new(8)));
        let across = Fault::deck(true);
        let c = schedule(2 * across.len(), &across, &mut Rng::new(7));
        for deck in c.chunks(across.len()) {
            for f in &across {
                assert_eq!(deck.iter().filter(|d| *d == f).count(), 1, "{deck:?}");
            }
        }
        let mut r = Rng::new(1);
        assert!((0..1000).map(|_| r.range(0.2, 0.8)).all(|x| (0.2..0.8).contains(&x)));
    }
}
