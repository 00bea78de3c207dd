//! The start values an export baked in: `resources/adaptive.toml` of the FMU (the flags of
//! `controller export-fmu`, as the `ModeArgs` that parsed them wrote it), found from where this
//! library was loaded (`binaries/<platform>/` of the unpacked FMU), read once. An FMU exported
//! without flags, or a library loaded outside an FMU, has our defaults.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use controller::cli::ModeArgs;

/// The largest baked file read, bytes.
const MAX_BYTES: u64 = 64 * 1024;

/// The baked values, or why they could not be read (the FMU then refuses to initialise).
static BAKED: OnceLock<Result<ModeArgs, String>> = OnceLock::new();

/// A start value of the baked ones: NaN where they could not be read, which
/// initialisation then refuses, naming [`error`].
pub fn start(value: impl Fn(&ModeArgs) -> f64) -> f64 {
    BAKED.get_or_init(read).as_ref().map_or(f64::NAN, value)
}

/// Why the baked values could not be read, if they could not.
pub fn error() -> Option<&'static str> {
    BAKED.get_or_init(read).as_ref().err().map(String::as_str)
}

/// Our defaults: an empty command line's.
pub fn defaults() -> Result<ModeArgs, String> {
    bridge::cli::defaults().map_err(|e| e.to_string())
}

fn read() -> Result<ModeArgs, String> {
    let Some(file) =
        library_path().and_then(|so| resources_of(&so)).map(|r| r.join(controller::fmu::export::BAKED_FILE))
    else {
        return defaults();
    };
    if !file.is_file() {
        return defaults();
    }
    let text = bridge::files::read_capped(&file, MAX_BYTES).map_err(|e| e.to_string())?;
    toml::from_str(&text).map_err(|e| format!("{}: {e}", file.display()))
}

/// The FMU's `resources/` beside `binaries/<platform>/<library>`.
pub fn resources_of(library: &Path) -> Option<PathBuf> {
    Some(library.parent()?.parent()?.parent()?.join("resources"))
}

/// Where this library was loaded from (the dynamic loader's record of this function's
/// address).
fn library_path() -> Option<PathBuf> {
    let mut info = libc::Dl_info {
        dli_fname: std::ptr::null(),
        dli_fbase: std::ptr::null_mut(),
        dli_sname: std::ptr::null(),
        dli_saddr: std::ptr::null_mut(),
    };
    let here = library_path as *const () as *const libc::c_void;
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
