//! Every input bounded (issue #23): a number out of its range is refused where it enters, in
//! one line with exit status 2, before anything is allocated or waited for.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::Duration;

use common::*;

/// Runs `bin args`, which must end by itself (bounded: killed and failed after 10 s); its exit
/// code and output.
fn refused(bin: &str, args: &[&str]) -> (i32, String) {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = scratch(&format!("bounds-{bin}-{n}"));
    let log = dir.join("out.log");
    let mut child = spawn(bin, args, &log);
    let code = wait(&mut child, Duration::from_secs(10), &log);
    (code, std::fs::read_to_string(&log).unwrap())
}

#[test]
fn times_and_frequencies_out_of_range_are_one_line_and_exit_2() {
    let cases: &[(&str, &[&str], &str)] = &[
        ("plant", &["run", "--lockstep-timeout-s", "1e11"], "--lockstep-timeout-s"),
        ("plant", &["run", "--freq-hz", "1e-16"], "--freq-hz"),
        ("plant", &["run", "--step-to-hz", "21", "--step-at-s", "1e300"], "--step-at-s"),
        ("plant", &["simulate", "--settle-s", "1e300"], "--settle-s"),
        ("plant", &["simulate", "--freq-hz", "1e-16"], "--freq-hz"),
        ("hil", &["experiment", "passive", "--freqs", "20", "--settle-s", "1e20"], "--settle-s"),
        ("hil", &["experiment", "passive", "--freqs", "1e-9"], "--freqs"),
        ("hil", &["margin", "--delay-ms", "1", "--freq-hz", "1e-19"], "--freq-hz"),
        ("hil", &["run", "--settle-s", "1e300"], "--settle-s"),
    ];
    for (bin, args, flag) in cases {
        let (code, text) = refused(bin, args);
        assert_eq!(code, 2, "{bin} {args:?}: {text}");
        assert!(text.contains(flag) && text.trim().lines().count() == 1, "{bin} {args:?}: {text}");
    }
}

#[test]
fn a_tick_log_longer_than_its_bound_is_refused_before_it_is_allocated() {
    let dir = scratch("bounds-tick-log");
    let out = dir.to_str().unwrap();
    for duration in ["1e7", "1400"] {
        let args = ["run", "--duration-s", duration, "--rate-hz", "100000", "--tick-log", "--out", out];
        let (code, text) = refused("plant", &args);
        assert_eq!(code, 2, "{text}");
        assert!(text.contains("--tick-log holds at most") && text.trim().lines().count() == 1, "{text}");
    }
}

#[test]
fn files_out_of_their_bounds_are_one_line_and_exit_2() {
    let dir = scratch("bounds-files");
    let file = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let stiff = file("stiff.toml", "[fluid]\nbulk_modulus_pa = 1e300\n".into());
    let wide =
        file("wide.toml", "[sensors.p1_pa]\nquantisation_bits = 12\nquantisation_range = [-1e308, 1e308]\n".into());
    let stalls = file("stalls.toml", "[[stall]]\nat_s = 1.0\nduration_s = 0.1\n".repeat(65));
    let jitter = file("jitter.toml", "[command]\njitter_hgrm = \"/dev/zero\"\n".into());
    let cases: Vec<(&str, Vec<&str>, &str)> = vec![
        ("plant", vec!["run", "--config", &stiff], "too stiff"),
        ("plant", vec!["simulate", "--config", &stiff], "too stiff"),
        ("plant", vec!["run", "--faults", &wide], "quantisation_range"),
        ("plant", vec!["run", "--faults", &stalls], "at most 64 entries"),
        ("plant", vec!["run", "--faults", &jitter], "larger than"),
        ("plant", vec!["run", "--config", "/dev/zero"], "larger than"),
        ("hil", vec!["run", "--faults", &stalls], "at most 64 entries"),
    ];
    for (bin, args, what) in cases {
        let (code, text) = refused(bin, &args);
        assert_eq!(code, 2, "{bin} {args:?}: {text}");
        assert!(text.contains(what) && text.trim().lines().count() == 1, "{bin} {args:?}: {text}");
    }
}

#[test]
fn an_unwritable_out_or_summary_is_found_before_the_run() {
    let dir = scratch("bounds-out");
    // A file where a folder must be: even root cannot write under it.
    let file = dir.join("a-file");
    std::fs::write(&file, "").unwrap();
    let under = |name: &str| file.join(name).to_str().unwrap().to_string();
    let (out, summary) = (under("run"), under("summary.json"));
    let cases: Vec<(&str, Vec<&str>)> = vec![
        ("plant", vec!["run", "--out", &out]),
        ("plant", vec!["run", "--summary", &summary]),
        ("controller", vec!["run", "--summary", &summary]),
        ("controller", vec!["run", "--out", &out]),
        ("viz", vec!["--summary", &summary, "--save", &out]),
    ];
    for (bin, args) in cases {
        let (code, text) = refused(bin, &args);
        assert_eq!(code, 2, "{bin} {args:?}: {text}");
        assert!(text.contains(file.to_str().unwrap()) && text.trim().lines().count() == 1, "{bin} {args:?}: {text}");
    }
}

#[test]
fn a_summary_that_cannot_be_written_at_the_end_goes_to_stderr_and_leaves_no_temporary_file() {
    let dir = scratch("bounds-late");
    let ns = namespace("late");
    let path = |name: &str| dir.join(format!("{name}.json"));
    let arg = |name: &str| path(name).to_str().unwrap().to_string();
    let (p, c, v) = (arg("plant"), arg("controller"), arg("viz"));
    let rrd = dir.join("viz.rrd");
    let plant_log = dir.join("plant.log");
    let mut plant = spawn(
        "plant",
        &["run", "--namespace", &ns, "--rate-hz", "1000", "--duration-s", "4", "--summary", &p],
        &plant_log,
    );
    let mut controller = spawn(
        "controller",
        &["run", "--namespace", &ns, "--on-plant-end", "exit", "--summary", &c],
        &dir.join("c.log"),
    );
    let vargs = ["--namespace", &ns, "--exit-on-end", "--save", rrd.to_str().unwrap(), "--summary", &v];
    let mut viz = spawn("viz", &vargs, &dir.join("v.log"));
    wait_for_text(&plant_log, "a controller answered", 0, Duration::from_secs(60));
    // The folders were writable at the start (checked); now a folder, not empty, stands where each
    // summary goes: its temporary file is written, its rename fails.
    for name in ["plant", "controller", "viz"] {
        std::fs::create_dir(path(name)).unwrap();
        std::fs::write(path(name).join("in-the-way"), "").unwrap();
    }
    let runs = [(&mut plant, "plant.log", "\"cycles\""), (&mut controller, "c.log", "\"samples_received\"")];
    for (child, log, key) in runs.into_iter().chain([(&mut viz, "v.log", "\"samples_received\"")]) {
        let log = dir.join(log);
        assert_eq!(wait(child, Duration::from_secs(60), &log), 1, "{}", std::fs::read_to_string(&log).unwrap());
        let text = std::fs::read_to_string(&log).unwrap();
        let told = text.find("the summary could not be written").unwrap_or_else(|| panic!("{text}"));
        assert!(text[told..].contains(key), "the summary is not on stderr:\n{text}");
    }
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok()).map(|e| e.file_name()).collect();
    assert!(!left.iter().any(|f| f.to_string_lossy().contains(".tmp-")), "{left:?}");
}
