//! What is measured from a world (never written back): measurement spheres,
//! contact counts and load paths. `history.csv`, which writes them with the
//! run's context, is [`crate::run::history`].

pub mod chains;
pub mod contacts;
pub mod sphere;

pub use sphere::{ClumpFractions, MeasureSphere, SphereSample};
