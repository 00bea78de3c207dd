//! [`RunSpec`] is the run: one typed value that `hil run`'s flags parse into, that `hil run
//! --print-spec` prints as TOML and `hil run --spec F.toml` reads back (the flags given beside
//! it override its keys), and that `summary.json` carries. It is checked once, where it is
//! turned into the processes' own typed arguments ([`RunSpec::prepare`]).

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use bridge::Namespace;
use bridge_runtime::cli::viz::LiveArgs;
use bridge_runtime::cli::{bad_input, duration_s, namespace, tick_rate_hz, time_s};
use bridge_runtime::rt::ObserverPriority;
use clap::ValueEnum;
use controller::Mode;
use controller::cli::{ModeArgs, ModeName};
use plant::cli::ExcitationArgs;
use serde::{Deserialize, Serialize};

use crate::session::{ControllerSpec, Launch, RelayLink};

/// How long a plant waits at its end for the viz hil started to take the end of the run, s.
const VIZ_LINGER_S: f64 = 10.0;

mod checked;
mod file;
pub mod pins;
mod under_test;
pub mod wait;

pub use checked::CheckedSpec;
pub use file::{MAX_SPEC_BYTES, over, resolve};
pub use under_test::UnderTest;
pub use wait::{Wait, WaitChoice};

/// What carries a run's loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum LoopTransport {
    /// One iceoryx2 domain: shared memory.
    Local,
    /// Two domains joined by two relays over Zenoh.
    Zenoh,
}

/// Where viz sends what it sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum VizSink {
    /// recording.rrd in the run folder.
    Save,
    /// A local rerun viewer.
    Spawn,
    /// A running viewer at --viz-url.
    Connect,
    /// The web viewer on localhost:9090.
    Web,
    /// No viz.
    None,
}

