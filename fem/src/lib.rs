//! drumvib's finite-element crate: the Gmsh mesh model and reader, the Shell63-style shell
//! element and Mass21-style point mass, the sparse eigen-solver, and (as they land)
//! assembly and the Craig–Bampton reduction.
#![deny(missing_docs)]

pub mod assembly;
pub mod constraint;
pub mod eigen;
pub mod element;
pub mod error;
pub mod io;
pub mod mesh;
pub mod modal;
pub mod model;
pub mod reduce;

pub use error::FemError;

/// The faer version the sparse and dense linear algebra is built on.
pub use faer;
/// The nalgebra version of the small element matrices.
pub use nalgebra;
