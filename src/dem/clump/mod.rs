//! Rigid clumps: the solids they represent (closed meshes and their exact mass
//! properties, or those of a union of spheres), their sphere templates, their
//! rigid-body dynamics and the surfaces pictures draw them with.

pub mod pack;
pub mod rigid;
pub mod solid;
pub mod step;
pub mod surface;
pub mod turn;
pub mod union;
pub mod voxels;

pub use pack::{bubble_pack, PackError, PackReport, PackSpec, Packing};
pub use rigid::{ClumpMotion, ClumpSpec, Clumps, FREE};
pub use solid::{MassProperties, Solid, SolidError};
pub use step::ClumpScratch;
pub use surface::{ClumpSurfaces, ScaledSurface, Surface, NO_SURFACE};
pub use union::{union_mass_properties, UnionMass};
