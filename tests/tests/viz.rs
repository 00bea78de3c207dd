//! viz as an extra subscriber of real runs: recordings Rerun accepts, live streaming to a
//! viewer, and attaching and detaching mid-run without disturbing the accounting.
//! They use the Rerun viewer's command line of the SDK's version, which they install once under
//! the target folder (`python3 -m pip`, from PyPI) the first time they run.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::Duration;

use common::*;

/// The pinned Rerun viewer's version: the SDK's.
const RERUN_SDK: &str = "rerun-sdk==0.36.3";

/// The native `rerun` binary of the pinned SDK, installed the first time under the target
/// folder (`pip install --no-deps --target`: only its command line is used) and kept there.
fn rerun() -> PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(RERUN_SDK.replace("==", "-"));
        let bin = dir.join("rerun_sdk/rerun_cli/rerun");
        if !bin.is_file() {
            let partial = dir.with_extension(format!("partial-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&partial);
            let out = Command::new("python3")
                .args(["-m", "pip", "install", "--quiet", "--no-deps", "--target"])
                .arg(&partial)
                .arg(RERUN_SDK)
                .output()
                .expect("python3 is needed to install the Rerun viewer");
            assert!(out.status.success(), "pip install {RERUN_SDK}: {}", String::from_utf8_lossy(&out.stderr));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::rename(&partial, &dir).unwrap();
        }
        assert!(bin.is_file(), "{} is not in {RERUN_SDK}", bin.display());
        // The CLI asks about analytics once; answer it here.
        let _ = Command::new(&bin).args(["analytics", "disable"]).output();
        bin
    })
    .clone()
}