/// One run: everything `hil run`'s flags say, as one serde value (`[controller]`,
/// `[placement]` and `[injected_faults]` are its sections in TOML).
///
/// Its top-level keys are checked against the spec's own by [`over`] (which names the unknown
/// one), not by serde: serde cannot deny unknown keys beside a flattened part that flattens
/// another (`under_test`'s FMU options), and its own sections deny theirs.
#[derive(Debug, Clone, PartialEq, clap::Args, Serialize, Deserialize, schemars::JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct RunSpec {
    /// Plant run time, s.
    #[arg(long, default_value_t = 3.0, value_parser = duration_s)]
    pub duration_s: f64,
    /// Tick rate, Hz (1000 to 100000).
    #[arg(long, default_value_t = 10_000.0, value_parser = tick_rate_hz)]
    pub rate_hz: f64,
    /// Wait mode of both processes: auto spins where each process of the run has a CPU of its
    /// own and blocks otherwise, but spins above 5 kHz where only viz has none (printed, and
    /// summary.json's `wait_choice`).
    #[arg(long, value_enum, default_value_t = Wait::Auto)]
    pub wait: Wait,
    /// Run folder (default runs/<UTC time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the summary JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Namespace of the run's services (default: hil-<pid>, unique to this run).
    #[arg(long, value_parser = namespace)]
    pub namespace: Option<Namespace>,
    /// The controller's mode and numbers (`--mode` default: adaptive; sine's amplitude and phase
    /// default to the paper's procedure, searched in process).
    #[command(flatten)]
    pub controller: ModeArgs,
    /// The excitation: `plant run`'s flags (`--freq-hz`, `--amplitude-mm`, `--step-to-hz`,
    /// `--step-at-s`, `--timeline`), its keys at the spec's top level.
    #[command(flatten)]
    #[serde(flatten)]
    pub excitation: ExcitationArgs,
    /// Lock-step: the plant waits for every command and runs as fast as both processes go; the
    /// result is checked bit for bit against the same code in one process.
    #[arg(long)]
    pub lockstep: bool,
    /// What carries the loop: local (one iceoryx2 domain), or zenoh (the controller in a domain
    /// of its own, as on another host, joined to the plant's by two `hil relay`s over mutual TLS).
    #[arg(long, value_enum, default_value_t = LoopTransport::Local)]
    pub transport: LoopTransport,
    /// With `--transport zenoh`: the endpoint the relays meet at (default: a free port on
    /// 127.0.0.1 over `tls/`: mutual TLS with the run's throw-away certificates; plain `tcp/`
    /// is taken on a loopback address only).
    #[arg(long, value_parser = relay_endpoint)]
    pub relay_endpoint: Option<String>,
    /// Settling time before the net force is measured, s.
    #[arg(long, default_value_t = 1.0, value_parser = time_s)]
    pub settle_s: f64,
    /// Also write the plant's tick log (ticks.u32: each tick's round trip) into the run folder.
    #[arg(long)]
    pub tick_log: bool,
    /// Record every sample, command and loop event at the loop's full rate into this MCAP file
    /// (`plant run --record`), the spec attached.
    #[arg(long, value_name = "FILE.mcap")]
    #[serde(default)]
    pub record: Option<PathBuf>,
    /// Torque the plant holds when the controller is absent or silent, N·m (default: the mean of
    /// the recent commands).
    #[arg(long, allow_negative_numbers = true, value_parser = bridge_runtime::cli::finite)]
    pub safe_torque_nm: Option<f64>,
    /// A TOML parameter file for the plant.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Watch or record with viz as a third process: save (recording.rrd in the run folder),
    /// spawn, connect (--viz-url), web, or none.
    #[arg(long, value_enum, default_value_t = VizSink::Save)]
    pub viz: VizSink,
    /// --viz connect: the viewer's gRPC URL.
    #[arg(long, default_value = bridge_runtime::cli::viz::DEFAULT_URL)]
    pub viz_url: String,
    /// Record every sample instead of the decimated view.
    #[arg(long)]
    pub viz_full_rate: bool,
    /// Where the processes run.
    #[command(flatten)]
    pub placement: Placement,
    /// The controller under test where it is not ours: `--controller-cmd` or `--controller-fmu`
    /// (keys `controller_cmd`, `controller_fmu`, `fmu_map`, `fmu_param`).
    #[command(flatten)]
    #[serde(flatten)]
    pub under_test: UnderTest,
    /// Faults the plant injects: a scenario file and the common cases as flags (the section
    /// `[injected_faults]`).
    #[command(flatten)]
    #[serde(rename = "injected_faults")]
    pub faults: plant::cli::FaultArgs,
}

/// Where the loop's processes and viz run, for `hil run` and `hil stress`.
#[derive(Debug, Clone, PartialEq, clap::Args, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// viz's CPU priority: normal (it works in the loop's gap between ticks), nice, or idle
    /// (SCHED_IDLE: starved where the loop keeps every core busy; it loses samples, counted).
    #[arg(long, value_enum, default_value_t = ObserverPriority::Normal)]
    pub viz_priority: ObserverPriority,
    /// Pin the plant to this CPU.
    #[arg(long)]
    pub plant_cpu: Option<usize>,
    /// Pin the controller to this CPU.
    #[arg(long)]
    pub controller_cpu: Option<usize>,
    /// Pin viz to this CPU.
    #[arg(long)]
    pub viz_cpu: Option<usize>,
    /// Lock-step: leave the plant and the controller unpinned (by default, with neither
    /// `--plant-cpu` nor `--controller-cpu`, they are pinned to two CPUs of distinct cores
    /// where the machine has them; the summary's `plant_cpu` and `controller_cpu` say which).
    #[arg(long)]
    #[serde(default)]
    pub no_pin: bool,
}

/// Relayed runs prepared by this process, for their controllers' domains.
static RELAYED_RUNS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

