//! The `viz` binary refuses bad input with one line and exit status 2.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use std::process::Command;

#[test]
fn bad_flags_give_status_2() {
    for args in [
        &["--display-hz", "0", "--save", "/tmp/x.rrd"][..],
        &["--namespace", "a/b", "--save", "/tmp/x.rrd"][..],
        &["--save", "/tmp/x.rrd", "--spawn"][..],
        &["experiment", "/nonexistent.json", "--save", "/tmp/x.rrd"][..],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_viz")).args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}
