//! The integration tests, one module per subject, in one test binary: forty
//! binaries each linked the whole optimised library on their own, which took
//! most of a clean CI run. Each module states what it checks and its tolerance.

#[macro_use]
mod common;

mod bench_clumps;
mod blow_up_and_time_step;
mod bonds;
mod bubble_pack;
mod check;
mod checkpoints;
mod clumps;
mod clumps_from_spheres;
mod determinism;
mod effect_twins;
mod energy;
mod estimate;
mod fills;
mod half_track;
mod hertz_impact;
mod layers;
mod light_rigid_wall;
mod measure_sphere;
mod mesh_wall;
mod neighbour_grid;
mod oblique_impact;
mod render;
mod restitution;
mod rolling_resistance;
mod rotating_rigid_wall;
mod scene_errors;
mod scenes;
mod servo_wall;
mod solid_mass_properties;
mod spins;
mod stage_friction;
mod stages;
mod static_stack;
mod stone_library;
mod stone_surfaces;
mod study_fidelity;
mod study_shapes;
mod tamping_bed;
mod tamping_cycle;
mod union_mass;
mod wall_impact;
mod wall_leaves;
