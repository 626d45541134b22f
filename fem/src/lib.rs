//! placeholder
pub mod eigen;
/// The faer version the sparse and dense linear algebra is built on.
pub use faer;
