//! The machinery the bench's processes share beyond the contract (`bridge`): sequence tracking
//! ([`sequence`]), latency histograms ([`latency`]), real-time set-up ([`rt`]), the one check
//! that the two sides' counts add up ([`accounting`]), the excitation periods the plant records
//! ([`periods`]), a namespace's and the machine's iceoryx2 registry ([`registry`], [`machine`]),
//! the parameter services ([`parameter_services`]) and an owner's side of live tuning
//! ([`tuning`]), result files ([`files`]), a run's recording as its readers see it ([`recording`]),
//! the experiments' and sweeps' result files ([`results`]), the tests' scratch folders
//! ([`scratch`]) and allocation counter ([`alloc_count`]); behind the `cli` feature the
//! command-line vocabulary and exit statuses of every binary (`cli`), behind `relay` the Zenoh
//! relay that carries a loop between domains or hosts (`relay`), and behind `fmu-pack` the
//! packing of the FMUs the bench exports (`fmu_pack`). It depends on `bridge`, never the
//! reverse: a client in another language reads `bridge` only.

pub mod accounting;
pub mod alloc_count;
#[cfg(feature = "cli")]
pub mod cli;
pub mod files;
#[cfg(feature = "fmu-pack")]
pub mod fmu_pack;
pub mod latency;
pub mod machine;
pub mod parameter_services;
pub mod periods;
pub mod recording;
pub mod registry;
#[cfg(feature = "relay")]
pub mod relay;
pub mod results;
pub mod rt;
pub mod scratch;
pub mod sequence;
pub mod tuning;
