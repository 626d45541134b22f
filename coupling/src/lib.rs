//! drumvib's coupling crate: the place where the finite-element and multibody worlds meet.
//!
//! `machine.toml` ([`machine`]) → the reduced cabinet ([`cabinet`], cached by content hash)
//! → the rigid–flexible multibody system ([`system`]) → the analyses ([`analysis`]: system
//! modes, frequency response with sweeps, spin-up transient, rigid versus flexible
//! cabinet) → reports ([`report`]). [`units`] parses quantities written with units.
#![deny(missing_docs)]

pub mod analysis;
pub mod cabinet;
pub mod error;
pub mod machine;
pub mod report;
pub mod run;
pub mod study;
pub mod system;
pub mod units;

pub use error::{Error, Result};
