//! The tamping model: the sleeper (a rigid-body wall with mass), the tines
//! (mesh walls from STL, placed in pairs across the sleeper), the tamping cycle
//! and its vibration. It drives the engine's walls through the wall-motion API
//! only: before each step it reads each tine's contact force and sets the
//! velocity that takes each tine exactly to its pose at the end of the step.

pub mod cycle;
pub mod span;
pub mod tine;
pub mod traffic;
pub mod vibration;

use glam::DVec3;

use crate::dem::{Motion, RigidWall, World};
pub use cycle::{CycleInputs, CycleState, Phase, PhaseRecord, SqueezeMotion, TinePlacement};
pub use traffic::Traffic;
pub use vibration::Vibration;

/// A scene's tamping cycle with the walls it drives.
#[derive(Debug, Clone)]
pub struct Tamping {
    /// The 13 inputs and their companions.
    pub inputs: CycleInputs,
    /// Where each tine sits before the cycle.
    pub tines: Vec<TinePlacement>,
    /// Engine wall of the sleeper.
    pub sleeper: usize,
    /// Engine wall of the first tine; the others follow it in tine order.
    pub first_tine: usize,
    /// The sleeper as a free rigid body (its motion whenever the cycle lets it go).
    pub sleeper_body: RigidWall,
    /// Simulated time the cycle starts at, s.
    pub start_time: f64,
    /// Progress (saved with checkpoints).
    pub state: CycleState,
}

impl Tamping {
    /// Engine wall of the sleeper.
    pub fn sleeper_wall(&self) -> usize {
        self.sleeper
    }

    /// Engine walls of the tines, in tine order.
    pub fn tine_walls(&self) -> std::ops::Range<usize> {
        self.first_tine..self.first_tine + self.tines.len()
    }

    /// Sets the motions of the sleeper and the tines for the world's next step.
    pub fn before_step(&mut self, world: &mut World) {
        let dt = world.dt();
        let t_end = world.time() + dt;
        if t_end <= self.start_time {
            // the bed and the sleeper settle; the tines wait where they are
            world.set_wall_motion(self.sleeper_wall(), Motion::RigidBody(self.sleeper_body));
            for w in self.tine_walls() {
                world.set_wall_motion(
                    w,
                    Motion::Velocity {
                        linear: DVec3::ZERO,
                        angular: DVec3::ZERO,
                    },
                );
            }
            return;
        }
        let measured: Vec<(DVec3, f64)> = self
            .tine_walls()
            .map(|w| (world.walls[w].force, world.walls[w].stiffness))
            .collect();
        let rise = world.walls[self.sleeper_wall()].pose.offset.z;
        let sleeper = self
            .state
            .advance(&self.inputs, &self.tines, &measured, rise, t_end, dt);
        let motion = match sleeper {
            cycle::SleeperCommand::Velocity(v) => Motion::Velocity {
                linear: v,
                angular: DVec3::ZERO,
            },
            cycle::SleeperCommand::Free => Motion::RigidBody(self.sleeper_body),
        };
        world.set_wall_motion(self.sleeper_wall(), motion);
        for (k, w) in self.tine_walls().enumerate() {
            let target = self.state.tine_pose(k, &self.inputs, &self.tines[k], t_end);
            let now = world.walls[w].pose;
            let turn = (target.rotation * now.rotation.inverse()).normalize();
            let motion = Motion::Velocity {
                linear: (target.offset - now.offset) / dt,
                angular: turn.to_scaled_axis() / dt,
            };
            world.set_wall_motion(w, motion);
        }
    }

    /// The tine whose tip ends its insertion nearest the subgrade, how far
    /// above it (negative: below), m, and the subgrade's engine wall: the
    /// floors are the plane walls facing up. The tip ends the insertion below
    /// the sleeper's bottom, as it lies now raised by the lift, by the
    /// insertion depth and the blade's height (the cycle's own rule). `None`
    /// without a floor.
    pub fn floor_clearance(&self, world: &World) -> Option<(usize, f64, usize)> {
        let rise = world.walls[self.sleeper_wall()].pose.offset.z + self.inputs.lift;
        let floors: Vec<usize> = (0..world.walls.len())
            .filter(|&w| !world.walls[w].is_withdrawn())
            .filter(|&w| world.walls[w].plane().is_some_and(|(_, n)| n.z > 0.5))
            .collect();
        let mut nearest: Option<(usize, f64, usize)> = None;
        for (k, place) in self.tines.iter().enumerate() {
            let bottom = place.sleeper_bottom + rise;
            let tip_end = bottom - self.inputs.insertion_depth - place.blade_height;
            let tip = DVec3::new(place.origin.x, place.origin.y, tip_end);
            for &w in &floors {
                let clearance = world.walls[w].distance_to(tip);
                if nearest.is_none_or(|(_, c, _)| clearance < c) {
                    nearest = Some((k, clearance, w));
                }
            }
        }
        nearest
    }

    /// Along a periodic track, the tines of the next crib are the periodic
    /// images of this sleeper's: the narrowest gap between a tine and the
    /// image of another (or its own) at their starting poses, less both
    /// vibration strokes along the track, m; `None` when the track is not
    /// periodic. A body caught in a gap narrower than itself is crushed
    /// between two prescribed walls.
    pub fn image_gap(&self, world: &World) -> Option<f64> {
        let domain = &world.config.domain;
        if !domain.periodic[0] {
            return None;
        }
        let period = domain.size().x;
        let bounds: Vec<(DVec3, DVec3)> = self
            .tine_walls()
            .filter_map(|w| match &world.walls[w].shape {
                crate::dem::WallShape::Mesh(m) => Some(m.world_bounds()),
                crate::dem::WallShape::Plane { .. } => None,
            })
            .collect();
        let stroke = (0..100)
            .map(|k| {
                let t = k as f64 / (100.0 * self.inputs.frequency);
                let shake =
                    self.inputs
                        .vibration
                        .at(t, self.inputs.frequency, self.inputs.amplitude);
                shake.offset.x.abs()
            })
            .fold(0.0, f64::max);
        let mut gap = f64::INFINITY;
        for a in &bounds {
            for b in &bounds {
                if a.1.y < b.0.y || b.1.y < a.0.y {
                    continue;
                }
                for shift in [-period, period] {
                    let (lo, hi) = (b.0.x + shift, b.1.x + shift);
                    gap = gap.min((lo - a.1.x).max(a.0.x - hi).max(0.0));
                }
            }
        }
        Some(gap - 2.0 * stroke)
    }

    /// Whether the cycle is over.
    pub fn done(&self) -> bool {
        self.state.done()
    }
}
