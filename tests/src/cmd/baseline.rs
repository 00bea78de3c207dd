//! `hil pong` and `hil burn`, hidden: the ponger of a stress baseline and a CPU burner, the
//! processes `hil stress` starts as hil's own subcommands.

use anyhow::Result;
use bridge::Namespace;
use bridge::sample::{Command, SensorSample};
use bridge_runtime::cli::{namespace, non_negative};

use crate::stress::baseline::iceoryx2::Iceoryx2Side;
use crate::stress::baseline::raw::RawSide;
use crate::stress::baseline::{self, Transport};

/// `hil pong`: the ponger of a stress baseline.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct PongArgs {
    /// The baseline's transport.
    #[arg(long, value_enum)]
    pub transport: Transport,
    /// Namespace of the baseline.
    #[arg(long, value_parser = namespace)]
    pub namespace: Namespace,
    /// Pin the ponger to this CPU.
    #[arg(long)]
    pub cpu: Option<usize>,
}

/// `hil burn`: one CPU busy for a while.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct BurnArgs {
    /// How long, s.
    #[arg(long, value_parser = non_negative)]
    pub seconds: f64,
}

/// The longest a burner burns, s.
const MAX_BURN_S: f64 = 3600.0;

/// The ponger of a stress baseline, started by `hil stress`.
pub fn pong(a: &PongArgs) -> Result<()> {
    let (transport, ns) = (a.transport, &a.namespace);
    for note in bridge_runtime::rt::apply(&bridge_runtime::rt::RtOptions { cpu: a.cpu, ..Default::default() }) {
        println!("pong: {note}");
    }
    let timeout = 30_000_000_000;
    match transport {
        Transport::Raw => baseline::pong(&mut RawSide::open(ns, false, timeout)?, timeout)?,
        Transport::Iceoryx2 => {
            baseline::pong(&mut Iceoryx2Side::<Command, SensorSample>::open(ns, "pong", "pong", "ping")?, timeout)?
        }
    };
    Ok(())
}

/// Burns one CPU for `--seconds` (at most an hour).
pub fn burn(a: &BurnArgs) -> Result<()> {
    baseline::burn(a.seconds.min(MAX_BURN_S));
    Ok(())
}
