//! drumvib's coupling crate: the place where the finite-element and multibody worlds meet.
//! It holds the unit-aware quantity parser shared by input files and command lines and the
//! `machine.toml` model; the rigid–flexible system and its analyses arrive with `couple run`.
#![deny(missing_docs)]

pub mod machine;
pub mod report;
pub mod units;
