//! The FMUs the bench exports (`controller export-fmu`, `plant export-fmu`): each FMU's library
//! is a crate of ours built beside the binary; the export stages it as an FMU lays it out, writes
//! its resources beside it, asks the staged library for its model description (one C function,
//! so that the description is made by the code it describes) and zips them. The library, loaded
//! from the unpacked FMU by an importer, finds its resources from where it was loaded.

use std::io::Write;
use std::path::{Path, PathBuf};

/// An FMU library of ours.
#[derive(Debug, Clone, Copy)]
pub struct FmuLibrary {
    /// Its `modelIdentifier`: the library's name (its crate's `[lib]` name).
    pub model_identifier: &'static str,
    /// Its crate's package, which `cargo build -p` builds.
    pub package: &'static str,
    /// Its C function `fn(buf: *mut u8, cap: usize) -> usize` that writes the model description
    /// into `buf` (only where it fits) and returns its length (0: none could be made).
    pub description_symbol: &'static [u8],
    /// The file of start values the export bakes into the FMU's `resources/`.
    pub baked_file: &'static str,
}

/// The largest model description taken from a library, bytes.
const MAX_DESCRIPTION_BYTES: usize = 4 << 20;

/// Why an FMU could not be packed.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    /// The FMU's library is not built beside this binary.
    #[error(
        "the FMU's library {file} is not built in {}: `cargo build --release -p {package}` builds it (`cargo build -p {package}` beside a debug build)",
        dir.display()
    )]
    NotBuilt {
        /// Where it was looked for.
        dir: PathBuf,
        /// Its file name.
        file: String,
        /// The package that builds it.
        package: &'static str,
    },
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

impl FmuLibrary {
    /// The library beside `exe`: in its folder (`cargo build`) or its `deps/` (`cargo test`
    /// builds it there only), the newer where both are.
    pub fn beside(&self, exe: &Path) -> Result<PathBuf, PackError> {
        let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
        let file = format!("lib{}.so", self.model_identifier);
        let built = |p: &PathBuf| std::fs::metadata(p).and_then(|m| m.modified()).ok();
        [dir.join(&file), dir.join("deps").join(&file)]
            .into_iter()
            .filter_map(|p| built(&p).map(|t| (t, p)))
            .max_by_key(|(t, _)| *t)
            .map(|(_, p)| p)
            .ok_or(PackError::NotBuilt { dir, file, package: self.package })
    }

    /// Writes the FMU of `library` to `out`, with `resources` (name in `resources/`, bytes).
    pub fn pack(&self, library: &Path, resources: &[(&str, Vec<u8>)], out: &Path) -> Result<(), PackError> {
        let stage = tempfile::tempdir().map_err(io(&std::env::temp_dir()))?;
        let binary = format!("binaries/{}/{}.so", platform(), self.model_identifier);
        let so = stage.path().join(&binary);
        let res = stage.path().join("resources");
        for dir in [so.parent(), Some(res.as_path())].into_iter().flatten() {
            std::fs::create_dir_all(dir).map_err(io(dir))?;
        }
        std::fs::copy(library, &so).map_err(io(&so))?;
        for (name, bytes) in resources {
            let file = res.join(name);
            std::fs::write(&file, bytes).map_err(io(&file))?;
        }
        let xml = self.description(&so)?;
        if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io(dir))?;
        }
        let mut files = vec![("modelDescription.xml".to_string(), xml.into_bytes())];
        files.push((binary, std::fs::read(&so).map_err(io(&so))?));
        files.extend(resources.iter().map(|(name, bytes)| (format!("resources/{name}"), bytes.clone())));
        write_zip(out, &files).map_err(io(out))
    }

    /// The model description the library at `so` writes.
    fn description(&self, so: &Path) -> Result<String, PackError> {
        let bad = |why: String| PackError::Library { library: so.to_path_buf(), why };
        // SAFETY: the library is ours, built with this binary; loading it runs no code of its
        // own beyond Rust's runtime set-up.
        let lib = unsafe { libloading::Library::new(so) }.map_err(|e| bad(e.to_string()))?;
        type Describe = unsafe extern "C" fn(*mut u8, usize) -> usize;
        // SAFETY: the symbol is the library's description function, of this signature.
        let describe = unsafe { lib.get::<Describe>(self.description_symbol) }.map_err(|e| bad(e.to_string()))?;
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
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> PackError {
    let path = path.to_path_buf();
    move |why| PackError::Io { path, why }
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

/// Where the library this code is linked into was loaded from (the dynamic loader's record of
/// this function's address): inside an FMU, `binaries/<platform>/<model>.so`.
pub fn loaded_from() -> Option<PathBuf> {
    let mut info = libc::Dl_info {
        dli_fname: std::ptr::null(),
        dli_fbase: std::ptr::null_mut(),
        dli_sname: std::ptr::null(),
        dli_saddr: std::ptr::null_mut(),
    };
    let here = loaded_from as *const () as *const libc::c_void;
    // SAFETY: dladdr only reads the loader's tables and fills `info`; its name is a C string
    // the loader owns for as long as the library stays loaded.
    let found = unsafe { libc::dladdr(here, &mut info) };
    if found == 0 || info.dli_fname.is_null() {
        return None;
    }
    // SAFETY: checked non-null above; the loader's NUL-terminated path.
    let name = unsafe { std::ffi::CStr::from_ptr(info.dli_fname) };
    use std::os::unix::ffi::OsStrExt;
    Some(PathBuf::from(std::ffi::OsStr::from_bytes(name.to_bytes())))
}

/// The FMU's `resources/` beside `binaries/<platform>/<library>`.
pub fn resources_of(library: &Path) -> Option<PathBuf> {
    Some(library.parent()?.parent()?.parent()?.join("resources"))
}

/// The resource `name` of the FMU this library was loaded from, if there is one: read (at most
/// `max_bytes`), or why it could not be.
pub fn resource(name: &str, max_bytes: u64) -> Option<Result<String, String>> {
    let file = loaded_from().and_then(|so| resources_of(&so)).map(|r| r.join(name))?;
    file.is_file().then(|| crate::files::read_capped(&file, max_bytes).map_err(|e| e.to_string()))
}
