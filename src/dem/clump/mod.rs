//! Rigid clumps: the solids they represent (closed meshes and their exact mass
//! properties) and, in time, their sphere templates and dynamics.

pub mod eigen;
pub mod pack;
pub mod rigid;
pub mod solid;

pub use pack::{bubble_pack, PackError, PackReport, PackSpec, Packing};
pub use rigid::{ClumpSpec, Clumps};
pub use solid::{MassProperties, Solid, SolidError};
