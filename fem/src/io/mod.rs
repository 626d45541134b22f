//! File formats at the edge of the library: Gmsh meshes (read and write).
pub mod msh;
