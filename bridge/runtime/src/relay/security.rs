//! How a relay secures its link: mutual TLS by default, plain TCP only on a loopback address or
//! with `--insecure`; Zenoh's access control so that the other end may only send what the other
//! side of this namespace's loop sends; Zenoh's own message-size limits.
//!
//! Names on the certificates are not checked against the endpoint's host (the lab's hosts are
//! seldom named in DNS): trust is the lab's own CA, which both ends must be signed by, and, with
//! [`Security::Tls`]'s `peer_cn`, the other end's certificate name is pinned by the access control.

use std::path::{Path, PathBuf};

use base64::Engine as _;

use super::RelayError;
use super::link::Endpoint;
use super::local::{Carried, RelaySide};
use bridge::Namespace;
use bridge::sample::{Command, SensorSample};

/// The largest certificate or key file read, bytes.
pub const MAX_PEM_BYTES: u64 = 64 * 1024;

/// The largest message Zenoh takes on the link (a sample, a declaration, a token), bytes: a
/// larger one is refused by Zenoh before it is reassembled.
pub const MAX_MESSAGE_BYTES: usize = 4096;

/// The lab's certificate files, as PEM.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    /// This relay's certificate.
    pub cert: PathBuf,
    /// Its private key.
    pub key: PathBuf,
    /// The CA both relays' certificates are signed by.
    pub ca: PathBuf,
}

/// The lab's files as read: each capped, checked to be PEM, held in base64 (Zenoh's inline
/// form, so that Zenoh reads no file of its own).
#[derive(Clone, PartialEq, Eq)]
pub struct TlsPem {
    cert: String,
    key: String,
    ca: String,
}

impl std::fmt::Debug for TlsPem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("TlsPem { .. }")
    }
}

impl TlsPem {
    /// Reads the files.
    pub fn load(files: &TlsFiles) -> Result<Self, RelayError> {
        Ok(Self { cert: pem_base64(&files.cert)?, key: pem_base64(&files.key)?, ca: pem_base64(&files.ca)? })
    }
}

/// How the link is secured.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Security {
    /// Mutual TLS: both ends present a certificate the lab's CA signed.
    Tls {
        /// The lab's files, read.
        pem: TlsPem,
        /// The other end's certificate name (common name), when pinned.
        peer_cn: Option<String>,
    },
    /// Plain TCP: nobody is authenticated, nothing is encrypted (a loopback address, or
    /// `--insecure`).
    Plain,
}

/// The endpoint's protocol and host (`tls`, `10.0.0.2` of `tls/10.0.0.2:7447`).
fn protocol_and_host(e: &str) -> (&str, &str) {
    let (protocol, address) = e.split_once('/').unwrap_or(("", e));
    let host = address.rsplit_once(':').map_or(address, |(h, _)| h);
    (protocol, host.trim_start_matches('[').trim_end_matches(']'))
}

