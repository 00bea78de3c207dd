//! `plant export-fmu`: the rig as an FMI 3.0 co-simulation FMU. The FMU's library is the
//! `plant-fmu` crate (`plant/fmu`), built beside this binary: the same model as `plant simulate`
//! and `plant run`. The export packs it ([`bridge_runtime::fmu_pack`]) with the parameter set baked into
//! its resources as the parameters' start values.

use std::path::Path;

use bridge_runtime::fmu_pack::{FmuLibrary, PackError};

use crate::Params;

/// The FMU's library: its `modelIdentifier` is its library's name (`plant/fmu/Cargo.toml`'s `[lib]`).
pub const LIBRARY: FmuLibrary = FmuLibrary {
    model_identifier: "resonant_eha_plant",
    package: "plant-fmu",
    description_symbol: b"resonant_eha_plant_model_description",
    // A parameter file, as `plant params --print` writes one.
    baked_file: "params.toml",
};

/// Writes the FMU of `library` to `out`, `params` baked in as the parameters' start values.
pub fn export(library: &Path, params: &Params, out: &Path) -> Result<(), PackError> {
    LIBRARY.pack(library, &[(LIBRARY.baked_file, params.to_toml().into_bytes())], out)
}
