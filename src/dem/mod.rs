//! The discrete element engine: bodies, walls, contact laws, neighbour search
//! and time integration. No files, no GUI, no threads beyond rayon.

pub mod allowed;
pub mod awake;
pub mod buffers;
pub mod clump;
pub mod contact;
pub mod domain;
pub mod effects;
pub mod eigen;
pub mod error;
pub mod grid;
pub mod integrate;
pub mod material;
pub mod mesh;
pub mod spheres;
pub mod timers;
pub mod wall;
mod wall_motion;
pub mod world;

pub use allowed::Allowed;
pub use domain::Domain;
pub use effects::{EffectSwitches, LOCAL_DAMPING};
pub use error::DemError;
pub use material::{BondStrength, ContactModel, Damping, HertzStiffness, Interaction, Material};
pub use mesh::TriMesh;
pub use spheres::{SphereSpec, Spheres};
pub use wall::{Motion, Path, Pose, RigidWall, Servo, Wall, WallShape};
pub use world::{Additions, Energy, TimeStep, World, WorldBuilder, WorldConfig, DT_SAFETY, SKIN};