/// Whether an endpoint's host is this machine's loopback (`127.0.0.0/8`, `::1`, `localhost`).
pub fn is_loopback(endpoint: &str) -> bool {
    let host = protocol_and_host(endpoint).1;
    host == "localhost" || host.parse::<std::net::IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

impl Security {
    /// The security the flags ask for, or why they cannot be taken: a `tls/` endpoint needs the
    /// three files; a `tcp/` endpoint is allowed on a loopback address, or anywhere with
    /// `insecure`; the files and `insecure` do not go together.
    pub fn choose(
        endpoint: &Endpoint,
        files: Option<TlsFiles>,
        peer_cn: Option<String>,
        insecure: bool,
    ) -> Result<Self, RelayError> {
        let (verb, e) = match endpoint {
            Endpoint::Listen(e) => ("listen on", e),
            Endpoint::Connect(e) => ("connect to", e),
        };
        let refuse = |why: String| Err(RelayError::Insecure(why));
        match (protocol_and_host(e).0, files, insecure) {
            (_, Some(_), true) => refuse("--insecure and --tls-* do not go together".into()),
            ("tls", Some(files), false) => Ok(Self::Tls { pem: TlsPem::load(&files)?, peer_cn }),
            ("tls", None, _) => refuse(format!(
                "{e} needs --tls-cert, --tls-key and --tls-ca (`hil relay --gen-certs DIR` makes a lab's)"
            )),
            ("tcp", Some(_), _) => refuse(format!("--tls-cert, --tls-key and --tls-ca need a tls/ endpoint, not {e}")),
            ("tcp", None, _) if peer_cn.is_some() => refuse("--tls-peer-cn needs TLS".into()),
            ("tcp", None, true) => Ok(Self::Plain),
            ("tcp", None, false) if is_loopback(e) => Ok(Self::Plain),
            ("tcp", None, false) => refuse(format!(
                "refusing to {verb} {e} without TLS: give --tls-cert, --tls-key and --tls-ca with a tls/ endpoint, or --insecure to carry the loop unauthenticated and unencrypted"
            )),
            (other, _, _) => refuse(format!("{e}: the relay speaks tls/ and tcp/, not {other}/")),
        }
    }

    /// The summary's name of it: `mtls` or `plain`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Tls { .. } => "mtls",
            Self::Plain => "plain",
        }
    }

    /// Writes it into a Zenoh configuration: the TLS settings (the files read here, capped, and
    /// handed over inline), the access control of `side`'s relay of `ns`, and the size limits.
    pub fn apply(&self, c: &mut zenoh::Config, ns: &Namespace, side: RelaySide) -> Result<(), RelayError> {
        let size = MAX_MESSAGE_BYTES.to_string();
        set(c, "transport/link/tx/batch_size", &size)?;
        set(c, "transport/link/rx/max_message_size", &size)?;
        if let Self::Tls { pem, .. } = self {
            let json = |v: &str| serde_json::Value::from(v).to_string();
            let (cert, key, ca) = (json(&pem.cert), json(&pem.key), json(&pem.ca));
            let tls = "transport/link/tls";
            set(c, &format!("{tls}/root_ca_certificate_base64"), &ca)?;
            for end in ["listen", "connect"] {
                set(c, &format!("{tls}/{end}_certificate_base64"), &cert)?;
                set(c, &format!("{tls}/{end}_private_key_base64"), &key)?;
            }
            set(c, &format!("{tls}/enable_mtls"), "true")?;
            set(c, &format!("{tls}/verify_name_on_connect"), "false")?;
        }
        set(c, "access_control", &self.access_control(ns, side).to_string())
    }

    /// Zenoh's access control for `side`'s relay: everything denied but what the other side's
    /// relay sends (its data, its tokens) and asks for (our data, our tokens), on this
    /// namespace's keys only, from the certificate named `peer_cn` where pinned.
    fn access_control(&self, ns: &Namespace, side: RelaySide) -> serde_json::Value {
        let (ours, theirs) = (side.local_role(), side.other().local_role());
        let (out_key, in_key) = match side {
            RelaySide::Plant => (data_key::<SensorSample>(ns), data_key::<Command>(ns)),
            RelaySide::Controller => (data_key::<Command>(ns), data_key::<SensorSample>(ns)),
        };
        let rule = |id: &str, messages: &[&str], keys: Vec<String>| serde_json::json!({"id": id, "messages": messages, "flows": ["ingress"], "permission": "allow", "key_exprs": keys});
        let tokens = ["liveliness_token"];
        let watch = ["declare_liveliness_subscriber", "liveliness_query"];
        let rules = vec![
            rule("their-data", &["put"], vec![in_key]),
            rule("their-subscription", &["declare_subscriber"], vec![out_key]),
            rule(
                "their-tokens",
                &tokens,
                vec![format!("hil/{ns}/relay/{theirs}/**"), format!("hil/{ns}/peer/{theirs}")],
            ),
            rule("their-watches", &watch, vec![format!("hil/{ns}/relay/{ours}/**"), format!("hil/{ns}/peer/{ours}")]),
            serde_json::json!({"id": "ours", "messages": ["put", "declare_subscriber", "liveliness_token",
                "declare_liveliness_subscriber", "liveliness_query"], "flows": ["egress"], "permission": "allow",
                "key_exprs": [format!("hil/{ns}/**")]}),
        ];
        let subject = match self {
            Self::Tls { peer_cn: Some(cn), .. } => serde_json::json!({"id": "peer", "cert_common_names": [cn]}),
            _ => serde_json::json!({"id": "peer"}),
        };
        let ids: Vec<_> = rules.iter().filter_map(|r| r["id"].as_str().map(str::to_string)).collect();
        serde_json::json!({
            "enabled": true,
            "default_permission": "deny",
            "rules": rules,
            "subjects": [subject],
            "policies": [{"rules": ids, "subjects": ["peer"]}],
        })
    }
}

