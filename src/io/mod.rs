//! The leaf file formats: STL meshes in, CSV tables and VTK files out. They
//! know the engine's types and nothing above them; what a run saves of its
//! own state (checkpoints, `history.csv`) lives in [`crate::run`].

pub mod csv;
pub mod stl;
pub mod vtk;
