//! `hil relay`: its flags turned into a spec, the relay run until it is stopped; or a lab's
//! certificates made (`--gen-certs`).

use anyhow::{Result, anyhow};
use bridge_runtime::cli::bad_input;
use bridge_runtime::relay::link::Endpoint;
use bridge_runtime::relay::local::RelaySide;
use bridge_runtime::relay::security::{Security, TlsFiles};
use bridge_runtime::relay::{self, RelaySpec, certs};

use crate::cli::{RelayArgs, RelayRole};

/// Runs it; a relay that failed says why (after writing its summary).
pub fn main(a: &RelayArgs) -> Result<()> {
    if let Some(dir) = &a.gen_certs {
        for path in certs::generate(dir).map_err(bad_input)? {
            println!("relay: wrote {}", path.display());
        }
        println!(
            "relay: the private keys (*.key) in {} are readable by you only; the folder's .gitignore keeps it all out of git",
            dir.display()
        );
        return Ok(());
    }
    bridge::signal::install_termination_handler();
    let spec = spec(a).map_err(bad_input)?;
    let summary = relay::run(&spec)?;
    match summary.error {
        Some(e) => Err(anyhow!(e)),
        None => Ok(()),
    }
}

/// The relay the flags describe, its security checked.
fn spec(a: &RelayArgs) -> Result<RelaySpec> {
    let endpoint = match (&a.listen, &a.connect) {
        (Some(e), _) => Endpoint::Listen(e.clone()),
        (None, Some(e)) => Endpoint::Connect(e.clone()),
        (None, None) => return Err(anyhow!("give --listen or --connect")),
    };
    let files = match (&a.tls_cert, &a.tls_key, &a.tls_ca) {
        (Some(cert), Some(key), Some(ca)) => Some(TlsFiles { cert: cert.clone(), key: key.clone(), ca: ca.clone() }),
        _ => None,
    };
    let security = Security::choose(&endpoint, files, a.tls_peer_cn.clone(), a.insecure)?;
    Ok(RelaySpec {
        namespace: a.namespace.clone(),
        side: a.role.map(|r| match r {
            RelayRole::Plant => RelaySide::Plant,
            RelayRole::Controller => RelaySide::Controller,
        }),
        endpoint,
        security,
        summary: a.summary.clone(),
        exit_on_end: a.on_plant_end == controller::realtime::OnPlantEnd::Exit,
    })
}