/// A spec made ready to run: the processes' arguments, and what the lock-step check needs.
pub struct Prepared {
    /// The processes of the run.
    pub launch: Launch,
    /// The plant's parameters.
    pub params: plant::Params,
    /// Our controller's mode (resolved: sine's searched torque filled in).
    pub mode: Mode,
}

impl RunSpec {
    /// `hil run`'s defaults, as an empty command line gives them.
    pub fn defaults() -> Result<Self> {
        Ok(bridge_runtime::cli::defaults()?)
    }

    /// A spec of `hil run`'s defaults in `namespace` and `dir`, driving `controller`, with no viz:
    /// what an experiment or a sweep sets its numbers on.
    pub fn for_sweep(namespace: &str, dir: PathBuf, controller: &ControllerSpec) -> Result<Self> {
        let mut s = Self::defaults()?;
        (s.namespace, s.out, s.viz) = (Some(Namespace::new(namespace)?), Some(dir), VizSink::None);
        match controller {
            ControllerSpec::Ours { mode, cpu } => (s.controller, s.placement.controller_cpu) = (mode.clone(), *cpu),
            ControllerSpec::Command(cmd) => s.under_test = UnderTest::command(cmd),
            ControllerSpec::Fmu { fmu, options, cpu } => {
                s.under_test =
                    UnderTest { controller_fmu: Some(fmu.clone()), fmu: options.clone(), ..UnderTest::default() };
                s.placement.controller_cpu = *cpu;
            }
        }
        Ok(s)
    }

    /// The spec through the flags' own parser ([`CheckedSpec::check`]).
    pub fn checked(&self) -> Result<CheckedSpec> {
        CheckedSpec::check(self)
    }

    /// Checks the spec and turns it into the processes' arguments ([`CheckedSpec::prepare`]).
    pub fn prepare(&self) -> Result<Prepared> {
        self.checked()?.prepare()
    }

    fn prepare_checked(&self) -> Result<Prepared> {
        let params = match &self.config {
            Some(p) => plant::Params::load(p).map_err(bad_input)?,
            None => plant::Params::table3(),
        };
        let namespace =
            self.namespace.as_ref().map_or_else(|| format!("hil-{}", std::process::id()), ToString::to_string);
        let dir = match &self.out {
            Some(d) => d.clone(),
            None => crate::launch::fresh_run_dir(Path::new("runs"), "")?,
        };
        let refused = |e: anyhow::Error| {
            // A spec refused leaves no empty run folder behind (one with files stays), nor an
            // empty runs/ it made.
            let _ = std::fs::remove_dir(&dir);
            if self.out.is_none() {
                let _ = std::fs::remove_dir("runs");
            }
            e
        };
        let (wait, wait_choice) = self.wait_mode();
        let mut plant = self.plant_args(&namespace, &dir, wait).map_err(refused)?;
        plant.config(&params).map_err(refused)?;
        let mode = self.mode(&params).map_err(refused)?;
        let ours = ControllerSpec::Ours { mode: ModeArgs::from_mode(&mode), cpu: self.loop_cpus().1 };
        let controller = self.under_test.or(ours).map_err(refused)?;
        let (viz, relay) = (self.viz_args(&dir).map_err(refused)?, self.relay_link().map_err(refused)?);
        if viz.is_some() {
            // viz leaves once it has taken the end-of-run marker: the plant waits for that.
            plant.end_linger_s = VIZ_LINGER_S;
        }
        let launch = Launch { viz, relay, dir, plant, controller, wait_choice };
        Ok(Prepared { launch, params, mode })
    }

    /// The plant's and the controller's CPUs: as placed, or in lock-step with neither placed
    /// (and no `--no-pin`), two CPUs of distinct cores ([`pins::distinct_cores`]).
    pub fn loop_cpus(&self) -> (Option<usize>, Option<usize>) {
        let p = &self.placement;
        if self.lockstep
            && !p.no_pin
            && p.plant_cpu.is_none()
            && p.controller_cpu.is_none()
            && let Some([plant, controller]) = pins::distinct_cores(&bridge_runtime::rt::allowed_cpus())
        {
            return (Some(plant), Some(controller));
        }
        (p.plant_cpu, p.controller_cpu)
    }

