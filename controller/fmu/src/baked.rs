//! The start values an export baked in: `resources/adaptive.toml` of the FMU (the flags of
//! `controller export-fmu`, as the `ModeArgs` that parsed them wrote it), found from where this
//! library was loaded (`binaries/<platform>/` of the unpacked FMU), read once. An FMU exported
//! without flags, or a library loaded outside an FMU, has our defaults.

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
    bridge_runtime::cli::defaults().map_err(|e| e.to_string())
}

fn read() -> Result<ModeArgs, String> {
    match bridge_runtime::fmu_pack::resource(controller::fmu::export::LIBRARY.baked_file, MAX_BYTES) {
        None => defaults(),
        Some(text) => {
            toml::from_str(&text?).map_err(|e| format!("{}: {e}", controller::fmu::export::LIBRARY.baked_file))
        }
    }
}
