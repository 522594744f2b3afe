//! What is measured from a world (never written back): measurement spheres
//! and the rows of `history.csv`.

pub mod chains;
pub mod contacts;
pub mod history;
pub mod sphere;

pub use history::History;
pub use sphere::{ClumpFractions, MeasureSphere, SphereSample};