    /// Both processes' wait mode, and `auto`'s choice where it was asked for.
    fn wait_mode(&self) -> (bridge::pacing::WaitMode, Option<WaitChoice>) {
        if let Some(m) = self.wait.mode() {
            return (m, None);
        }
        let (p, (plant_cpu, controller_cpu)) = (&self.placement, self.loop_cpus());
        use wait::{Need, Role};
        let mut needs = vec![
            Need { name: "plant", role: Role::Loop, cpu: plant_cpu },
            Need { name: "controller", role: Role::Loop, cpu: controller_cpu },
        ];
        if self.viz != VizSink::None {
            needs.push(Need { name: "viz", role: Role::Viz, cpu: p.viz_cpu });
        }
        if self.transport == LoopTransport::Zenoh {
            needs.extend(["plant's relay", "controller's relay"].map(|name| Need {
                name,
                role: Role::Relay,
                cpu: None,
            }));
        }
        let choice = wait::choose(&bridge_runtime::rt::allowed_cpus(), &needs, self.rate_hz);
        (choice.chosen, Some(choice))
    }

    /// `plant run`'s flags for this run, its files in `dir`, both processes waiting in `wait`.
    fn plant_args(&self, namespace: &str, dir: &Path, wait: bridge::pacing::WaitMode) -> Result<plant::cli::RunArgs> {
        let mut p = plant::cli::RunArgs::defaults()?;
        p.out = Some(dir.to_path_buf());
        p.loop_args.namespace = Namespace::new(namespace)?;
        (p.rate_hz, p.duration_s, p.loop_args.wait, p.loop_args.cpu) =
            (self.rate_hz, self.duration_s, wait, self.loop_cpus().0);
        (p.excitation, p.settle_s, p.lockstep) = (self.excitation.clone(), self.settle_s, self.lockstep);
        (p.config, p.faults, p.safe_torque_nm) = (self.config.clone(), self.faults.clone(), self.safe_torque_nm);
        p.tick_log = self.tick_log;
        if let Some(record) = &self.record {
            // The recording explains itself: the spec that ran rides along.
            let spec = dir.join("spec.toml");
            bridge_runtime::files::write_atomic(&spec, self.to_toml()?.as_bytes())?;
            (p.record, p.record_attach) = (Some(record.clone()), vec![spec]);
        }
        Ok(p)
    }

    /// The controller's mode: sine's torque is the paper's procedure, searched in process, unless
    /// both its amplitude and phase are given.
    fn mode(&self, params: &plant::Params) -> Result<Mode> {
        let c = &self.controller;
        let mut mode = c.mode(ModeName::Adaptive, self.excitation.freq_hz).map_err(bad_input)?;
        if let Mode::Sine { amplitude_nm, phase_deg, .. } = &mut mode {
            match (c.torque_amplitude_nm, c.torque_phase_deg) {
                (Some(_), Some(_)) => {}
                (None, None) => {
                    let spec = plant::sim::SimSpec {
                        freq_hz: self.excitation.freq_hz,
                        amplitude_m: self.excitation.amplitude_mm * 1e-3,
                        mean_torque_nm: c.mean_torque_nm,
                        rate_hz: self.rate_hz,
                        ..plant::sim::SimSpec::paper(self.excitation.freq_hz)
                    };
                    plant::cli::below_nyquist(spec.freq_hz, spec.rate_hz)?;
                    let found = plant::sim::search_cancelling_torque(params, &spec, 1e-4);
                    println!(
                        "torque for minimum force at {} Hz (in-process search, the paper's procedure): {:.4} N·m at {:.2}°",
                        self.excitation.freq_hz, found.torque_amplitude_nm, found.torque_phase_deg
                    );
                    (*amplitude_nm, *phase_deg) = (found.torque_amplitude_nm, found.torque_phase_deg);
                }
                _ => bail!(bad_input(anyhow::anyhow!(
                    "give both --torque-amplitude-nm and --torque-phase-deg, or neither"
                ))),
            }
        }
        Ok(mode)
    }

