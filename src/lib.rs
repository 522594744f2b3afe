//! Ballast: discrete element simulation of railway ballast tamping.
//!
//! Data flows one way: a scene builds a [`dem::World`], the engine steps it,
//! measurements read it, and the CLI saves or shows it.

pub mod bench;
pub mod dem;
