//! C and C++ controllers on the runner's C ABI (issue #26), against the real plant: the C
//! example linked with `libresonant_eha.a` at 10 kHz, the C++ example with `libresonant_eha.so`
//! at 1 kHz, both built here with the system's `cc` and `c++`; and a C step that returns NaN,
//! whose demands never reach the plant and are counted.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use hil::recording::Recording;

/// What a Rust static library needs of the system when a C program links it.
const STATIC_LIBS: [&str; 6] = ["-lgcc_s", "-lutil", "-lrt", "-lpthread", "-lm", "-ldl"];

/// The runner's libraries: `cargo build` puts them beside the binaries, `cargo test --workspace`
/// (which builds controller/ffi for its own tests) leaves them in `deps/` there.
fn library(file: &str) -> PathBuf {
    let dir = bin("hil").parent().unwrap().to_path_buf();
    let found = [dir.join(file), dir.join("deps").join(file)].into_iter().find(|p| p.is_file());
    found.unwrap_or_else(|| panic!("{file} is not built in {} (cargo test --workspace builds it)", dir.display()))
}

/// Compiles `source` with `compiler` and `flags` into `out`, warnings as errors.
fn compile(compiler: &str, flags: &[&str], source: &Path, link: &[String], out: &Path) -> PathBuf {
    let include = repo().join("controller/include");
    let status = Command::new(compiler)
        .args(flags)
        .args(["-Wall", "-Wextra", "-Werror", "-pedantic", "-I"])
        .arg(&include)
        .arg(source)
        .args(link)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap_or_else(|e| panic!("{compiler}: {e}"));
    assert!(status.status.success(), "{compiler} {}: {}", source.display(), String::from_utf8_lossy(&status.stderr));
    out.to_path_buf()
}

/// A C program linked with the static library.
fn c_program(source: &Path, out: &Path) -> PathBuf {
    let mut link = vec![library("libresonant_eha.a").display().to_string()];
    link.extend(STATIC_LIBS.iter().map(|l| l.to_string()));
    compile("cc", &["-std=c11"], source, &link, out)
}

/// `hil run` with `args` and the controller `program`, its run folder `dir`; the summary.
fn run(program: &Path, dir: &Path, args: &[&str]) -> serde_json::Value {
    let cmd = program.display().to_string();
    let mut all = vec!["run", "--viz", "none", "--controller-cmd", &cmd, "--out", dir.to_str().unwrap()];
    all.extend(args);
    let (code, text) = hil(&all);
    assert_eq!(code, 0, "{text}");
    let s = json(&dir.join("summary.json"));
    assert_eq!(s["accounting"]["accounted"], true, "{s}");
    assert_accounted(&s["plant"], &s["controller"]);
    s
}

#[test]
fn the_c_example_closes_the_loop_at_10_khz_and_its_main_is_under_30_lines() {
    let source = repo().join("controller/examples/c/friction_compensation.c");
    let text = std::fs::read_to_string(&source).unwrap();
    let main = text.lines().skip_while(|l| !l.starts_with("int main(")).take_while(|l| *l != "}").count() + 1;
    assert!(main < 30, "main is {main} lines");
    let dir = scratch("c-abi-c");
    let program = c_program(&source, &dir.join("c_friction_compensation"));
    let _turn = one_at_a_time();
    let s = run(&program, &dir.join("run"), &["--duration-s", "1"]);
    assert_eq!((s["rate_hz"].as_f64(), s["cycles"].as_u64()), (Some(10_000.0), Some(10_000)), "{s}");
    assert_eq!(s["controller"]["mode"], "c-friction-compensation", "{s}");
    assert_eq!(s["plant"]["rejected_commands"], 0, "{s}");
}

#[test]
fn the_cpp_example_closes_the_loop_at_1_khz_on_the_shared_library() {
    let dir = scratch("c-abi-cpp");
    let lib = library("libresonant_eha.so");
    let lib_dir = lib.parent().unwrap().display().to_string();
    let link = [format!("-L{lib_dir}"), format!("-Wl,-rpath,{lib_dir}"), "-lresonant_eha".to_string()];
    let source = repo().join("controller/examples/c/friction_compensation.cpp");
    let program = compile("c++", &["-std=c++17"], &source, &link, &dir.join("cpp_friction_compensation"));
    let _turn = one_at_a_time();
    let s = run(&program, &dir.join("run"), &["--duration-s", "1", "--rate-hz", "1000"]);
    assert_eq!((s["rate_hz"].as_f64(), s["cycles"].as_u64()), (Some(1000.0), Some(1000)), "{s}");
    assert_eq!(s["controller"]["mode"], "cpp-friction-compensation", "{s}");
    // The class saw the run start and end (its callbacks through the ABI).
    let log = std::fs::read_to_string(dir.join("run/controller.log")).unwrap();
    assert!(log.contains("run 1 ended"), "{log}");
    // Its members are served for live tuning, as the C example's.
    let ns = namespace("cpp-tune");
    let mut waiting = Proc::spawn("cpp", &program, &["--namespace", &ns], &dir.join("alone.log")).unwrap();
    wait_for_text(&dir.join("alone.log"), "waiting for a plant", 0, std::time::Duration::from_secs(20));
    let (code, list) = hil(&["tune", "--namespace", &ns, "list"]);
    let _ = waiting.stop(std::time::Duration::from_secs(5));
    assert_eq!(code, 0, "{list}");
    let names: Vec<&str> = list.lines().filter_map(|l| l.split_whitespace().nth(1)).collect();
    assert_eq!(names, ["mean-torque-nm", "friction-nm-s-per-rad"], "{list}");
}

