//! The `controller` binary: bad input is one line and exit status 2, a runtime failure 1.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use std::process::Command;

fn controller(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_controller")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn bad_flags_give_one_line_and_status_2() {
    for args in [
        &["run", "--mode", "sine", "--torque-amplitude-nm", "nan"][..],
        &["run", "--mode", "sine", "--freq-hz", "0"][..],
        &["run", "--mode", "sine", "--torque-freq-hz", "-1"][..],
        &["run", "--namespace", "no/slashes"][..],
        &["run", "--wait", "sometimes"][..],
        &["run", "--mode", "psychic"][..],
        &["run", "--gain", "1.5"][..],
        &["run", "--mode", "adaptive", "--mean-torque-nm", "3"][..],
        &["run", "--bogus"][..],
        &["run", "--fmu", "/nonexistent/law.fmu"][..],
        &["run", "--fmu", "/nonexistent/law.fmu", "--mode", "passive"][..],
        &["run", "--fmu-map", "m.toml"][..],
        &["run", "--fmu-param", "k"][..],
        &["run", "--fmu", "x.fmu", "--fmu-map", "/nonexistent/m.toml"][..],
    ] {
        let (code, stderr) = controller(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(stderr.starts_with("controller: error: "), "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    }
}

#[test]
fn an_unwritable_out_is_bad_input_found_before_the_run() {
    // The histogram folder cannot be made (its parent is a file): refused at once (it used to
    // be found after the run, as a runtime failure with status 1).
    let file = std::env::temp_dir().join(format!("controller-cli-{}", std::process::id()));
    std::fs::write(&file, "not a folder").unwrap();
    let out = file.join("hgrm");
    let (code, stderr) = controller(&["run", "--out", out.to_str().unwrap()]);
    let _ = std::fs::remove_file(&file);
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
}
