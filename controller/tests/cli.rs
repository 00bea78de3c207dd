//! The `controller` binary refuses bad input with one line and exit status 2.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use std::process::Command;

#[test]
fn bad_flags_give_one_line_and_status_2() {
    for args in [
        &["run", "--mode", "sine", "--torque-amplitude-nm", "nan"][..],
        &["run", "--mode", "sine", "--freq-hz", "0"][..],
        &["run", "--namespace", "no/slashes"][..],
        &["run", "--wait", "sometimes"][..],
        &["run", "--mode", "psychic"][..],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_controller")).args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        // Flag errors are clap's (an error line and a hint); our own checks print one line.
        assert!(stderr.starts_with("error: ") || stderr.starts_with("controller: error: "), "{stderr}");
        if stderr.starts_with("controller: ") {
            assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        }
    }
}
