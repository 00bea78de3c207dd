//! What the bench's processes share beyond the contract (`bridge`): an owner's side of live
//! tuning ([`tuning`]), a run's recording as its readers see it ([`record`]), the experiments'
//! and sweeps' result files ([`results`]), and, behind the `fmu-pack` feature, the packing of
//! the FMUs the bench exports (`fmu_pack`). It depends on `bridge`, never the reverse: a client
//! in another language reads `bridge` only.

#[cfg(feature = "fmu-pack")]
pub mod fmu_pack;
pub mod record;
pub mod results;
pub mod tuning;