fn verify(rrd: &Path) {
    let out = Command::new(rerun()).args(["rrd", "verify", rrd.to_str().unwrap()]).output().unwrap();
    assert!(
        out.status.success(),
        "rerun rrd verify {}: {}{}",
        rrd.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn entities(rrd: &Path) -> String {
    let out = Command::new(rerun()).args(["rrd", "print", "-v", rrd.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn hil_run_records_every_channel_in_an_rrd_rerun_accepts() {
    let dir = scratch("viz-run");
    let ns = namespace("viz-run");
    // A lowered viz (nice 19) still accounts for every sample: hil starts the plant only once
    // viz has subscribed, and the plant's service stays open at its end until viz has taken it.
    let args = ["run", "--duration-s", "1", "--settle-s", "0.5", "--namespace", &ns, "--viz-priority", "nice"];
    let log = dir.join("hil.log");
    // The probe's node before viz's: creating a node cleans up nodes it finds half made.
    let probe = bridge::service::SubscriberProbe::new(&bridge::Namespace::new(&ns).unwrap()).unwrap();
    let mut hil_run = spawn("hil", &[&args[..], &["--out", dir.to_str().unwrap()]].concat(), &log);
    // Starved for the whole run, as a nice viz on a busy machine can be: frozen once it has
    // subscribed (before the plant exists) until the plant's files are written, after its end.
    let viz = pid_of("viz", &ns, Duration::from_secs(30));
    let since = std::time::Instant::now();
    while probe.sensor_subscribers().unwrap() == 0 && since.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(1));
    }
    // Past its subscriber's creation (a process frozen inside it is another matter), and before
    // hil has seen it and the plant has started.
    std::thread::sleep(Duration::from_millis(5));
    unsafe { libc::kill(viz, libc::SIGSTOP) };
    while !dir.join(bridge_runtime::periods::PeriodRecord::FILE).is_file() && since.elapsed() < Duration::from_secs(30)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    unsafe { libc::kill(viz, libc::SIGCONT) };
    let code = wait(&mut hil_run, Duration::from_secs(60), &log);
    assert_eq!(code, 0, "{}", std::fs::read_to_string(&log).unwrap());
    let rrd = dir.join("recording.rrd");
    verify(&rrd);
    let printed = entities(&rrd);
    for path in [
        "rig/force/load_cell_N",
        "rig/force/spring_kx_N",
        "rig/pressure/p1_bar",
        "rig/pressure/p2_bar",
        "rig/resolver_angle_rad",
        "rig/displacement/test_machine_lvdt_mm",
        "rig/displacement/cylinder_lvdt_mm",
        "motor/speed_rad_per_s",
        "motor/current_A",
        "motor/torque/demand_Nm",
        "loop/round_trip_us",
        "loop/round_trip_histogram",
    ] {
        assert!(printed.contains(path), "{path} not in the recording");
    }
    // Every sample the plant sent reached viz or is counted.
    let s = json(&dir.join("summary.json"));
    let v = &s["viz"];
    let n = |k: &str| v[k].as_u64().unwrap();
    let plant: bridge::summary::PlantSummary = serde_json::from_value(s["plant"].clone()).unwrap();
    let viz: bridge::summary::VizSummary = serde_json::from_value(v.clone()).unwrap();
    assert!(bridge_runtime::accounting::Accounting::viz_imbalances(&plant, &viz).is_empty(), "{v}");
    assert_eq!(
        n("samples_decimated"),
        n("samples_received"),
        "decimated by default: every sample folded into a bucket"
    );
}

#[test]
fn viz_connect_delivers_data_to_a_viewer() {
    let dir = scratch("viz-connect");
    let ns = namespace("viz-connect");
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let log = dir.join("receiver.log");
    let out = std::fs::File::create(&log).unwrap();
    let mut receiver = Proc::from_child(
        "rerun",
        Command::new(rerun())
            .args(["--test-receive", "--port", &port.to_string()])
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap(),
    );
    std::thread::sleep(Duration::from_millis(1500));
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let run = Command::new(bin("hil"))
        .args([
            "run",
            "--duration-s",
            "1",
            "--namespace",
            &ns,
            "--out",
            dir.to_str().unwrap(),
            "--viz",
            "connect",
            "--viz-url",
            &url,
        ])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    // The receiver exits 0 once data came (some seconds after the stream ends), 1 if none did.
    assert_eq!(
        wait(&mut receiver, Duration::from_secs(90), &log),
        0,
        "{}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
}

#[test]
fn viz_attached_and_detached_mid_run_leaves_the_loop_accounted() {
    let dir = scratch("viz-attach");
    let ns = namespace("viz-attach");
    let (pj, cj, vj) = (dir.join("plant.json"), dir.join("controller.json"), dir.join("viz.json"));
    let rrd = dir.join("attach.rrd");
    let mut controller = spawn(
        "controller",
        &["run", "--namespace", &ns, "--on-plant-end", "exit", "--summary", cj.to_str().unwrap()],
        &dir.join("c.log"),
    );
    // The plant runs until it is told to stop: viz may take a while to come up under load.
    let mut plant = spawn("plant", &["run", "--namespace", &ns, "--summary", pj.to_str().unwrap()], &dir.join("p.log"));
    std::thread::sleep(Duration::from_millis(800));
    // Normal priority: under the test suite's load (several spinning loops on 2 CPUs) a lowered
    // viz can be starved for longer than a test lasts.
    let mut viz = spawn(
        "viz",
        &[
            "--namespace",
            &ns,
            "--save",
            rrd.to_str().unwrap(),
            "--summary",
            vj.to_str().unwrap(),
            "--priority",
            "normal",
        ],
        &dir.join("v.log"),
    );
    // Detach once it is receiving.
    let since = std::time::Instant::now();
    while !std::fs::read_to_string(dir.join("v.log")).unwrap_or_default().contains("receiving samples") {
        assert!(since.elapsed() < Duration::from_secs(30), "viz never received a sample");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    viz.signal(libc::SIGTERM);
    assert_eq!(wait(&mut viz, Duration::from_secs(30), &dir.join("v.log")), 0);
    // The loop goes on without it; stop it.
    std::thread::sleep(Duration::from_millis(300));
    plant.signal(libc::SIGTERM);
    assert_eq!(wait(&mut plant, Duration::from_secs(30), &dir.join("p.log")), 0);
    assert_eq!(wait(&mut controller, Duration::from_secs(30), &dir.join("c.log")), 0);
    assert_accounted(&json(&pj), &json(&cj));
    let v = json(&vj);
    assert!(v["samples_before_join"].as_u64().unwrap() > 0, "it joined mid-run: {v}");
    assert!(v["samples_received"].as_u64().unwrap() > 0, "{v}");
    verify(&rrd);
}

#[test]
fn viz_experiment_records_the_sweeps_and_the_bode_plots() {
    let dir = scratch("viz-experiment");
    let passive = dir.join("passive.json");
    let linear = dir.join("linear.json");
    let out = Command::new(bin("hil"))
        .args([
            "experiment",
            "passive",
            "--freqs",
            "5,20",
            "--out",
            dir.join("p").to_str().unwrap(),
            "--json",
            passive.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = Command::new(bin("plant")).args(["linear", "--json", linear.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success());
    let margin = dir.join("margin.json");
    let out = Command::new(bin("hil"))
        .args(["margin", "--delay-ms", "0,12", "--periods", "40", "--measure-periods", "10", "--rate-hz", "2000"])
        .args(["--out", dir.join("m").to_str().unwrap(), "--json", margin.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rrd = dir.join("experiments.rrd");
    let files = [&passive, &linear, &margin].map(|p| p.to_str().unwrap().to_string());
    let out = Command::new(bin("viz"))
        .arg("experiment")
        .args(files)
        .args(["--save", rrd.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    verify(&rrd);
    let printed = entities(&rrd);
    for path in [
        "passive/rms_kN_per_mm",
        "bode/torque/eq6_compliant_Nm_per_m",
        "bode/force/eq7_compliant_N_per_m",
        "margin/delay_ms/20Hz/fundamental_reduction_dB",
        "margin/delay_ms/20Hz/converged",
    ] {
        assert!(printed.contains(path), "{path} not in the recording");
    }
    // A field renamed on the writer's side is an error naming it (exit 2), not an empty plot.
    for (file, from, to) in
        [(&passive, "apparent_stiffness_rms_kn_per_mm", "rms_kn_per_mm"), (&margin, "converged", "did_converge")]
    {
        let renamed = dir.join("renamed.json");
        std::fs::write(&renamed, std::fs::read_to_string(file).unwrap().replace(from, to)).unwrap();
        let out = Command::new(bin("viz"))
            .args(["experiment", renamed.to_str().unwrap(), "--save", dir.join("r.rrd").to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(from) && err.contains("missing field") && err.trim().lines().count() == 1, "{err}");
    }
}

#[test]
fn viz_periods_records_a_window_of_the_period_log_in_an_rrd_rerun_accepts() {
    let dir = scratch("viz-periods");
    let (code, text) =
        hil(&["run", "--lockstep", "--duration-s", "1", "--viz", "none", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let rrd = dir.join("window.rrd");
    let args = bridge_runtime::cli::viz::PeriodsArgs {
        periods: dir.join(bridge_runtime::periods::PeriodRecord::FILE),
        from_s: Some(0.2),
        to_s: Some(0.8),
        spring_n_per_m: plant::Params::table3().flex_plate.stiffness_n_per_m,
        sink: bridge_runtime::cli::viz::SinkArgs {
            save: Some(rrd.clone()),
            ..bridge_runtime::cli::viz::SinkArgs::default()
        },
    };
    let out = Command::new(bin("viz")).args(args.to_args().unwrap()).output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{said}{}", String::from_utf8_lossy(&out.stderr));
    // 20 Hz: the periods ending in 0.2 s to 0.8 s.
    assert!(said.contains("viz: 12 periods of"), "{said}");
    verify(&rrd);
    let e = entities(&rrd);
    for path in [
        "periods/force/plate_kX_N",
        "periods/force/net_fundamental_N",
        "periods/torque/peak_Nm",
        "periods/ticks/safe_state",
    ] {
        assert!(e.contains(path), "{path} not in:\n{e}");
    }
}
