//! drumvib's finite-element crate: the Gmsh mesh model and reader, the Shell63-style shell
//! element and Mass21-style point mass, and (as they land) assembly, the eigen-solver and
//! the Craig–Bampton reduction.
#![deny(missing_docs)]

pub mod element;
pub mod io;
pub mod mesh;

pub use faer;
pub use nalgebra;
