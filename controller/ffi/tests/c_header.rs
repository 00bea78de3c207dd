//! The runner's types in `controller/include/resonant_eha.h` have this crate's layout: a C
//! program built from the header prints each size, alignment and offset, compared with Rust's.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

use std::mem::{align_of, offset_of, size_of};
use std::path::Path;
use std::process::Command;

use resonant_eha::{ResonantEhaDemand, ResonantEhaLaw, ResonantEhaParam};

const PROGRAM: &str = r#"
#include <stdalign.h>
#include <stddef.h>
#include <stdio.h>
#include "resonant_eha.h"

#define OFF(T, f) printf(#T "." #f " %zu\n", offsetof(T, f))

int main(void) {
    printf("resonant_eha_demand.size %zu\nresonant_eha_demand.align %zu\n", sizeof(resonant_eha_demand), alignof(resonant_eha_demand));
    OFF(resonant_eha_demand, torque_nm);
    OFF(resonant_eha_demand, flags);
    OFF(resonant_eha_demand, reserved);
    printf("resonant_eha_law.size %zu\nresonant_eha_law.align %zu\n", sizeof(resonant_eha_law), alignof(resonant_eha_law));
    OFF(resonant_eha_law, name);
    OFF(resonant_eha_law, state);
    OFF(resonant_eha_law, step);
    OFF(resonant_eha_law, on_run_start);
    OFF(resonant_eha_law, on_run_end);
    printf("resonant_eha_param.size %zu\nresonant_eha_param.align %zu\n", sizeof(resonant_eha_param), alignof(resonant_eha_param));
    OFF(resonant_eha_param, name);
    OFF(resonant_eha_param, unit);
    OFF(resonant_eha_param, value);
    OFF(resonant_eha_param, min);
    OFF(resonant_eha_param, max);
    OFF(resonant_eha_param, below);
    OFF(resonant_eha_param, reserved);
    return 0;
}
"#;

fn rust_layout() -> Vec<String> {
    let d = "resonant_eha_demand";
    let l = "resonant_eha_law";
    let p = "resonant_eha_param";
    [
        (format!("{d}.size"), size_of::<ResonantEhaDemand>()),
        (format!("{d}.align"), align_of::<ResonantEhaDemand>()),
        (format!("{d}.torque_nm"), offset_of!(ResonantEhaDemand, torque_nm)),
        (format!("{d}.flags"), offset_of!(ResonantEhaDemand, flags)),
        (format!("{d}.reserved"), offset_of!(ResonantEhaDemand, reserved)),
        (format!("{l}.size"), size_of::<ResonantEhaLaw>()),
        (format!("{l}.align"), align_of::<ResonantEhaLaw>()),
        (format!("{l}.name"), offset_of!(ResonantEhaLaw, name)),
        (format!("{l}.state"), offset_of!(ResonantEhaLaw, state)),
        (format!("{l}.step"), offset_of!(ResonantEhaLaw, step)),
        (format!("{l}.on_run_start"), offset_of!(ResonantEhaLaw, on_run_start)),
        (format!("{l}.on_run_end"), offset_of!(ResonantEhaLaw, on_run_end)),
        (format!("{p}.size"), size_of::<ResonantEhaParam>()),
        (format!("{p}.align"), align_of::<ResonantEhaParam>()),
        (format!("{p}.name"), offset_of!(ResonantEhaParam, name)),
        (format!("{p}.unit"), offset_of!(ResonantEhaParam, unit)),
        (format!("{p}.value"), offset_of!(ResonantEhaParam, value)),
        (format!("{p}.min"), offset_of!(ResonantEhaParam, min)),
        (format!("{p}.max"), offset_of!(ResonantEhaParam, max)),
        (format!("{p}.below"), offset_of!(ResonantEhaParam, below)),
        (format!("{p}.reserved"), offset_of!(ResonantEhaParam, reserved)),
    ]
    .into_iter()
    .map(|(k, v)| format!("{k} {v}"))
    .collect()
}

#[test]
fn the_headers_runner_types_have_the_rust_layout() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("ffi-header-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (source, program) = (dir.join("layout.c"), dir.join("layout"));
    std::fs::write(&source, PROGRAM).unwrap();
    let include = Path::new(env!("CARGO_MANIFEST_DIR")).join("../include");
    let out = Command::new("cc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I"])
        .arg(&include)
        .arg(&source)
        .arg("-o")
        .arg(&program)
        .output()
        .expect("a C compiler, `cc`");
    assert!(out.status.success(), "cc: {}", String::from_utf8_lossy(&out.stderr));
    let run = Command::new(&program).output().unwrap();
    let c: Vec<String> = String::from_utf8_lossy(&run.stdout).lines().map(str::to_string).collect();
    assert_eq!(c, rust_layout());
    let _ = std::fs::remove_dir_all(&dir);
}
