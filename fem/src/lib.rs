//! drumvib's finite-element crate: the Gmsh mesh model and reader, and (as they land) the
//! Shell63-style shell element, assembly, eigen-solver and Craig–Bampton reduction.
#![deny(missing_docs)]

pub mod io;
pub mod mesh;

pub use faer;
pub use nalgebra;
