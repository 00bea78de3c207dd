//! The runner's types in `controller/include/resonant_eha.h` have this crate's layout: a C
//! program built from the header prints each size, alignment and offset Rust has, compared
//! with Rust's (a field the header lacks fails to compile).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

#[path = "../../tests/cc/mod.rs"]
mod cc;

use std::mem::{align_of, offset_of, size_of};
use std::path::Path;

use resonant_eha::{ResonantEhaDemand, ResonantEhaLaw, ResonantEhaParam};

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
    let include = Path::new(env!("CARGO_MANIFEST_DIR")).join("../include");
    let ours = rust_layout();
    let statements: Vec<String> = ours
        .iter()
        .filter_map(|line| line.split_once(' '))
        .map(|(key, _)| cc::layout_statement(key, key.split_once('.').map_or(key, |(t, _)| t)))
        .collect();
    let out = cc::compile_and_run(&dir, &include, &cc::program(&statements), "-std=c11");
    let c: Vec<String> = out.lines().map(str::to_string).collect();
    assert_eq!(c, ours);
    let _ = std::fs::remove_dir_all(&dir);
}
