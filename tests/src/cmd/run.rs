//! `hil run`: one run of the loop's processes, its summary printed and written.

use anyhow::{Result, bail};
use bridge::cli::bad_input;
use bridge::cli::viz::LiveArgs;
use controller::Mode;
use controller::cli::{ModeArgs, ModeName};

use crate::cli::{LoopTransport, RunArgs, VizSink};
use crate::session::{self, ControllerSpec, RelayLink, RunSpec};
use crate::{launch, reference};

/// Runs it. SIGINT or SIGTERM stops the run cleanly: its summary is written, exit status 0.
pub fn main(a: &RunArgs) -> Result<()> {
    bridge::signal::install_termination_handler();
    let params = match &a.config {
        Some(p) => plant::Params::load(p).map_err(bad_input)?,
        None => plant::Params::table3(),
    };
    let namespace = a.namespace.as_ref().map_or_else(|| format!("hil-{}", std::process::id()), ToString::to_string);
    let dir = match &a.out {
        Some(d) => d.clone(),
        None => launch::fresh_run_dir(std::path::Path::new("runs"), "")?,
    };
    let plant = plant_args(a, &namespace)?;
    // What the plant would refuse is refused here, by the same check, before anything starts.
    plant.config(&params)?;
    let mode = mode(a, &params)?;
    let controller = match &a.controller_cmd {
        Some(cmd) => ControllerSpec::Command(cmd.clone()),
        None => ControllerSpec::Ours { mode: ModeArgs::from_mode(&mode), cpu: a.placement.controller_cpu },
    };
    let spec = RunSpec { dir: dir.clone(), plant, controller, viz: viz_args(a, &dir)?, relay: relay_link(a)? };
    let scenario = a.faults.scenario().map_err(bad_input)?;
    let mut summary = session::run(&spec)?;
    if a.lockstep && a.controller_cmd.is_none() {
        summary.lockstep_identical = same_as_in_process(a, &params, mode, scenario.as_ref(), &summary)?;
    }
    session::print(&summary);
    let path = dir.join("summary.json");
    bridge::files::write_json(&path, &summary)?;
    if let Some(p) = &a.json {
        bridge::files::write_json(p, &summary)?;
    }
    println!("  summary: {}", path.display());
    if !summary.accounting.accounted {
        bail!("the run does not account for every sample; see {}", path.display());
    }
    if summary.lockstep_identical == Some(false) {
        bail!("the lock-step run is not bit-identical to the same code in one process; see {}", path.display());
    }
    Ok(())
}

/// `plant run`'s flags for this run.
fn plant_args(a: &RunArgs, namespace: &str) -> Result<plant::cli::RunArgs> {
    let mut p = plant::cli::RunArgs::defaults()?;
    p.loop_args.namespace = bridge::Namespace::new(namespace)?;
    (p.rate_hz, p.duration_s, p.loop_args.wait, p.loop_args.cpu) =
        (a.rate_hz, a.duration_s, a.wait, a.placement.plant_cpu);
    (p.freq_hz, p.amplitude_mm, p.settle_s, p.lockstep) = (a.freq_hz, a.amplitude_mm, a.settle_s, a.lockstep);
    (p.config, p.faults) = (a.config.clone(), a.faults.clone());
    Ok(p)
}

/// Whether the lock-step run's channels are those of the same plant and controller code in one
/// process, with the same faults (input stalls and the safe state they lead to included).
fn same_as_in_process(
    a: &RunArgs,
    params: &plant::Params,
    mode: Mode,
    scenario: Option<&(plant::faults::Scenario, String)>,
    summary: &session::RunSummary,
) -> Result<Option<bool>> {
    let faults = match scenario {
        Some((s, origin)) => Some(plant::faults::Faults::new(s, origin, params, a.rate_hz)?),
        None => None,
    };
    let loop_spec = reference::LoopSpec {
        excitation: plant::Excitation::Sine { amplitude_m: a.amplitude_mm * 1e-3, freq_hz: a.freq_hz },
        mode,
        rate_hz: a.rate_hz,
        ticks: summary.cycles,
        safe_torque: plant::realtime::SafeTorque::HoldMean,
        faults,
    };
    let (digest, _) = reference::lockstep_digest(params, loop_spec);
    Ok(Some(format!("{:016x}", digest.0) == summary.plant.channels_digest))
}

/// The controller's mode: sine's torque is the paper's procedure, searched in process, unless
/// both its amplitude and phase are given.
fn mode(a: &RunArgs, params: &plant::Params) -> Result<Mode> {
    let c = &a.controller;
    let mut mode = c.mode(ModeName::Adaptive, a.freq_hz).map_err(bad_input)?;
    if let Mode::Sine { amplitude_nm, phase_deg, .. } = &mut mode {
        match (c.torque_amplitude_nm, c.torque_phase_deg) {
            (Some(_), Some(_)) => {}
            (None, None) => {
                let spec = plant::sim::SimSpec {
                    freq_hz: a.freq_hz,
                    amplitude_m: a.amplitude_mm * 1e-3,
                    mean_torque_nm: c.mean_torque_nm,
                    rate_hz: a.rate_hz,
                    ..plant::sim::SimSpec::paper(a.freq_hz)
                };
                spec.validate().map_err(bad_input)?;
                let found = plant::sim::search_cancelling_torque(params, &spec, 1e-4);
                println!(
                    "torque for minimum force at {} Hz (in-process search, the paper's procedure): {:.4} N·m at {:.2}°",
                    a.freq_hz, found.torque_amplitude_nm, found.torque_phase_deg
                );
                (*amplitude_nm, *phase_deg) = (found.torque_amplitude_nm, found.torque_phase_deg);
            }
            _ => {
                return Err(bad_input(anyhow::anyhow!(
                    "give both --torque-amplitude-nm and --torque-phase-deg, or neither"
                )));
            }
        }
    }
    Ok(mode)
}

/// viz's flags for the chosen sink, or `None` for no viz.
fn viz_args(a: &RunArgs, dir: &std::path::Path) -> Result<Option<LiveArgs>> {
    let mut v = LiveArgs::defaults()?;
    match a.viz {
        VizSink::Save => v.sink.save = Some(dir.join("recording.rrd")),
        VizSink::Spawn => v.sink.spawn = true,
        VizSink::Connect => v.sink.connect = Some(a.viz_url.clone()),
        VizSink::Web => v.sink.serve_web = true,
        VizSink::None => return Ok(None),
    }
    (v.priority, v.cpu, v.full_rate) = (a.placement.viz_priority, a.placement.viz_cpu, a.viz_full_rate);
    Ok(Some(v))
}

/// `--transport zenoh`: the controller's domain of its own and the relays' endpoint.
fn relay_link(a: &RunArgs) -> Result<Option<RelayLink>> {
    Ok(match a.transport {
        LoopTransport::Local => None,
        LoopTransport::Zenoh => Some(RelayLink {
            controller_domain: bridge::service::Domain::new(&format!("remote-{}", std::process::id()))?,
            endpoint: match &a.relay_endpoint {
                Some(e) => e.clone(),
                None => crate::relay::link::free_local_endpoint()?,
            },
        }),
    })
}
