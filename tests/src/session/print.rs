//! The table `hil run` prints.

use bridge::summary::PlantLatency;
use bridge_runtime::accounting::Accounting;

use super::RunSummary;

fn us(ns: u64) -> f64 {
    ns as f64 * 1e-3
}

/// The short table `hil run` prints.
pub fn print(s: &RunSummary) {
    println!(
        "run {} (namespace {}, plant pid {}, controller pid {})",
        s.dir, s.namespace, s.plant_pid, s.controller_pid
    );
    println!(
        "  {} Hz, {}{}, {:.2} s: {} cycles, {} deadline misses ({:.3} %), {} late, {} lost, {} rejected, {} in safe state",
        s.plant.rate_hz,
        s.plant.wait,
        if s.plant.lockstep { ", lock-step" } else { "" },
        s.plant.duration_s,
        s.plant.cycles,
        s.plant.deadline_misses,
        100.0 * s.miss_rate(),
        s.plant.late_commands,
        s.lost_samples(),
        s.plant.rejected_commands,
        s.plant.safe_state_ticks
    );
    let a = &s.accounting;
    if s.plant.stalls > 0 {
        println!(
            "  the plant stalled {} times ({} tick slots skipped, {:.3} s): its process was stopped or not run",
            s.plant.stalls, s.plant.stalled_ticks, s.plant.stall_s
        );
    }
    if let Some(cmd) = &s.controller_cmd {
        println!("  controller under test: `{cmd}`");
    }
    if let Some(fmu) = &s.controller_fmu {
        println!("  controller under test: the FMU {} in our runner", fmu.display());
    }
    if s.controller.is_none() {
        println!(
            "  accounting: the controller wrote no summary: only the plant's counts are checked ({} ticks, {} commands received, {} lost): {}",
            s.plant.cycles,
            a.commands_received,
            a.commands_lost,
            if a.accounted { "they add up" } else { "NOT ACCOUNTED" }
        );
    } else {
        print_accounting(a);
    }
    if let Some(f) = &s.plant.faults {
        for line in f.lines(&s.plant.latency_ns.injected_delay) {
            println!("  {line}");
        }
    }
    print_latency(&s.plant.latency_ns);
    print_relays(s);
    if let Some(e) = &s.viz_error {
        println!("  {e}: the loop did not wait for it and is unaffected");
    }
    if let Some(v) = &s.viz {
        println!(
            "  viz: {} samples received, {} lost, {} before joining, {} folded into {} display rows",
            v.samples_received, v.samples_lost, v.samples_before_join, v.samples_decimated, v.rows_logged
        );
    }
    print_outcome(s);
}

/// The lock-step check, the broken loop, the misses and the force.
fn print_outcome(s: &RunSummary) {
    if let Some(r) = s.plant.lockstep_steps_per_s {
        let same = match s.lockstep_identical {
            Some(true) => "bit-identical to the same code in one process",
            Some(false) => "NOT bit-identical to the same code in one process",
            None => "not compared (the controller under test is not our code: nothing to run in one process)",
        };
        let cpu = |c: Option<usize>| c.map_or_else(|| "unpinned".to_string(), |c| format!("on CPU {c}"));
        let pins = format!("plant {}, controller {}", cpu(s.plant_cpu), cpu(s.controller_cpu));
        println!("  lock-step: {r:.0} steps/s across the processes ({pins}); channels {same}");
    }
    if s.plant.outages > 0 {
        println!("  loop broken {} times, {:.3} s in all", s.plant.outages, s.plant.broken_s);
    }
    if s.plant.deadline_misses > 0 && !s.plant.lockstep {
        println!(
            "  deadline misses are the host's timing as much as the loop's: compare {} with this machine's in tests/MEASUREMENTS.md (\"The default run\", \"Wait modes\") or measure it beside bare iceoryx2 with `hil stress --baseline`",
            s.plant.wait
        );
    }
    if let Some(f) = &s.plant.force {
        println!("  {}", f.line());
    }
}

/// The latency table of a run, µs.
fn print_latency(l: &PlantLatency) {
    println!("  latency, µs         p50      p99    p99.9   p99.99      max    count");
    for (name, p) in [
        ("round trip", &l.round_trip),
        ("sensor leg", &l.sensor_leg),
        ("command leg", &l.command_leg),
        ("controller", &l.controller_compute),
        ("plant step", &l.step),
        ("wake lateness", &l.wake_lateness),
    ] {
        println!(
            "  {name:<15} {:8.2} {:8.2} {:8.2} {:8.2} {:8.2} {:8}",
            us(p.p50),
            us(p.p99),
            us(p.p999),
            us(p.p9999),
            us(p.max),
            p.count
        );
    }
}

/// What carried the loop; a relayed run's relays: what each carried, and whether it adds up
/// across them.
fn print_relays(s: &RunSummary) {
    if !s.plant.transport.is_empty() {
        println!("  carried by {}", s.plant.transport);
    }
    if s.plant.legs_left_out > 0 {
        println!(
            "  one-way legs left out for {} answers: the controller's stamps are not on the plant's clock (the round trip counts every answer)",
            s.plant.legs_left_out
        );
    }
    for r in &s.relays {
        println!(
            "  {} relay ({}, {}, peer {}, domain {}): out {} of {} forwarded, in {} of {} ({} before its peer was there, {} refused); residence p50 {:.1} µs, p99 {:.1} µs",
            r.side,
            r.endpoint,
            r.security,
            r.peer_identity.as_deref().unwrap_or("not authenticated"),
            if r.domain.is_empty() { "(default)" } else { &r.domain },
            r.outbound.forwarded,
            r.outbound.received,
            r.inbound.forwarded,
            r.inbound.received,
            r.inbound.dropped_no_peer,
            r.inbound.refused + r.inbound.malformed,
            us(r.residence_ns.p50),
            us(r.residence_ns.p99)
        );
    }
    if !s.relays.is_empty() {
        match s.relay_imbalances.as_slice() {
            [] => match super::summary::handshakes_lost_on_link(&s.relays) {
                0 => println!("  across the relays: every sample and command accounted"),
                n => println!(
                    "  across the relays: every sample and command accounted; {n} handshakes lost as the link came up (the plant repeats them until one is answered)"
                ),
            },
            list => list.iter().for_each(|l| println!("  across the relays: NOT ACCOUNTED: {l}")),
        }
    }
}

/// Both sides' counts, and whether they add up.
fn print_accounting(a: &Accounting) {
    println!(
        "  accounting: samples {} sent = {} received + {} lost + {} before join; {} skipped by the controller (a newer one was waiting: it answers the newest); commands {} sent = {} received + {} lost: {}",
        a.samples_sent,
        a.samples_received,
        a.samples_lost,
        a.samples_before_join,
        a.samples_skipped,
        a.commands_sent,
        a.commands_received,
        a.commands_lost,
        if a.accounted { "all accounted" } else { "NOT ACCOUNTED" }
    );
}
