//! Ballast: discrete element simulation of railway ballast tamping.
//!
//! Data flows one way: a scene builds a [`dem::World`], the engine steps it,
//! measurements read it, and the CLI saves or shows it.
//!
//! ```
//! use ballast::dem::*;
//! use glam::DVec3;
//!
//! // a 40 mm basalt sphere dropped 1 mm onto a basalt floor
//! let mut b = WorldBuilder::new(WorldConfig::default());
//! let basalt = b.material(Material {
//!     name: "basalt".into(),
//!     density: 2750.0,
//!     youngs_modulus: 50e9,
//!     poisson: 0.2,
//! });
//! b.interaction(basalt, basalt, Interaction::hertz(0.6, 0.5));
//! b.sphere(SphereSpec::at_rest(0.02, basalt, DVec3::new(0.5, 0.5, 0.021)));
//! b.wall(Wall::new(WallShape::Plane { point: DVec3::ZERO, normal: DVec3::Z }, basalt));
//! let mut world = b.build().unwrap();
//! world.run(20_000).unwrap();
//! // it has come to rest on the floor, which it presses down with its weight
//! let weight = world.spheres.mass[0] * 9.81;
//! assert!((-world.walls[0].force.z - weight).abs() < 0.01 * weight);
//! assert!(world.spheres.velocity[0].length() < 1e-3);
//! ```

pub mod allocator;
pub mod bench;
pub mod check;
pub mod dem;
pub mod io;
pub mod measure;
pub mod run;
pub mod scene;
pub mod stages;
pub mod stones;
pub mod study;
pub mod sweep;
pub mod tamping;
pub mod view;
