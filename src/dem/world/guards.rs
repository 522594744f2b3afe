//! What refuses a step before it spoils the state: a force, position or
//! velocity that is not finite, or a rigid-body wall too light for the
//! contacts holding it. The error names the body or wall, the step and the
//! cause.

use glam::DVec3;
use rayon::prelude::*;

use super::timestep::damping_factor;
use super::World;
use crate::dem::error::DemError;
use crate::dem::integrate::sum_is_finite;
use crate::dem::wall::Motion;

impl World {
    /// Refuses the step when a rigid-body wall is too light for the contacts
    /// now holding it. As a mass M on springs of total stiffness K it
    /// oscillates at ω ≤ √(K c), c its [`Wall::contact_compliance`] (1/M for a
    /// wall that only translates); central differences stay stable only while
    /// ω dt < 2 (less with dashpots), and past that its motion would grow
    /// step by step until it is not finite. The bodies' own estimate cannot
    /// foresee this: how many contacts a wall gathers is known only as it runs.
    pub(super) fn check_rigid_walls(&self, step: u64, dt: f64) -> Result<(), DemError> {
        let n_mat = self.materials.len();
        for (index, w) in self.walls.iter().enumerate() {
            let Motion::RigidBody(body) = &w.motion else {
                continue;
            };
            if w.stiffness <= 0.0 {
                continue;
            }
            let m = w.material as usize;
            let damping = (0..n_mat)
                .filter_map(|b| self.table.get(m, b))
                .map(damping_factor)
                .fold(1.0, f64::min);
            let limit = 2.0 * damping / (w.stiffness * w.contact_compliance(body)).sqrt();
            if dt > limit {
                return Err(DemError::WallTooLight {
                    step,
                    last_good: self.steps,
                    wall: index,
                    mass: body.mass,
                    stiffness: w.stiffness,
                    dt,
                    limit,
                });
            }
        }
        Ok(())
    }

    pub(super) fn blow_up(&self, step: u64, body: usize, what: &str) -> DemError {
        let r = self.spheres.radius[body];
        let deepest = self
            .pair_contacts()
            .filter(|c| c.0 == body || c.1 == body)
            .map(|c| c.3)
            .fold(0.0, f64::max);
        DemError::BlowUp {
            step,
            last_good: self.steps,
            body,
            cause: format!(
                "{what} (deepest overlap {deepest:e} m = {:.3} of its radius; time step {:e} s, critical {:e} s)",
                deepest / r,
                self.dt,
                self.critical.dt
            ),
        }
    }
}

/// [`first_non_finite`], unless the passes that wrote the arrays found them
/// `certain`ly finite ([`sum_is_finite`]).
pub(super) fn non_finite_unless(certain: bool, arrays: &[&[DVec3]]) -> Option<usize> {
    if certain {
        None
    } else {
        first_non_finite(arrays)
    }
}

/// First body index whose value in any of the arrays is not finite.
///
/// Chunks of bodies are screened by summing their components (a NaN or
/// infinity anywhere makes the sum non-finite), all arrays in one parallel
/// pass (a pass per array cost a fork–join each); the search starts at the
/// first failing chunk.
pub(super) fn first_non_finite(arrays: &[&[DVec3]]) -> Option<usize> {
    const CHUNK: usize = 4096;
    let n = arrays.iter().map(|a| a.len()).max().unwrap_or(0);
    fn part(a: &[DVec3], c: usize) -> &[DVec3] {
        &a[(c * CHUNK).min(a.len())..((c + 1) * CHUNK).min(a.len())]
    }
    let bad_chunk = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .position_first(|c| arrays.iter().any(|a| !sum_is_finite(part(a, c))))?;
    // earlier chunks are clean; a finite sum that overflowed only moves the search on
    (bad_chunk * CHUNK..n).find(|&i| {
        arrays
            .iter()
            .any(|a| a.get(i).is_some_and(|v| !v.is_finite()))
    })
}
