//! File formats at the edge of the library: Gmsh meshes (read and write), VTK unstructured
//! grids for ParaView, Matrix Market for K and M.
pub mod msh;
pub mod mtx;
pub mod vtk;
