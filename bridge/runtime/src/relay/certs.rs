//! A lab's certificates for the relays (`hil relay --gen-certs DIR`, and the throw-away ones of
//! `hil run --transport zenoh`): a CA and a certificate for each side's relay, signed by it.
//!
//! | file | what |
//! |---|---|
//! | `ca.pem` | the lab's CA certificate: give it to both relays (`--tls-ca`) |
//! | `ca.key` | its key: keep it to sign more relays' certificates, or delete it |
//! | `plant.pem`, `plant.key` | the plant side's relay (`--tls-cert`, `--tls-key`), named `hil-relay-plant` |
//! | `controller.pem`, `controller.key` | the controller side's, named `hil-relay-controller` |
//!
//! Keys are written readable by their owner only, and no file is overwritten; the folder's own
//! `.gitignore` keeps all of it out of git (a lab made inside a checkout is not committed by a
//! `git add .`).

use std::io::Write as _;
use std::os::unix::fs::OpenOptionsExt as _;
use std::path::{Path, PathBuf};

use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair, KeyUsagePurpose,
};

use super::RelayError;
use super::local::RelaySide;
use super::security::TlsFiles;

/// The certificate name of a side's relay (`hil-relay-plant`).
pub fn common_name(side: RelaySide) -> String {
    format!("hil-relay-{}", side.local_role())
}

/// The files of `side`'s relay in a folder `generate` wrote.
pub fn files(dir: &Path, side: RelaySide) -> TlsFiles {
    let role = side.local_role();
    TlsFiles { cert: dir.join(format!("{role}.pem")), key: dir.join(format!("{role}.key")), ca: dir.join("ca.pem") }
}

/// Makes a CA and both sides' certificates in `dir` (created if need be); returns the files
/// written. Refuses when one of them exists already.
pub fn generate(dir: &Path) -> Result<Vec<PathBuf>, RelayError> {
    let cert_error = |e: rcgen::Error| RelayError::Certificate(e.to_string());
    std::fs::create_dir_all(dir)
        .map_err(|source| RelayError::Io { what: "creating the certificates' folder", source })?;
    let mut ca = CertificateParams::new(Vec::<String>::new()).map_err(cert_error)?;
    ca.distinguished_name.push(DnType::CommonName, "hil lab CA");
    ca.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    ca.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign, KeyUsagePurpose::DigitalSignature];
    let ca_key = KeyPair::generate().map_err(cert_error)?;
    let ca_cert = ca.self_signed(&ca_key).map_err(cert_error)?;
    let mut out = vec![
        // The folder holds private keys: kept out of git wherever it is (a checkout included).
        (
            dir.join(".gitignore"),
            "# hil relay --gen-certs: private keys, never to be committed\n*\n".to_string(),
            false,
        ),
        (dir.join("ca.pem"), ca_cert.pem(), false),
        (dir.join("ca.key"), ca_key.serialize_pem(), true),
    ];
    let issuer = Issuer::new(ca, ca_key);
    for side in [RelaySide::Plant, RelaySide::Controller] {
        let mut p =
            CertificateParams::new(vec!["localhost".to_string(), "127.0.0.1".to_string()]).map_err(cert_error)?;
        p.distinguished_name.push(DnType::CommonName, common_name(side));
        p.use_authority_key_identifier_extension = true;
        p.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        p.extended_key_usages = vec![ExtendedKeyUsagePurpose::ServerAuth, ExtendedKeyUsagePurpose::ClientAuth];
        let key = KeyPair::generate().map_err(cert_error)?;
        let cert = p.signed_by(&key, &issuer).map_err(cert_error)?;
        let f = files(dir, side);
        out.push((f.cert, cert.pem(), false));
        out.push((f.key, key.serialize_pem(), true));
    }
    if let Some((path, ..)) = out.iter().find(|(p, ..)| p.exists()) {
        return Err(RelayError::Certificate(format!("{} exists: give an empty folder", path.display())));
    }
    for (path, text, secret) in &out {
        write_new(path, text, *secret)?;
    }
    Ok(out.into_iter().map(|(p, ..)| p).collect())
}

/// Writes a file that must not exist yet; `secret`: readable by its owner only.
fn write_new(path: &Path, text: &str, secret: bool) -> Result<(), RelayError> {
    let io = |source| RelayError::Io { what: "writing a certificate file", source };
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(if secret { 0o600 } else { 0o644 })
        .open(path)
        .map_err(io)?;
    f.write_all(text.as_bytes()).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lab_is_written_once_with_private_keys() {
        let dir = std::env::temp_dir().join(format!("hil-certs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let written = generate(&dir).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(written.len(), 7);
        let ignored = std::fs::read_to_string(dir.join(".gitignore")).unwrap_or_default();
        assert!(ignored.lines().any(|l| l == "*"), "{ignored}");
        let mode = |p: &Path| {
            std::os::unix::fs::PermissionsExt::mode(
                &std::fs::metadata(p).map_or_else(|e| panic!("{e}"), |m| m.permissions()),
            ) & 0o777
        };
        assert_eq!(mode(&dir.join("plant.key")), 0o600);
        assert_eq!(mode(&dir.join("ca.pem")), 0o644);
        assert!(generate(&dir).is_err(), "a second lab over the first");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
