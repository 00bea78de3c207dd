//! Across hosts: relays that must not get in. During an `intruder_relay` round two try to join
//! the listening relay (the plant's) as if they were the controller's: one whose certificate
//! another lab's CA signed, and one with no certificate at all (plain TCP to the TLS port). Each
//! runs in a domain of its own, with nothing to carry, and is stopped after the round's time.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use anyhow::{Result, bail};
use bridge::service::Domain;
use bridge_runtime::relay::certs;
use bridge_runtime::relay::local::RelaySide;
use controller::realtime::OnPlantEnd;

use super::round::{Exited, Expect, Plan};
use crate::cmd::{self, relay::RelayArgs, relay::RelayRole};
use crate::launch::{self, Proc};
use crate::session::Launch;

/// The intruders, by their folder in the round's.
pub const INTRUDERS: [&str; 2] = ["intruder_other_lab", "intruder_no_certificate"];

static DOMAINS: AtomicU64 = AtomicU64::new(0);

/// Starts both intruders against the round's link, lets them try for `away`, stops them; how
/// each ended (its role `<intruder>/relay`, its summary and log in the intruder's folder).
pub fn intrude(plan: &Plan, launch: &Launch, away: Duration) -> Result<Vec<Exited>> {
    let Some(link) = &launch.relay else { bail!("an intruder relay needs a round across hosts") };
    let hil = launch::binary("hil")?;
    let mut running = Vec::new();
    for name in INTRUDERS {
        let dir = plan.dir.join(name);
        std::fs::create_dir_all(&dir)?;
        let (connect, files) = if name == "intruder_other_lab" {
            let lab = dir.join("lab");
            certs::generate(&lab)?;
            (link.endpoint.clone(), Some(certs::files(&lab, RelaySide::Controller)))
        } else {
            (link.endpoint.replacen("tls/", "tcp/", 1), None)
        };
        let args = RelayArgs {
            namespace: launch.namespace().clone(),
            listen: None,
            connect: Some(connect),
            tls_cert: files.as_ref().map(|f| f.cert.clone()),
            tls_key: files.as_ref().map(|f| f.key.clone()),
            tls_ca: files.as_ref().map(|f| f.ca.clone()),
            tls_peer_cn: None,
            insecure: false,
            gen_certs: None,
            role: Some(RelayRole::Controller),
            summary: Some(dir.join("relay.json")),
            on_plant_end: OnPlantEnd::Wait,
            lease_ms: link.lease_ms,
        };
        let domain =
            Domain::new(&format!("intruder-{}-{}", std::process::id(), DOMAINS.fetch_add(1, Ordering::Relaxed)))?;
        let env = [(bridge::env::DOMAIN, domain.as_str().to_string())];
        let p = Proc::spawn_env(name, &hil, &cmd::self_args(cmd::RELAY, &args)?, &env, &dir.join("relay.log"))?;
        running.push((name, p, domain));
    }
    std::thread::sleep(away);
    let mut exits = Vec::new();
    for (name, mut p, domain) in running {
        p.terminate();
        let status = p.wait_timeout(Duration::from_secs(10))?;
        if status.is_none() {
            p.stop(Duration::from_secs(2)).ok();
        }
        // What the intruder's domain holds, once it is gone.
        let _ = bridge_runtime::machine::remove_domain(&domain);
        let log = plan.dir.join(name).join("relay.log");
        exits.push(Exited { role: format!("{name}/relay"), status, expect: Expect::Clean, log });
    }
    Ok(exits)
}
