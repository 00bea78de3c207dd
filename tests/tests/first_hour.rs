//! A newcomer's first hour (issue #39): a peer that cannot start is named at once, as the cause,
//! in its own words; `hil` without a subcommand is one line.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::time::{Duration, Instant};

use common::*;

/// `hil ARGS` with `env`: exit code, output, and how long it took.
fn timed_hil(args: &[&str], env: &[(&str, &std::ffi::OsStr)]) -> (i32, String, Duration) {
    let start = Instant::now();
    let out = std::process::Command::new(bin("hil")).args(args).envs(env.iter().copied()).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.code().unwrap_or(-1), text, start.elapsed())
}

#[test]
fn a_controller_command_that_cannot_start_is_named_at_once_and_the_plant_is_not_blamed() {
    let _turn = one_at_a_time();
    let dir = scratch("first-hour-ctrl");
    let out = dir.join("run");
    let args = [
        "run",
        "--controller-cmd",
        "/nonexistent/ctrl",
        "--duration-s",
        "1",
        "--viz",
        "none",
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, text, took) = timed_hil(&args, &[]);
    // It used to wait for the plant's 30 s start timeout, then blame the plant.
    assert!(took < Duration::from_secs(2), "took {took:?}: {text}");
    assert_eq!(code, 2, "{text}");
    let last = text.trim_end().lines().last().unwrap_or_default();
    assert!(last.contains("controller under test exited 127 before joining") && last.contains("not found"), "{text}");
    assert!(!text.contains("the plant failed"), "{text}");
}

#[test]
fn viz_that_cannot_spawn_a_viewer_ends_the_run_at_once_naming_the_install() {
    let _turn = one_at_a_time();
    let dir = scratch("first-hour-viz");
    let out = dir.join("run");
    // A PATH with no `rerun` on it (hil finds its own binaries beside itself).
    let args = ["run", "--viz", "spawn", "--duration-s", "1", "--out", out.to_str().unwrap()];
    let (code, text, took) = timed_hil(&args, &[("PATH", dir.as_os_str())]);
    assert!(took < Duration::from_secs(2), "took {took:?}: {text}");
    assert_ne!(code, 0, "{text}");
    let last = text.trim_end().lines().last().unwrap_or_default();
    assert!(last.contains("viz exited") && last.contains("pip install rerun-sdk"), "{text}");
}

#[test]
fn hil_or_hil_tune_without_a_subcommand_is_one_line_and_exit_2() {
    for (args, choices) in [(&[][..], "run, "), (&["tune"][..], "list, ")] {
        let (code, text, _) = timed_hil(args, &[]);
        assert_eq!((code, text.trim_end().lines().count()), (2, 1), "{text}");
        assert!(text.contains("a subcommand is needed") && text.contains(choices), "{text}");
    }
}
