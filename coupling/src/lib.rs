//! drumvib's coupling crate: the place where the finite-element and multibody worlds meet.
//! For now it holds the unit-aware quantity parser shared by input files and command lines;
//! `machine.toml`, the rigid–flexible model and its analyses arrive with `couple run`.
#![deny(missing_docs)]

pub mod units;
