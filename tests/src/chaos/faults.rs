//! The faults a chaos round applies, and the two that need code of their own: a hostile command
//! publisher and a stray service with other settings.

use std::time::Duration;

use anyhow::{Context, Result};
use bridge::pacing::WaitMode;
use bridge::sample::{Command, SensorSample, command_flags, sensor_flags};
use bridge::{ControllerEnd, Namespace, clock};
use iceoryx2::prelude::*;

use super::Rng;

/// One fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// `kill -9` of the plant, then a new plant.
    KillPlant,
    /// SIGSTOP of the plant, SIGCONT after a while.
    StopPlant,
    /// SIGTERM of the plant (it ends its run), then a new plant.
    RestartPlant,
    /// `kill -9` of the controller, then a new controller.
    KillController,
    /// SIGSTOP of the controller, SIGCONT after a while.
    StopController,
    /// SIGTERM of the controller, then a new controller.
    RestartController,
    /// `kill -9` of viz.
    KillViz,
    /// SIGSTOP of viz, SIGCONT after a while.
    StopViz,
    /// The controller leaves and a hostile client publishes commands for a while (NaN, inf,
    /// huge values, wrong and repeated numbers, random flags), then a new controller.
    HostileCommands,
    /// A second controller tries to join the running loop.
    SecondController,
    /// Before the round, a stray program makes the command service with room for two
    /// publishers; the controller must refuse it.
    StrayService,
    /// Across hosts: `kill -9` of the plant's relay (the listening one), a new one after a while.
    KillRelayPlantSide,
    /// Across hosts: `kill -9` of the controller's relay (the connecting one), a new one after a
    /// while.
    KillRelayControllerSide,
    /// Across hosts: SIGSTOP of one relay (either side), SIGCONT after a while.
    StopRelay,
    /// Across hosts: a third relay with a certificate of another lab, and one with none, try to
    /// join the listening relay for a while.
    IntruderRelay,
    /// Across hosts: the link between the two sides cut for a while (a veth pair taken down),
    /// shorter or longer than the link's lease.
    LinkCut,
}

impl Fault {
    /// Every fault.
    pub const ALL: [Fault; 11] = [
        Fault::KillPlant,
        Fault::StopPlant,
        Fault::RestartPlant,
        Fault::KillController,
        Fault::StopController,
        Fault::RestartController,
        Fault::KillViz,
        Fault::StopViz,
        Fault::HostileCommands,
        Fault::SecondController,
        Fault::StrayService,
    ];

    /// The faults of a loop across hosts, dealt beside [`Fault::ALL`] with `--transport zenoh`.
    pub const ACROSS_HOSTS: [Fault; 5] = [
        Fault::KillRelayPlantSide,
        Fault::KillRelayControllerSide,
        Fault::StopRelay,
        Fault::LinkCut,
        Fault::IntruderRelay,
    ];

    /// The faults a round may deal: every one of one host, and across hosts those of the relays.
    pub fn deck(across_hosts: bool) -> Vec<Fault> {
        let mut deck = Fault::ALL.to_vec();
        if across_hosts {
            deck.extend(Fault::ACROSS_HOSTS);
        }
        deck
    }

    /// Its name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Fault::KillPlant => "kill9_plant",
            Fault::StopPlant => "sigstop_plant",
            Fault::RestartPlant => "restart_plant",
            Fault::KillController => "kill9_controller",
            Fault::StopController => "sigstop_controller",
            Fault::RestartController => "restart_controller",
            Fault::KillViz => "kill9_viz",
            Fault::StopViz => "sigstop_viz",
            Fault::HostileCommands => "hostile_commands",
            Fault::SecondController => "second_controller",
            Fault::StrayService => "stray_service",
            Fault::KillRelayPlantSide => "kill9_relay_plant_side",
            Fault::KillRelayControllerSide => "kill9_relay_controller_side",
            Fault::StopRelay => "sigstop_relay",
            Fault::IntruderRelay => "intruder_relay",
            Fault::LinkCut => "link_cut",
        }
    }

    /// Whether the plant of the round is replaced by a second one.
    pub fn replaces_plant(self) -> bool {
        matches!(self, Fault::KillPlant | Fault::RestartPlant)
    }

    /// Whether the controller of the round is replaced by a second one.
    pub fn replaces_controller(self) -> bool {
        matches!(self, Fault::KillController | Fault::RestartController | Fault::HostileCommands)
    }

    /// Whether the controller is away from the loop for a while (the plant must hold its safe
    /// torque then).
    pub fn controller_away(self) -> bool {
        self.replaces_controller() || self == Fault::StopController || self.cuts_the_link()
    }

    /// Whether the loop's link across hosts is broken for a while: the plant must hold its safe
    /// torque, then resume on the same controller's next answer (none twice, none out of order).
    pub fn cuts_the_link(self) -> bool {
        matches!(self, Fault::KillRelayPlantSide | Fault::KillRelayControllerSide | Fault::StopRelay | Fault::LinkCut)
    }

    /// The relay a fault kills and replaces.
    pub fn replaces_relay(self) -> Option<crate::cmd::relay::RelayRole> {
        use crate::cmd::relay::RelayRole;
        match self {
            Fault::KillRelayPlantSide => Some(RelayRole::Plant),
            Fault::KillRelayControllerSide => Some(RelayRole::Controller),
            _ => None,
        }
    }
}

