//! `controller export-fmu`: our adaptive law as an FMI 3.0 co-simulation FMU. The FMU's library
//! is the `controller-fmu` crate (`controller/fmu`), built beside this binary; the export packs
//! it ([`bridge_runtime::fmu_pack`]) with the flags' numbers baked into its resources, so that the
//! description's start values are the library's own.

use std::path::Path;

use bridge_runtime::fmu_pack::{FmuLibrary, PackError};

use crate::cli::{ModeArgs, ModeName};

/// The FMU's library: its `modelIdentifier` is its library's name (`controller/fmu/Cargo.toml`'s `[lib]`).
pub const LIBRARY: FmuLibrary = FmuLibrary {
    model_identifier: "resonant_eha_adaptive",
    package: "controller-fmu",
    description_symbol: b"resonant_eha_fmu_model_description",
    // The export's `ModeArgs`, as TOML.
    baked_file: "adaptive.toml",
};

/// Why the FMU could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The flags do not make an adaptive law.
    #[error("{0}")]
    Flags(String),
    /// The FMU could not be packed.
    #[error(transparent)]
    Pack(#[from] PackError),
}

/// Writes the FMU of `library` to `out`, `mode`'s numbers baked in as the start values.
pub fn export(library: &Path, mode: &ModeArgs, out: &Path) -> Result<(), ExportError> {
    check_flags(mode)?;
    let toml = toml::to_string(mode).map_err(|e| ExportError::Flags(e.to_string()))?;
    Ok(LIBRARY.pack(library, &[(LIBRARY.baked_file, toml.into_bytes())], out)?)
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
