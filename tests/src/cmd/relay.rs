//! `hil relay`: its flags turned into a spec, the relay run until it is stopped.

use anyhow::{Result, anyhow};
use bridge::relay::link::Endpoint;
use bridge::relay::local::RelaySide;
use bridge::relay::{self, RelaySpec};

use crate::cli::{RelayArgs, RelayRole};

/// Runs it; a relay that failed says why (after writing its summary).
pub fn main(a: &RelayArgs) -> Result<()> {
    bridge::signal::install_termination_handler();
    let endpoint = match (&a.listen, &a.connect) {
        (Some(e), _) => Endpoint::Listen(e.clone()),
        (None, Some(e)) => Endpoint::Connect(e.clone()),
        (None, None) => return Err(bridge::cli::bad_input(anyhow!("give --listen or --connect"))),
    };
    let spec = RelaySpec {
        namespace: a.namespace.clone(),
        side: a.role.map(|r| match r {
            RelayRole::Plant => RelaySide::Plant,
            RelayRole::Controller => RelaySide::Controller,
        }),
        endpoint,
        summary: a.summary.clone(),
        exit_on_end: a.on_plant_end == controller::realtime::OnPlantEnd::Exit,
    };
    let summary = relay::run(&spec)?;
    match summary.error {
        Some(e) => Err(anyhow!(e)),
        None => Ok(()),
    }
}
