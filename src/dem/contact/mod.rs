//! Contacts: the law (geometry → pair parameters → force), one file per model,
//! the pair and wall stages, and the store that owns contact history.

pub mod active;
pub mod bond;
pub mod dispatch;
pub mod hertz;
pub mod lanes;
pub mod law;
pub mod linear;
pub mod near;
pub mod pairs;
pub mod params;
pub mod restitution;
pub mod rolling;
pub mod sift;
pub mod store;
pub mod walls;