fn data_key<T: Carried>(ns: &Namespace) -> String {
    super::link::data_key(ns, T::LEAF, T::TYPE_NAME)
}

/// Sets one key of a Zenoh configuration (`value` in JSON5).
pub(crate) fn set(c: &mut zenoh::Config, key: &str, value: &str) -> Result<(), RelayError> {
    c.insert_json5(key, value).map_err(super::zenoh_error(format!("Zenoh setting {key}")))
}

/// A PEM file's text, read with a cap and checked to be PEM, in base64 (Zenoh's inline form).
fn pem_base64(path: &Path) -> Result<String, RelayError> {
    let text = crate::files::read_capped(path, MAX_PEM_BYTES)?;
    if !text.contains("-----BEGIN ") {
        return Err(RelayError::Insecure(format!("{} is not a PEM file", path.display())));
    }
    Ok(base64::engine::general_purpose::STANDARD.encode(text))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files() -> TlsFiles {
        TlsFiles { cert: "c.pem".into(), key: "k.pem".into(), ca: "ca.pem".into() }
    }

    /// A lab of this test's own.
    fn lab(name: &str) -> (std::path::PathBuf, TlsFiles) {
        let dir = std::env::temp_dir().join(format!("hil-security-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        super::super::certs::generate(&dir).unwrap_or_else(|e| panic!("{e}"));
        let files = super::super::certs::files(&dir, RelaySide::Plant);
        (dir, files)
    }

    #[test]
    fn plain_tcp_only_on_loopback_or_when_asked() {
        let listen = |e: &str| Endpoint::Listen(e.into());
        assert_eq!(Security::choose(&listen("tcp/127.0.0.1:7447"), None, None, false).ok(), Some(Security::Plain));
        assert_eq!(Security::choose(&listen("tcp/[::1]:7447"), None, None, false).ok(), Some(Security::Plain));
        assert_eq!(Security::choose(&listen("tcp/0.0.0.0:7447"), None, None, true).ok(), Some(Security::Plain));
        let e = Security::choose(&listen("tcp/0.0.0.0:7447"), None, None, false).err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("--insecure") && e.contains("listen on")));
        let e = Security::choose(&Endpoint::Connect("tcp/10.0.0.2:7447".into()), None, None, false);
        assert!(e.is_err());
    }

    #[test]
    fn tls_needs_its_files_and_a_tls_endpoint() {
        let listen = |e: &str| Endpoint::Listen(e.into());
        assert!(Security::choose(&listen("tls/0.0.0.0:7447"), None, None, false).is_err());
        assert!(Security::choose(&listen("tcp/0.0.0.0:7447"), Some(files()), None, false).is_err());
        assert!(Security::choose(&listen("tls/0.0.0.0:7447"), Some(files()), None, true).is_err());
        assert!(Security::choose(&listen("udp/0.0.0.0:7447"), None, None, true).is_err());
        assert!(Security::choose(&listen("tls/0.0.0.0:7447"), Some(files()), None, false).is_err(), "no such files");
        let (dir, files) = lab("choose");
        let tls = Security::choose(&listen("tls/0.0.0.0:7447"), Some(files.clone()), None, false);
        assert_eq!(tls.ok().map(|s| s.name()), Some("mtls"));
        let not_pem = TlsFiles { key: dir.join("not.pem"), ..files };
        let _ = std::fs::write(&not_pem.key, "a key, truly");
        let e = Security::choose(&listen("tls/0.0.0.0:7447"), Some(not_pem), None, false).err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("not a PEM file")));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_access_control_is_one_zenoh_takes() {
        let ns = Namespace::new("acl").unwrap_or_else(|e| panic!("{e}"));
        let (dir, files) = lab("acl");
        let pem = TlsPem::load(&files).unwrap_or_else(|e| panic!("{e}"));
        let _ = std::fs::remove_dir_all(&dir);
        for side in [RelaySide::Plant, RelaySide::Controller] {
            let mut c = zenoh::Config::default();
            let s = Security::Tls { pem: pem.clone(), peer_cn: Some("hil-relay".into()) };
            let r = set(&mut c, "access_control", &s.access_control(&ns, side).to_string());
            assert!(r.is_ok(), "{r:?}");
        }
    }
}
