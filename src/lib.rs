//! drumvib: a finite-element plus multibody workspace for the vibration isolation of
//! drum washing machines. This facade re-exports the library crates; the benchmarks in
//! `benches/` build on it.
pub use coupling;
pub use fem;
pub use multibody;
