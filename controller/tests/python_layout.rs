//! The Python package's ctypes mirror (`controller/python/resonant_eha`) has the Rust layout: it
//! prints every size, alignment, offset, flag and type name it declares, and each is compared
//! with bridge's. Needs `python3` only (the mirror imports nothing but ctypes).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod layout;

use std::path::Path;
use std::process::Command;

const SNIPPET: &str = r#"
from resonant_eha import CommandFlags, SensorFlags, layout
for t, d in layout().items():
    for k in ("size", "align", "type_name"):
        if k in d and not (t == "Channels" and k != "size"):
            print(f"{t}.{k} {d[k]}")
    for field, offset in d["offsets"].items():
        print(f"{t}.{field} {offset}")
for cls in (SensorFlags, CommandFlags):
    for name in dir(cls):
        if name.isupper():
            print(f"{cls.__name__}.{name} {getattr(cls, name)}")
"#;

#[test]
fn the_python_mirror_has_the_rust_layout() {
    let package = Path::new(env!("CARGO_MANIFEST_DIR")).join("python");
    let out = Command::new("python3")
        .args(["-c", SNIPPET])
        .env("PYTHONPATH", &package)
        // Imported from the source tree: no __pycache__ written into it.
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .expect("python3 is needed for the Python mirror's layout test");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    layout::assert_same("the Python mirror", &layout::parse(&String::from_utf8_lossy(&out.stdout)));
}
