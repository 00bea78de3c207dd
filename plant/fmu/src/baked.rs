//! The start values an export baked in: `resources/params.toml` of the FMU (the parameter file
//! of `plant export-fmu --config`, as the plant read it), found from where this library was
//! loaded, read and checked once. An FMU exported without a file, or a library loaded outside an
//! FMU, has Table 3.

use std::sync::OnceLock;

use plant::Params;

/// The largest baked file read, bytes.
const MAX_BYTES: u64 = 256 * 1024;

/// The baked set, or why it could not be read (the FMU then refuses to initialise).
static BAKED: OnceLock<Result<Params, String>> = OnceLock::new();

fn baked() -> &'static Result<Params, String> {
    BAKED.get_or_init(|| match bridge_runtime::fmu_pack::resource(plant::fmu::LIBRARY.baked_file, MAX_BYTES) {
        None => Ok(Params::table3()),
        Some(text) => Params::from_toml(&text?, plant::fmu::LIBRARY.baked_file).map_err(|e| e.to_string()),
    })
}

/// A number's start value: NaN where the set could not be read, which initialisation then
/// refuses, naming [`error`].
pub fn start(value: impl Fn(&Params) -> f64) -> f64 {
    baked().as_ref().map_or(f64::NAN, value)
}

/// A switch's start value (off where the set could not be read).
pub fn flag(value: impl Fn(&Params) -> bool) -> bool {
    baked().as_ref().is_ok_and(value)
}

/// The noise seed's start value: an FMU's seed is a UInt32 (`plant export-fmu` refuses a larger
/// one).
pub fn seed() -> u32 {
    baked().as_ref().map_or(0, |p| u32::try_from(p.sensors.seed).unwrap_or(u32::MAX))
}

/// Why the baked set could not be read, if it could not.
pub fn error() -> Option<&'static str> {
    baked().as_ref().err().map(String::as_str)
}
