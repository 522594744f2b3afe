//! Files: STL meshes in, CSV tables, VTK files and checkpoints out.

pub mod checkpoint;
pub mod csv;
pub mod stl;
pub mod vtk;
