//! The loop between domains (issue #13): domains share nothing, and two relays over Zenoh carry
//! the loop between them with every sample and command accounted.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::process::Command;

use common::*;

#[test]
fn a_relayed_run_carries_the_loop_between_two_domains_with_every_message_accounted() {
    let _turn = one_at_a_time();
    let dir = scratch("relay-run");
    let out = dir.join("run");
    // Lock-step: the result does not hang on how fast this machine runs the relays (on two
    // cores a real-time run at 1 kHz misses many deadlines in a debug build), and it must be
    // bit-identical to the same code in one process.
    let args = [
        "run",
        "--transport",
        "zenoh",
        "--lockstep",
        "--wait",
        "block",
        "--rate-hz",
        "1000",
        "--duration-s",
        "3",
        "--viz",
        "none",
    ];
    let (code, text) = hil(&[&args[..], &["--out", out.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{text}");
    let s = json(&out.join("summary.json"));
    assert_eq!(s["accounting"]["accounted"], true, "{text}");
    assert_eq!(s["lockstep_identical"], true, "{text}");
    assert_eq!(s["relay_imbalances"].as_array().map(Vec::len), Some(0), "{text}");
    assert_eq!(s["plant"]["transport"], "iceoryx2 + zenoh relay", "{text}");
    assert_eq!(s["controller"]["transport"], "iceoryx2 + zenoh relay", "{text}");
    let relays = s["relays"].as_array().unwrap();
    assert_eq!(relays.len(), 2);
    assert_eq!((relays[0]["side"].as_str(), relays[1]["side"].as_str()), (Some("plant"), Some("controller")));
    assert_ne!(relays[0]["domain"], relays[1]["domain"], "the controller lives in a domain of its own");
    for r in relays {
        assert_eq!(r["links"], 1, "{r}");
        assert_eq!(r["error"], serde_json::Value::Null, "{r}");
    }
    // The samples crossed: the plant sent its run, the controller received it through both relays.
    let sent = s["plant"]["samples_sent"].as_u64().unwrap();
    assert_eq!(sent, 3000);
    assert_eq!(s["accounting"]["samples_received"].as_u64(), Some(sent), "{text}");
    assert!(relays[1]["inbound"]["forwarded"].as_u64().unwrap() > sent, "samples and handshakes: {text}");
    // The adaptive controller still cancels the force across the link.
    let reduction = s["force"]["fundamental_reduction"].as_f64().unwrap();
    assert!(reduction > 20.0, "fundamental reduction x{reduction}: {text}");
}

#[test]
fn domains_share_nothing() {
    let _turn = one_at_a_time();
    let dir = scratch("relay-domains");
    let _one = TestDomain::new("one");
    let ns = format!("dom-{}", std::process::id());
    // A plant waiting for its controller in one domain...
    let mut plant = Command::new(bin("plant"))
        .args(["run", "--domain", "one", "--namespace", &ns, "--duration-s", "1", "--start-timeout-s", "20"])
        .stdout(std::fs::File::create(dir.join("plant.log")).unwrap())
        .spawn()
        .unwrap();
    let listed = |domain: &str| {
        let (code, text) = hil(&["services", "--domain", domain, "--namespace", &ns, "--json"]);
        assert_eq!(code, 0, "{text}");
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["domain"], domain);
        v["services"].as_array().unwrap().len()
    };
    let since = std::time::Instant::now();
    while listed("one") == 0 {
        assert!(since.elapsed().as_secs() < 20, "the plant's services never appeared");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // ...is not seen from another, nor from the default one.
    assert_eq!(listed("two"), 0);
    assert_eq!(listed(""), 0);
    plant.kill().unwrap();
    plant.wait().unwrap();
}

#[test]
fn a_bad_domain_or_endpoint_is_refused_with_exit_2() {
    let _turn = one_at_a_time();
    let (code, text) = hil(&["services", "--domain", "a_b"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("domain") && text.lines().count() == 1, "{text}");
    let (code, text) = hil(&["relay", "--listen", "nowhere"]);
    assert_eq!(code, 2, "{text}");
    let (code, text) = hil(&["relay", "--listen", "tcp/127.0.0.1:7447", "--connect", "tcp/127.0.0.1:7447"]);
    assert_eq!(code, 2, "{text}");
}

#[test]
fn stress_measures_the_relayed_loop_beside_the_local_one_in_one_run() {
    let _turn = one_at_a_time();
    let dir = scratch("relay-stress");
    let (code, text) = hil(&[
        "stress",
        "--transport",
        "local,zenoh",
        "--rates",
        "1000",
        "--duration-s",
        "0.5",
        "--wait",
        "block",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    let r = json(&dir.join("stress.json"));
    let rows = r["rows"].as_array().unwrap();
    let loops: Vec<_> = rows.iter().map(|row| row["transport"].as_str().unwrap()).collect();
    assert_eq!(loops, ["bridge", "zenoh"], "{r}");
    for row in rows {
        assert_eq!(row["cycles"], 500, "{row}");
        assert!(row["round_trip"]["count"].as_u64().unwrap() > 0, "{row}");
    }
    // The relayed trial's files: the plant was carried by the relays (hil stress fails a trial
    // whose counts, the relays' included, do not add up).
    let run = dir.join("bridge-zenoh-1000-0");
    assert_eq!(json(&run.join("plant.json"))["transport"], "iceoryx2 + zenoh relay");
    let (rp, rc) = (json(&run.join("relay_plant.json")), json(&run.join("relay_controller.json")));
    assert_eq!(rp["outbound"]["forwarded"], rc["inbound"]["received"], "{rp}\n{rc}");
    assert_eq!(json(&dir.join("bridge-1000-0").join("plant.json"))["transport"], "iceoryx2");
}

#[test]
fn a_killed_remote_controller_and_a_killed_relay_are_reported_and_replaced() {
    let _turn = one_at_a_time();
    use std::time::Duration;
    let dir = scratch("relay-kill");
    let _domains = (TestDomain::new("kp"), TestDomain::new("kc"));
    let ns = namespace("relay-kill");
    let endpoint = bridge_runtime::relay::link::free_local_endpoint("tcp").unwrap();
    let relay = |side: &str, domain: &str, how: &str, log: &str| {
        let args = ["relay", "--domain", domain, "--namespace", &ns, how, &endpoint, "--role", side];
        spawn("hil", &args, &dir.join(log))
    };
    let controller = |log: &str| {
        let args = ["run", "--domain", "kc", "--namespace", &ns, "--mode", "adaptive", "--wait", "block"];
        spawn("controller", &args, &dir.join(log))
    };
    let mut plant_relay = relay("plant", "kp", "--listen", "relay_plant_1.log");
    let _controller_relay = relay("controller", "kc", "--connect", "relay_controller.log");
    let plant_log = dir.join("plant.log");
    let summary = dir.join("plant.json");
    // The plant runs until it is stopped: each step below waits for what the last one caused
    // (bounded, however long Zenoh's reconnect takes), not for a fixed time.
    let mut plant = spawn(
        "plant",
        &["run", "--domain", "kp", "--namespace", &ns, "--rate-hz", "1000", "--duration-s", "0", "--wait", "block"]
            .into_iter()
            .chain(["--start-timeout-s", "30", "--summary", summary.to_str().unwrap()])
            .collect::<Vec<_>>(),
        &plant_log,
    );
    let limit = Duration::from_secs(60);
    let mut first = controller("controller_1.log");
    wait_for_text(&plant_log, "a controller answered", 0, limit);
    first.kill().unwrap();
    first.wait().unwrap();
    // The remote controller's death, told apart from silence, then a new one serving the loop.
    let gone = wait_for_text(&plant_log, "the remote controller is gone (the relay withdrew its stand-in)", 0, limit);
    let _second = controller("controller_2.log");
    let served = wait_for_text(&plant_log, "controller answering again", gone, limit);
    plant_relay.kill().unwrap();
    plant_relay.wait().unwrap();
    let broken = wait_for_text(&plant_log, "the relay died: the link to the controller is broken", served, limit);
    let _new_relay = relay("plant", "kp", "--listen", "relay_plant_2.log");
    wait_for_text(&plant_log, "controller answering again", broken, limit);
    plant.signal(libc::SIGTERM);
    assert_eq!(wait(&mut plant, limit, &plant_log), 0);
    let s = json(&summary);
    assert_eq!(s["controller_deaths"], 2, "{s}");
    // The controller's relay saw the link break and the new relay join.
    let other = dir.join("relay_controller.log");
    let joined = wait_for_text(&other, "the other relay joined", 0, limit);
    let lost = wait_for_text(&other, "the link to the other relay is broken", joined, limit);
    wait_for_text(&other, "the other relay joined", lost, limit);
}

#[test]
fn a_relay_refuses_a_peer_relay_of_another_layout() {
    let _turn = one_at_a_time();
    use zenoh::Wait as _;
    let dir = scratch("relay-refuse");
    let _rf = TestDomain::new("rf");
    let ns = namespace("relay-refuse");
    let endpoint = bridge_runtime::relay::link::free_local_endpoint("tcp").unwrap();
    let log = dir.join("relay.log");
    let args = ["relay", "--domain", "rf", "--namespace", &ns, "--listen", &endpoint, "--role", "plant"];
    let mut relay = spawn("hil", &args, &log);
    // A peer relay whose sensor samples are of a later layout, as its token says.
    let (connect, namespace) =
        (bridge_runtime::relay::link::Endpoint::Connect(endpoint.clone()), bridge::Namespace::new(&ns).unwrap());
    let side = bridge_runtime::relay::local::RelaySide::Controller;
    let plain = bridge_runtime::relay::security::Security::Plain;
    let config = bridge_runtime::relay::link::config(&connect, &plain, &namespace, side).unwrap();
    let session = zenoh::open(config).wait().unwrap();
    let key = format!("hil/{ns}/relay/controller/resonant_eha::SensorSample::v2/resonant_eha::Command::v1");
    let _token = session.liveliness().declare_token(key).wait().unwrap();
    assert_eq!(wait(&mut relay, std::time::Duration::from_secs(20), &log), 1);
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.contains("resonant_eha::SensorSample::v2") && text.contains("refused"), "{text}");
}
