//! Nobody joins a loop uninvited (issue #23): a relay off the loopback refuses plain TCP unless
//! told `--insecure`; over mutual TLS a stranger cannot open a session, and a holder of the lab's
//! other certificate cannot read a sample or have a command applied.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::{Duration, Instant};

use bridge_runtime::relay::link::{self, Endpoint};
use bridge_runtime::relay::local::RelaySide;
use bridge_runtime::relay::security::{Security, TlsPem};
use common::*;
use zenoh::Wait as _;

#[test]
fn a_relay_without_tls_refuses_to_listen_off_the_loopback_and_names_insecure() {
    let (code, text) = hil(&["relay", "--listen", "tcp/0.0.0.0:7447"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("--insecure") && text.lines().count() == 1, "{text}");
    let (code, text) = hil(&["relay", "--connect", "tcp/192.0.2.1:7447"]);
    assert_eq!(code, 2, "{text}");
    let (code, text) = hil(&["relay", "--listen", "tls/0.0.0.0:7447"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("--tls-cert") && text.lines().count() == 1, "{text}");
    // A lab's certificates, once: the folder is not written over.
    // Made inside a git work tree, it stays out of git.
    let dir = scratch("relay-gen-certs");
    let lab = dir.join("lab");
    let git = |args: &[&str]| std::process::Command::new("git").arg("-C").arg(&dir).args(args).output().unwrap();
    assert!(git(&["init", "--quiet"]).status.success());
    let (code, text) = hil(&["relay", "--gen-certs", lab.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    assert!(lab.join("controller.key").is_file() && text.contains(".gitignore"), "{text}");
    let status = git(&["status", "--porcelain", "--untracked-files=all"]);
    assert_eq!(String::from_utf8_lossy(&status.stdout), "", "the lab would be committed");
    let (code, text) = hil(&["relay", "--gen-certs", lab.to_str().unwrap()]);
    assert_eq!((code, text.lines().count()), (2, 1), "{text}");
    // A key that is not PEM is refused before Zenoh sees it.
    let cert = lab.join("plant.pem");
    let (ca, bad) = (lab.join("ca.pem"), dir.join("bad.key"));
    std::fs::write(&bad, "not a key").unwrap();
    let (code, text) = hil(&[
        "relay",
        "--listen",
        "tls/127.0.0.1:7447",
        "--tls-cert",
        cert.to_str().unwrap(),
        "--tls-key",
        bad.to_str().unwrap(),
        "--tls-ca",
        ca.to_str().unwrap(),
        "--role",
        "plant",
    ]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("not a PEM file"), "{text}");
}

/// A Zenoh session to `endpoint` as the controller's relay would open it, that gives up instead
/// of retrying.
fn stranger(endpoint: &str, security: &Security, ns: &str) -> zenoh::Result<zenoh::Session> {
    let ns = bridge::Namespace::new(ns).unwrap();
    let mut c = link::config(&Endpoint::Connect(endpoint.into()), security, &ns, RelaySide::Controller).unwrap();
    c.insert_json5("connect/timeout_ms", "3000").unwrap();
    c.insert_json5("connect/exit_on_failure", "true").unwrap();
    zenoh::open(c).wait()
}

#[test]
fn a_stranger_cannot_join_read_or_command_a_tls_relayed_loop() {
    let dir = scratch("relay-stranger");
    let (out, ns) = (dir.join("run"), namespace("stranger"));
    let endpoint = link::free_local_endpoint("tls").unwrap();
    let log = dir.join("hil.log");
    // Lock-step: a command from anyone but the controller would break the bit-for-bit check. The
    // stranger that gets a session goes first, while the run surely lasts.
    let mut run = spawn(
        "hil",
        &["run", "--transport", "zenoh", "--relay-endpoint", &endpoint, "--namespace", &ns, "--lockstep"]
            .into_iter()
            .chain(["--wait", "block", "--rate-hz", "1000", "--duration-s", "10", "--viz", "none"])
            .chain(["--out", out.to_str().unwrap()])
            .collect::<Vec<_>>(),
        &log,
    );
    let started = Instant::now();
    let relay_log = out.join("relay_plant.log");
    while !std::fs::read_to_string(&relay_log).is_ok_and(|t| t.contains("the other relay joined")) {
        assert!(started.elapsed() < Duration::from_secs(60), "the relays never met");
        std::thread::sleep(Duration::from_millis(50));
    }
    // The run's own plant certificate (not the controller's, which the plant's relay pins): a
    // session, but nothing read and nothing taken.
    let lab = out.join("certs");
    let wrong = TlsPem::load(&bridge_runtime::relay::certs::files(&lab, RelaySide::Plant)).unwrap();
    let session = stranger(&endpoint, &Security::Tls { pem: wrong, peer_cn: None }, &ns).unwrap();
    let heard = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
    let count = std::sync::Arc::clone(&heard);
    let _sub = session
        .declare_subscriber(format!("hil/{ns}/sensor/**"))
        .callback(move |_| {
            count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .wait()
        .unwrap();
    let key = format!("hil/{ns}/command/{}", bridge::Command::TYPE_NAME);
    for seq in 0..200 {
        let command = bridge::Command { seq, answers_seq: seq, torque_demand_nm: 1.0, ..bridge::Command::default() };
        session.put(&key, bridge::sample::to_bytes(&command).to_vec()).wait().unwrap();
    }
    // A token that would make the plant's relay refuse its peer, were it taken.
    let token = format!("hil/{ns}/relay/controller/other::v9/other::v9");
    let _token = session.liveliness().declare_token(token).wait().unwrap();
    std::thread::sleep(Duration::from_secs(1));
    assert_eq!(heard.load(std::sync::atomic::Ordering::Relaxed), 0, "a stranger read the loop");
    // Plain TCP to the TLS port, and TLS with another lab's certificate: no session (while the
    // relay still listens).
    assert!(run.try_wait().unwrap().is_none(), "the run ended before the strangers were done");
    assert!(stranger(&endpoint.replace("tls/", "tcp/"), &Security::Plain, &ns).is_err());
    let other_lab = dir.join("other-lab");
    bridge_runtime::relay::certs::generate(&other_lab).unwrap();
    let foreign = bridge_runtime::relay::certs::files(&other_lab, RelaySide::Controller);
    let foreign = Security::Tls { pem: TlsPem::load(&foreign).unwrap(), peer_cn: None };
    assert!(stranger(&endpoint, &foreign, &ns).is_err());
    assert_eq!(wait(&mut run, Duration::from_secs(120), &log), 0, "{}", std::fs::read_to_string(&log).unwrap());
    let s = json(&out.join("summary.json"));
    assert_eq!(s["lockstep_identical"], true, "{s}");
    assert_eq!(s["plant"]["on_time_commands"], s["controller"]["commands_sent"], "{s}");
    let relays = s["relays"].as_array().unwrap();
    // Every data message the plant's relay took came from the controller's (handshakes apart:
    // the link may lose a few while it comes up).
    let data =
        |d: &serde_json::Value, all: &str, handshakes: &str| d[all].as_u64().unwrap() - d[handshakes].as_u64().unwrap();
    let (inbound, outbound) = (&relays[0]["inbound"], &relays[1]["outbound"]);
    assert_eq!(data(inbound, "received", "handshakes"), data(outbound, "forwarded", "handshakes_forwarded"), "{s}");
    for (r, peer) in relays.iter().zip(["hil-relay-controller", "hil-relay-plant"]) {
        assert_eq!((r["security"].as_str(), r["peer_identity"].as_str()), (Some("mtls"), Some(peer)), "{r}");
        assert_eq!(r["error"], serde_json::Value::Null, "{r}");
    }
    // Each names the other relay's own session as its peer, not the stranger's.
    assert!(relays[0]["zid"].is_string() && relays[1]["zid"].is_string(), "{s}");
    assert_eq!((&relays[0]["peer_zid"], &relays[1]["peer_zid"]), (&relays[1]["zid"], &relays[0]["zid"]), "{s}");
}
