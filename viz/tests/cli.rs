//! The `viz` binary: bad input is one line and exit status 2, a runtime failure 1.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use std::process::Command;

fn viz(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_viz")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn bad_flags_give_one_line_and_status_2() {
    for args in [
        &["--display-hz", "0", "--save", "/tmp/x.rrd"][..],
        &["--namespace", "a/b", "--save", "/tmp/x.rrd"][..],
        &["--save", "/tmp/x.rrd", "--spawn"][..],
        &["--priority", "high", "--save", "/tmp/x.rrd"][..],
        &["--bogus"][..],
        &["experiment", "/nonexistent.json", "--save", "/tmp/x.rrd"][..],
    ] {
        let (code, stderr) = viz(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(stderr.starts_with("viz: error: "), "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    }
}

#[test]
fn an_unwritable_recording_is_bad_input_found_before_the_run() {
    // The recording cannot be created (its folder is a file): refused at once (it used to be
    // found when the recording was opened, as a runtime failure with status 1).
    let file = std::env::temp_dir().join(format!("viz-cli-{}", std::process::id()));
    std::fs::write(&file, "not a folder").unwrap();
    let rrd = file.join("x.rrd");
    let (code, stderr) = viz(&["--save", rrd.to_str().unwrap(), "--duration-s", "0.1"]);
    let _ = std::fs::remove_file(&file);
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
}
