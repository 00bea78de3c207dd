//! `hil relay`: its flags turned into a spec, the relay run until it is stopped; or a lab's
//! certificates made (`--gen-certs`).

use std::path::PathBuf;

use anyhow::{Result, anyhow};
use bridge::Namespace;
use bridge_runtime::cli::{bad_input, namespace};
use bridge_runtime::relay::link::Endpoint;
use bridge_runtime::relay::local::RelaySide;
use bridge_runtime::relay::security::{Security, TlsFiles};
use bridge_runtime::relay::{self, RelaySpec, certs};
use clap::ValueEnum;

/// `hil relay`.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct RelayArgs {
    /// Namespace of the loop.
    #[arg(long, env = bridge::env::NAMESPACE, default_value = bridge::service::DEFAULT_NAMESPACE, value_parser = namespace)]
    pub namespace: Namespace,
    /// Listen here for the other relay, in Zenoh's form: `tls/0.0.0.0:7447` (with the `--tls-*`
    /// files), or `tcp/127.0.0.1:7447` (plain, loopback only unless `--insecure`).
    #[arg(long, value_parser = bridge_runtime::relay::link::endpoint, required_unless_present_any = ["connect", "gen_certs"], conflicts_with = "connect")]
    pub listen: Option<String>,
    /// Connect here to the other relay (`tls/HOST:7447`); retried until it answers.
    #[arg(long, value_parser = bridge_runtime::relay::link::endpoint)]
    pub connect: Option<String>,
    /// This relay's certificate (PEM), signed by the lab's CA: TLS with mutual authentication.
    #[arg(long, requires_all = ["tls_key", "tls_ca"])]
    pub tls_cert: Option<PathBuf>,
    /// This relay's private key (PEM).
    #[arg(long, requires_all = ["tls_cert", "tls_ca"])]
    pub tls_key: Option<PathBuf>,
    /// The lab's CA certificate (PEM): the other relay must present a certificate it signed.
    #[arg(long, requires_all = ["tls_cert", "tls_key"])]
    pub tls_ca: Option<PathBuf>,
    /// Accept only the other relay whose certificate has this name (common name), e.g.
    /// `hil-relay-controller` (default: any the lab's CA signed).
    #[arg(long, requires = "tls_ca", value_parser = certificate_name)]
    pub tls_peer_cn: Option<String>,
    /// Carry the loop over plain TCP off the loopback: nobody is authenticated, anyone who
    /// reaches the port can read the samples and send commands.
    #[arg(long, conflicts_with_all = ["tls_cert", "tls_key", "tls_ca"])]
    pub insecure: bool,
    /// Make a lab's CA and both sides' certificates in this folder, and exit.
    #[arg(long, conflicts_with_all = ["listen", "connect"])]
    pub gen_certs: Option<PathBuf>,
    /// The side this relay serves (default: that of the first plant or controller found in the
    /// domain).
    #[arg(long, value_enum)]
    pub role: Option<RelayRole>,
    /// Write the relay's summary as JSON here.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// What to do when the plant ends its run: exit (after the run's last messages) or wait for
    /// the next run.
    #[arg(long, value_enum, default_value_t = controller::realtime::OnPlantEnd::Wait)]
    pub on_plant_end: controller::realtime::OnPlantEnd,
    /// The link's lease, ms (100 to 600000): a link silent this long is declared dead, both
    /// relays close the session and the connecting one connects again. Both relays should have
    /// the same.
    #[arg(long, default_value_t = relay::DEFAULT_LEASE_MS, value_parser = clap::value_parser!(u64).range(100..=600_000))]
    pub lease_ms: u64,
}

/// A certificate's name as a flag gives it: 1 to 64 printable ASCII characters.
pub fn certificate_name(s: &str) -> Result<String, String> {
    if (1..=64).contains(&s.len()) && s.bytes().all(|b| b.is_ascii_graphic() || b == b' ') {
        Ok(s.to_string())
    } else {
        Err("a certificate name is 1 to 64 printable ASCII characters".into())
    }
}

/// The side a relay serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RelayRole {
    /// The plant's domain.
    Plant,
    /// The controller's domain.
    Controller,
}

impl RelayRole {
    /// The stem of a run's files of this side's relay (`relay_plant.json`, `.log`).
    pub fn file_stem(self) -> &'static str {
        match self {
            RelayRole::Plant => "relay_plant",
            RelayRole::Controller => "relay_controller",
        }
    }
}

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
        lease: std::time::Duration::from_millis(a.lease_ms),
    })
}