/// What the hostile client sent.
#[derive(Debug, Clone, Copy, Default)]
pub struct Hostile {
    /// Commands published.
    pub sent: u64,
}

/// Publishes hostile commands on the namespace's command service for `seconds`: it answers the
/// samples it sees with a NaN, an infinity, a huge torque, an answer to a sample never sent, a
/// repeated or backwards number, random flags or a non-zero `reserved`, and now and then a
/// plausible command (the plant cannot tell that one from a controller's).
pub fn hostile(ns: &Namespace, seconds: f64, rng: &mut Rng) -> Result<Hostile> {
    // Across hosts the plant's relay keeps its stand-in for the controller a moment after the
    // controller left (the last answers may still come): the hostile client takes its place then.
    let give_up = clock::now_ns() + 2_000_000_000;
    let end = loop {
        match ControllerEnd::open(ns, WaitMode::Spin) {
            Ok(end) => break end,
            Err(_) if clock::now_ns() < give_up => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => return Err(e).context("the hostile client opening the services"),
        }
    };
    let until = clock::now_ns() + (seconds * 1e9) as u64;
    let mut out = Hostile::default();
    let mut seq = 0u64;
    while clock::now_ns() < until {
        while let Some(s) = end.receive_sample()? {
            if s.flags & (sensor_flags::HANDSHAKE | sensor_flags::END_OF_RUN) != 0 {
                continue;
            }
            let c = hostile_command(&s, &mut seq, rng);
            end.send(&c)?;
            out.sent += 1;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    Ok(out)
}

fn hostile_command(s: &SensorSample, seq: &mut u64, rng: &mut Rng) -> Command {
    let mut c = Command { answers_seq: s.seq, seq: *seq, torque_demand_nm: 1.0, ..Command::default() };
    match rng.below(9) {
        0 => c.torque_demand_nm = f64::NAN,
        1 => c.torque_demand_nm = f64::NEG_INFINITY,
        2 => c.torque_demand_nm = 1e300,
        3 => c.answers_seq = s.seq.saturating_add(1 + rng.below(1_000_000) as u64),
        4 => return c,                                              // the same number again
        5 => c.seq = seq.saturating_sub(1 + rng.below(100) as u64), // backwards
        6 => c.flags = (rng.next_u64() as u32) | command_flags::HANDSHAKE,
        7 => c.reserved = 1 + rng.below(u32::MAX as usize) as u32,
        _ => c.torque_demand_nm = rng.range(-2.0, 2.0),
    }
    *seq += 1 + rng.below(3) as u64; // and gaps
    c
}

/// A stray program's command service in the namespace, made before the loop's processes with
/// the contract's settings but room for two publishers (what would let a second controller into
/// the loop). Held while it lives.
pub struct Stray {
    _node: Node<ipc::Service>,
    _service: iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, Command, ()>,
}

/// Makes the stray service.
pub fn stray_service(ns: &Namespace) -> Result<Stray> {
    let node = NodeBuilder::new()
        .config(bridge::service::config())
        .name(&NodeName::new(&ns.name("stray")).context("node name")?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .context("creating the stray node")?;
    let service = node
        .service_builder(&ServiceName::new(&ns.name("command")).context("service name")?)
        .publish_subscribe::<Command>()
        .max_publishers(2)
        .max_subscribers(bridge::service::COMMAND_MAX_SUBSCRIBERS)
        .history_size(0)
        .subscriber_max_buffer_size(bridge::service::COMMAND_MAX_BUFFER)
        .enable_safe_overflow(true)
        .create()
        .context("making the stray service")?;
    Ok(Stray { _node: node, _service: service })
}
