//! `hil run`: one run of the loop's processes, its summary printed and written.

use anyhow::{Result, bail};
use bridge::cli::bad_input;
use controller::Mode;
use controller::cli::ModeName;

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
    let half_stroke_mm = params.cylinder.stroke_m * 0.5e3;
    if a.amplitude_mm > half_stroke_mm {
        let m = format!("--amplitude-mm {} is beyond the cylinder's stroke (±{half_stroke_mm} mm)", a.amplitude_mm);
        return Err(bad_input(anyhow::anyhow!(m)));
    }
    let namespace = a.namespace.as_ref().map_or_else(|| format!("hil-{}", std::process::id()), ToString::to_string);
    let dir = match &a.out {
        Some(d) => d.clone(),
        None => launch::fresh_run_dir(std::path::Path::new("runs"), "")?,
    };
    let mode = mode(a, &params)?;
    let controller = match &a.controller_cmd {
        Some(cmd) => ControllerSpec::Command(cmd.clone()),
        None => {
            let mut args = session::controller_args(&mode);
            if let Some(cpu) = a.placement.controller_cpu {
                args.extend(["--cpu".into(), cpu.to_string()]);
            }
            ControllerSpec::Ours(args)
        }
    };
    let mut plant_args = vec!["--settle-s".to_string(), a.settle_s.to_string()];
    if a.lockstep {
        plant_args.push("--lockstep".into());
    }
    if let Some(cpu) = a.placement.plant_cpu {
        plant_args.extend(["--cpu".into(), cpu.to_string()]);
    }
    if let Some(c) = &a.config {
        plant_args.extend(["--config".into(), c.display().to_string()]);
    }
    let scenario = a.faults.scenario().map_err(bad_input)?;
    if let Some((s, origin)) = &scenario {
        plant::faults::Faults::new(s, origin, &params, a.rate_hz).map_err(bad_input)?;
    }
    plant_args.extend(a.faults.to_args());
    let spec = RunSpec {
        namespace,
        dir: dir.clone(),
        rate_hz: a.rate_hz,
        duration_s: a.duration_s,
        wait: a.wait,
        freq_hz: a.freq_hz,
        amplitude_mm: a.amplitude_mm,
        controller,
        plant_args,
        viz_args: viz_args(a, &dir),
        relay: relay_link(a)?,
    };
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

/// viz's arguments for the chosen sink, or `None` for no viz.
fn viz_args(a: &RunArgs, dir: &std::path::Path) -> Option<Vec<String>> {
    let mut v = match a.viz {
        VizSink::Save => vec!["--save".to_string(), dir.join("recording.rrd").display().to_string()],
        VizSink::Spawn => vec!["--spawn".to_string()],
        VizSink::Connect => vec!["--connect".to_string(), a.viz_url.clone()],
        VizSink::Web => vec!["--serve-web".to_string()],
        VizSink::None => return None,
    };
    v.extend(["--priority".to_string(), a.placement.viz_priority.name().to_string()]);
    if let Some(cpu) = a.placement.viz_cpu {
        v.extend(["--cpu".to_string(), cpu.to_string()]);
    }
    if a.viz_full_rate {
        v.push("--full-rate".into());
    }
    Some(v)
}

/// `--transport zenoh`: the controller's domain of its own and the relays' endpoint.
fn relay_link(a: &RunArgs) -> Result<Option<RelayLink>> {
    Ok(match a.transport {
        LoopTransport::Local => None,
        LoopTransport::Zenoh => Some(RelayLink {
            controller_domain: format!("remote-{}", std::process::id()),
            endpoint: match &a.relay_endpoint {
                Some(e) => e.clone(),
                None => crate::relay::link::free_local_endpoint()?,
            },
        }),
    })
}
