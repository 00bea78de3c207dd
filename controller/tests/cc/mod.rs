//! Builds a C program against `controller/include` and runs it: the C side of the layout tests
//! (this crate's and `controller-ffi`'s, which includes this file by path).

use std::path::Path;
use std::process::Command;

/// A program including `resonant_eha.h` whose `main` runs `statements`, each printing one
/// `key value` line.
pub fn program(statements: &[String]) -> String {
    let mut text = String::from(
        "#include <stdalign.h>\n#include <stddef.h>\n#include <stdio.h>\n#include \"resonant_eha.h\"\n\nint main(void) {\n",
    );
    for s in statements {
        text.push_str("    ");
        text.push_str(s);
        text.push('\n');
    }
    text.push_str("    return 0;\n}\n");
    text
}

/// `key` printed as `T`'s size (`.size`), alignment (`.align`) or field offset (any other key).
pub fn layout_statement(key: &str, c_type: &str) -> String {
    let member = key.rsplit_once('.').map_or(key, |(_, m)| m);
    match member {
        "size" => format!("printf(\"{key} %zu\\n\", sizeof({c_type}));"),
        "align" => format!("printf(\"{key} %zu\\n\", alignof({c_type}));"),
        field => format!("printf(\"{key} %zu\\n\", offsetof({c_type}, {field}));"),
    }
}

/// Compiles `source` with `cc -std -I include` (warnings are errors) in `dir`, runs it and gives
/// its output.
pub fn compile_and_run(dir: &Path, include: &Path, source: &str, std: &str) -> String {
    std::fs::create_dir_all(dir).unwrap();
    let (file, exe) = (dir.join("layout.c"), dir.join("layout"));
    std::fs::write(&file, source).unwrap();
    let out = Command::new("cc")
        .args([std, "-Wall", "-Wextra", "-Werror", "-pedantic", "-I"])
        .arg(include)
        .arg(&file)
        .arg("-o")
        .arg(&exe)
        .output()
        .expect("a C compiler, `cc`");
    assert!(out.status.success(), "cc {std}: {}\n{source}", String::from_utf8_lossy(&out.stderr));
    let run = Command::new(&exe).output().unwrap();
    assert!(run.status.success());
    String::from_utf8_lossy(&run.stdout).into_owned()
}