/// A law that answers NaN to every sample whose number ends in 5, else 1 N·m, and counts the
/// runs it is told of.
const NAN_LAW: &str = r#"
#include <math.h>
#include <stdio.h>
#include "resonant_eha.h"

static int runs;

static resonant_eha_demand step(void *state, const resonant_eha_sensor_sample *s) {
    (void)state;
    resonant_eha_demand d = {s->seq % 10 == 5 ? NAN : 1.0, 0, 0};
    return d;
}

static void started(void *state) { (void)state; ++runs; }
static void ended(void *state) { (void)state; fprintf(stderr, "nan law: run %d ended\n", runs); }

int main(int argc, char **argv) {
    char error[256];
    resonant_eha_law law = {"nan-law", NULL, step, started, ended};
    int status = resonant_eha_serve("nan_law", argc, argv, &law, error, sizeof error);
    if (status != 0) fprintf(stderr, "nan law: status %d: %s\n", status, error);
    return status;
}
"#;

#[test]
fn a_nan_demand_is_never_sent_and_is_counted() {
    let dir = scratch("c-abi-nan");
    let source = dir.join("nan_law.c");
    std::fs::write(&source, NAN_LAW).unwrap();
    let program = c_program(&source, &dir.join("nan_law"));
    let rec = dir.join("run.mcap");
    let s = run(&program, &dir.join("run"), &["--lockstep", "--duration-s", "0.1", "--record", rec.to_str().unwrap()]);
    // Samples 5, 15, ..., 995 of 1000.
    let c = &s["controller"];
    assert_eq!((c["demands_refused"].as_u64(), c["outputs_limited"].as_u64()), (Some(100), Some(100)), "{c}");
    assert_eq!(s["plant"]["rejected_commands"], 0, "no NaN reached the plant: {s}");
    let r = Recording::read(&rec).unwrap();
    assert_eq!(r.commands.len(), 1000);
    for (_, cmd) in &r.commands {
        let refused = cmd.answers_seq % 10 == 5;
        assert_eq!(cmd.torque_demand_nm, 1.0, "the last torque held: {cmd:?}");
        assert_eq!(cmd.flags & bridge::command_flags::OUTPUT_LIMITED != 0, refused, "{cmd:?}");
    }
    let log = std::fs::read_to_string(dir.join("run/controller.log")).unwrap();
    assert!(log.contains("nan law: run 1 ended"), "{log}");
    // A bad flag is status 2, its message back in the caller's buffer.
    let out = Command::new(&program).arg("--wait").arg("nap").output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("nan law: status 2:") && stderr.contains("nap"), "{stderr}");
}

#[test]
fn the_c_examples_parameters_change_at_a_named_tick_through_hil_tune() {
    let dir = scratch("c-abi-tune");
    let source = repo().join("controller/examples/c/friction_compensation.c");
    let program = c_program(&source, &dir.join("c_friction_compensation"));
    let _turn = one_at_a_time();
    let ns = namespace("c-tune");
    let summary = dir.join("controller.json");
    let args = ["--namespace", &ns, "--on-plant-end", "exit", "--summary", summary.to_str().unwrap()];
    let mut controller = Proc::spawn("c_friction_compensation", &program, &args, &dir.join("c.log")).unwrap();
    wait_for_text(&dir.join("c.log"), "waiting for a plant", 0, std::time::Duration::from_secs(20));
    let (code, list) = hil(&["tune", "--namespace", &ns, "list"]);
    assert_eq!(code, 0, "{list}");
    let row: Vec<&str> = list.lines().find(|l| l.contains("friction")).unwrap_or_default().split_whitespace().collect();
    assert_eq!(row, ["controller", "friction-nm-s-per-rad", "0.002", "N*m*s/rad", "[0,", "0.1]"], "{list}");
    let (code, said) = hil(&["tune", "--namespace", &ns, "set", "friction-nm-s-per-rad=0.5"]);
    assert_eq!((code, said.contains("must be within [0, 0.1]")), (2, true), "{said}");
    let tune = ["tune", "--namespace", &ns, "--timeout-s", "30", "set", "friction-nm-s-per-rad=0", "--at-tick", "100"];
    let mut tuner = spawn("hil", &tune, &dir.join("tune.log"));
    std::thread::sleep(std::time::Duration::from_millis(300));
    let rec = dir.join("run.mcap");
    let plant = format!("run --namespace {ns} --lockstep --duration-s 0.2 --rate-hz 1000 --record {}", rec.display());
    let mut plant = spawn("plant", &plant.split_whitespace().collect::<Vec<_>>(), &dir.join("p.log"));
    assert_eq!(plant.wait().unwrap().code(), Some(0));
    assert_eq!((controller.wait().unwrap().code(), tuner.wait().unwrap().code()), (Some(0), Some(0)));
    let told = std::fs::read_to_string(dir.join("tune.log")).unwrap();
    assert!(told.contains("friction-nm-s-per-rad = 0 (was 0.002) from tick 100 (controller)"), "{told}");
    let c = json(&summary);
    assert_eq!((&c["parameter_changes"][0]["tick"], &c["parameter_changes"][0]["at_tick"]), (&100.into(), &100.into()));
    // From sample 100 on, the law's friction term is gone: the preload alone, exactly.
    let r = Recording::read(&rec).unwrap();
    let (before, after): (Vec<&bridge::Command>, Vec<_>) =
        r.commands.iter().map(|(_, c)| c).partition(|c| c.answers_seq < 100);
    assert!(before.iter().skip(1).any(|c| c.torque_demand_nm != 1.0), "the friction term never showed");
    let changed: Vec<_> = after.iter().filter(|c| c.torque_demand_nm != 1.0).take(3).collect();
    assert!(after.len() == 100 && changed.is_empty(), "{} commands after, e.g. {changed:?}", after.len());
}
