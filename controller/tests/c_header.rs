//! `controller/include/resonant_eha.h` has the Rust layout: a C program built from it prints every
//! size, alignment, offset, flag and type name the Rust layout has, and each is compared with
//! bridge's (a key the header lacks fails to compile).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod cc;
mod layout;

use std::path::Path;

/// The C statement printing one key of the Rust layout, named as the header names it.
fn statement(key: &str) -> String {
    let (group, member) = key.split_once('.').unwrap();
    let snake = snake_case(group);
    match group {
        "SensorFlags" | "CommandFlags" => {
            let prefix = snake.trim_end_matches("_flags").to_uppercase();
            format!("printf(\"{key} %u\\n\", RESONANT_EHA_{prefix}_{member});")
        }
        _ if member == "type_name" => {
            format!("printf(\"{key} %s\\n\", RESONANT_EHA_{}_TYPE_NAME);", snake.to_uppercase())
        }
        _ => cc::layout_statement(key, &format!("resonant_eha_{snake}")),
    }
}

fn snake_case(camel: &str) -> String {
    let mut out = String::new();
    for (i, c) in camel.chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(c.to_ascii_lowercase());
    }
    out
}

#[test]
fn the_c_header_has_the_rust_layout() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("c-header-{}", std::process::id()));
    let include = Path::new(env!("CARGO_MANIFEST_DIR")).join("include");
    let statements: Vec<String> = layout::rust_layout().keys().map(|k| statement(k)).collect();
    let source = cc::program(&statements);
    for std in ["-std=c11", "-std=c17"] {
        let out = cc::compile_and_run(&dir, &include, &source, std);
        layout::assert_same("the C header", &layout::parse(&out));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
