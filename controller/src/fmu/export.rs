//! `controller export-fmu`: our adaptive law as an FMI 3.0 co-simulation FMU. The FMU's library
//! is the `controller-fmu` crate (`controller/fmu`), built beside this binary; the export stages
//! it as the FMU lays it out, bakes the flags' numbers into its resources, asks the staged
//! library for its model description (so that the description's start values are the library's
//! own) and zips the three.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::{ModeArgs, ModeName};

/// The FMU's `modelIdentifier`, its library's name (`controller/fmu/Cargo.toml`'s `[lib]`).
pub const MODEL_IDENTIFIER: &str = "resonant_eha_adaptive";
/// The library's function that writes the model description.
pub const DESCRIPTION_SYMBOL: &[u8] = b"resonant_eha_fmu_model_description";
/// The baked start values, in the FMU's `resources/`: the export's [`ModeArgs`] as TOML.
pub const BAKED_FILE: &str = "adaptive.toml";
/// The largest model description taken from the library, bytes.
const MAX_DESCRIPTION_BYTES: usize = 1 << 20;

/// Why the FMU could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The FMU's library is not built beside this binary.
    #[error(
        "the FMU's library lib{MODEL_IDENTIFIER}.so is not built in {}: `cargo build --release -p controller-fmu` builds it (`cargo build -p controller-fmu` beside a debug build)",
        dir.display()
    )]
    NotBuilt {
        /// Where it was looked for.
        dir: PathBuf,
    },
    /// The flags do not make an adaptive law.
    #[error("{0}")]
    Flags(String),
    /// The library refused, or gave no description.
    #[error("the FMU's library {}: {why}", library.display())]
    Library {
        /// The library.
        library: PathBuf,
        /// Why.
        why: String,
    },
    /// A file could not be written.
    #[error("{}: {why}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        why: std::io::Error,
    },
}

/// The FMU's platform folder for this machine (FMI 3.0: `<arch>-<os>`).
pub fn platform() -> String {
    format!("{}-{}", std::env::consts::ARCH, std::env::consts::OS)
}

/// The library beside `exe`: in its folder (`cargo build`) or its `deps/` (`cargo test`).
pub fn library_beside(exe: &Path) -> Result<PathBuf, ExportError> {
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    let file = format!("lib{MODEL_IDENTIFIER}.so");
    [dir.join(&file), dir.join("deps").join(&file)]
        .into_iter()
        .find(|p| p.is_file())
        .ok_or(ExportError::NotBuilt { dir })
}

/// Writes the FMU of `library` to `out`, `mode`'s numbers baked in as the start values.
pub fn export(library: &Path, mode: &ModeArgs, out: &Path) -> Result<(), ExportError> {
    check_flags(mode)?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |why| ExportError::Io { path, why }
    };
    let stage = tempfile::tempdir().map_err(io(&std::env::temp_dir()))?;
    let so = stage.path().join("binaries").join(platform()).join(format!("{MODEL_IDENTIFIER}.so"));
    let baked = stage.path().join("resources").join(BAKED_FILE);
    for dir in [so.parent(), baked.parent()].into_iter().flatten() {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    std::fs::copy(library, &so).map_err(io(&so))?;
    let toml = toml::to_string(mode).map_err(|e| ExportError::Flags(e.to_string()))?;
    std::fs::write(&baked, &toml).map_err(io(&baked))?;
    let xml = description(&so)?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    let files: [(String, Vec<u8>); 3] = [
        ("modelDescription.xml".into(), xml.into_bytes()),
        (format!("binaries/{}/{MODEL_IDENTIFIER}.so", platform()), std::fs::read(&so).map_err(io(&so))?),
        (format!("resources/{BAKED_FILE}"), toml.into_bytes()),
    ];
    write_zip(out, &files).map_err(io(out))
}

/// The adaptive law's flags only: another mode, or sine's numbers, are refused.
fn check_flags(mode: &ModeArgs) -> Result<(), ExportError> {
    if mode.mode.is_some_and(|m| m != ModeName::Adaptive) {
        return Err(ExportError::Flags("--mode: the FMU is the adaptive law (give no --mode, or adaptive)".into()));
    }
    if mode.torque_amplitude_nm.is_some() || mode.torque_phase_deg.is_some() {
        return Err(ExportError::Flags(
            "--torque-amplitude-nm and --torque-phase-deg are sine's, not the FMU's".into(),
        ));
    }
    mode.mode(ModeName::Adaptive, 0.0).map(|_| ()).map_err(|e| ExportError::Flags(e.to_string()))
}

/// The model description the library at `so` writes.
fn description(so: &Path) -> Result<String, ExportError> {
    let bad = |why: String| ExportError::Library { library: so.to_path_buf(), why };
    // SAFETY: the library is ours (controller/fmu), built with this binary; loading it runs no
    // code of its own beyond Rust's runtime set-up.
    let lib = unsafe { libloading::Library::new(so) }.map_err(|e| bad(e.to_string()))?;
    type Describe = unsafe extern "C" fn(*mut u8, usize) -> usize;
    // SAFETY: the symbol is `resonant_eha_fmu_model_description`, of this signature.
    let describe = unsafe { lib.get::<Describe>(DESCRIPTION_SYMBOL) }.map_err(|e| bad(e.to_string()))?;
    // SAFETY: a null buffer of no bytes: only the length is asked.
    let len = unsafe { describe(std::ptr::null_mut(), 0) };
    if len == 0 || len > MAX_DESCRIPTION_BYTES {
        return Err(bad(format!("a model description of {len} bytes")));
    }
    let mut buf = vec![0u8; len];
    // SAFETY: `buf` holds `len` writable bytes.
    let wrote = unsafe { describe(buf.as_mut_ptr(), buf.len()) };
    if wrote != len {
        return Err(bad(format!("a model description of {wrote} bytes, then {len}")));
    }
    String::from_utf8(buf).map_err(|e| bad(e.to_string()))
}

/// The zip of `files` at `out`, written beside it first so that a failure leaves no half FMU.
fn write_zip(out: &Path, files: &[(String, Vec<u8>)]) -> std::io::Result<()> {
    let part = out.with_extension("fmu.part");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&part)?);
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes) in files {
        zip.start_file(name.as_str(), options).map_err(std::io::Error::other)?;
        zip.write_all(bytes)?;
    }
    zip.finish().map_err(std::io::Error::other)?;
    std::fs::rename(&part, out)
}