    /// viz's flags for the chosen sink, or `None` for no viz.
    fn viz_args(&self, dir: &Path) -> Result<Option<LiveArgs>> {
        let mut v = LiveArgs::defaults()?;
        match self.viz {
            VizSink::Save => v.sink.save = Some(dir.join("recording.rrd")),
            VizSink::Spawn => v.sink.spawn = true,
            VizSink::Connect => v.sink.connect = Some(self.viz_url.clone()),
            VizSink::Web => v.sink.serve_web = true,
            VizSink::None => return Ok(None),
        }
        (v.priority, v.cpu, v.full_rate) = (self.placement.viz_priority, self.placement.viz_cpu, self.viz_full_rate);
        Ok(Some(v))
    }

    /// `--transport zenoh`: the controller's domain of its own and the relays' endpoint.
    fn relay_link(&self) -> Result<Option<RelayLink>> {
        Ok(match self.transport {
            LoopTransport::Local => None,
            LoopTransport::Zenoh => Some(RelayLink {
                // A domain of its own for each relayed run of this process (a sweep runs many).
                controller_domain: bridge::service::Domain::new(&format!(
                    "remote-{}-{}",
                    std::process::id(),
                    RELAYED_RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
                ))?,
                endpoint: match &self.relay_endpoint {
                    Some(e) => e.clone(),
                    None => bridge_runtime::relay::link::free_local_endpoint("tls")?,
                },
                lease_ms: bridge_runtime::relay::DEFAULT_LEASE_MS,
                controller_netns: None,
            }),
        })
    }

    /// The spec as TOML.
    pub fn to_toml(&self) -> Result<String> {
        Ok(toml::to_string(self)?)
    }
}

/// A run's relay endpoint: `tls/` anywhere, `tcp/` (plain) on a loopback address only.
fn relay_endpoint(s: &str) -> Result<String, String> {
    let e = bridge_runtime::relay::link::endpoint(s)?;
    if e.starts_with("tls/") || (e.starts_with("tcp/") && bridge_runtime::relay::security::is_loopback(&e)) {
        Ok(e)
    } else {
        Err("a run's relays meet at tls/HOST:PORT, or tcp/ on a loopback address (plain)".into())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    /// A spec an experiment builds in code is checked as the flags are: a value out of its
    /// flag's range is refused naming the flag, a spec in range comes back unchanged.
    #[test]
    fn a_spec_built_in_code_is_checked_as_the_flags_are() {
        let ours = ControllerSpec::ours(&Mode::Passive { torque_nm: 0.0 });
        let mut s = RunSpec::for_sweep("exp-1", "runs/x".into(), &ours).unwrap();
        (s.excitation.freq_hz, s.excitation.step_to_hz, s.excitation.step_at_s) = (17.5, Some(18.0), Some(2.0));
        s.lockstep = true;
        assert_eq!(*s.checked().unwrap(), s);
        for (bad, flag) in [
            (RunSpec { rate_hz: 999.0, ..s.clone() }, "--rate-hz"),
            (RunSpec { duration_s: 1e20, ..s.clone() }, "--duration-s"),
            (
                RunSpec { excitation: ExcitationArgs { step_at_s: None, ..s.excitation.clone() }, ..s.clone() },
                "--step-at-s",
            ),
            (
                RunSpec { excitation: ExcitationArgs { amplitude_mm: 0.0, ..s.excitation.clone() }, ..s.clone() },
                "--amplitude-mm",
            ),
        ] {
            let e = format!("{:#}", bad.checked().unwrap_err());
            assert!(e.contains(flag), "{e}");
        }
    }
}
