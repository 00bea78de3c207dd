//! One module per `hil` subcommand: its flags checked and turned into the library's specs, its
//! report printed and written.

pub mod chaos;
pub mod doctor;
pub mod experiment;
pub mod inspect;
pub mod margin;
pub mod relay;
pub mod replay;
pub mod run;
pub mod schema;
pub mod services;
pub mod stress;
pub mod test;
pub mod tune;
