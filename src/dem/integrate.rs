//! Velocity Verlet for translation and rotation of spheres, with optional local
//! (Cundall) damping. Spheres have isotropic inertia, so ω̇ = T / I exactly.

use glam::DVec3;
use rayon::prelude::*;

/// Bodies per parallel work item: small enough that two threads get even
/// shares of a 10 000-body packing (with 2048, one thread had 3 of 5 chunks,
/// and the kicks took longer on 2 threads than on 1).
const CHUNK: usize = 512;

/// Per-body quantities the kicks read.
pub struct KickInputs<'a> {
    /// 1 / mass.
    pub inv_mass: &'a [f64],
    /// 1 / moment of inertia.
    pub inv_inertia: &'a [f64],
    /// Gravity, m/s².
    pub gravity: DVec3,
    /// Local damping α (0 = off).
    pub local_damping: f64,
}

impl KickInputs<'_> {
    /// The inputs of the `n` bodies from `base`, so that a chunk's loop
    /// indexes arrays of one length and checks each index once, not once
    /// per array (as `BodyView::same_length`).
    #[inline(always)]
    fn chunk(&self, base: usize, n: usize) -> KickInputs<'_> {
        KickInputs {
            inv_mass: &self.inv_mass[base..base + n],
            inv_inertia: &self.inv_inertia[base..base + n],
            gravity: self.gravity,
            local_damping: self.local_damping,
        }
    }
}

/// Reduces each component of `f` by α|f| against the velocity component.
#[inline(always)]
pub(crate) fn locally_damped(f: DVec3, v: DVec3, alpha: f64) -> DVec3 {
    let damp = |f: f64, v: f64| {
        if v == 0.0 {
            f
        } else {
            f - alpha * f.abs() * v.signum()
        }
    };
    DVec3::new(damp(f.x, v.x), damp(f.y, v.y), damp(f.z, v.z))
}

/// Accelerations of body `i` of `inp`.
#[inline(always)]
fn accelerations(
    inp: &KickInputs,
    i: usize,
    f: DVec3,
    t: DVec3,
    v: DVec3,
    w: DVec3,
    local: bool,
) -> (DVec3, DVec3) {
    let f = f + inp.gravity / inp.inv_mass[i];
    if local {
        let a = inp.local_damping;
        (
            locally_damped(f, v, a) * inp.inv_mass[i],
            locally_damped(t, w, a) * inp.inv_inertia[i],
        )
    } else {
        (f * inp.inv_mass[i], t * inp.inv_inertia[i])
    }
}

/// State of the bodies at the start of a step.
pub struct StepStart<'a> {
    /// Positions.
    pub position: &'a [DVec3],
    /// Velocities.
    pub velocity: &'a [DVec3],
    /// Angular velocities.
    pub angular_velocity: &'a [DVec3],
    /// Contact forces.
    pub force: &'a [DVec3],
    /// Contact torques.
    pub torque: &'a [DVec3],
}

impl StepStart<'_> {
    /// The state of the `n` bodies from `base` (as [`KickInputs::chunk`]).
    #[inline(always)]
    fn chunk(&self, base: usize, n: usize) -> StepStart<'_> {
        let r = base..base + n;
        StepStart {
            position: &self.position[r.clone()],
            velocity: &self.velocity[r.clone()],
            angular_velocity: &self.angular_velocity[r.clone()],
            force: &self.force[r.clone()],
            torque: &self.torque[r],
        }
    }
}

/// What the first half of a step writes.
pub struct Drifted<'a> {
    /// x(t+dt).
    pub position: &'a mut [DVec3],
    /// v(t+dt/2).
    pub velocity: &'a mut [DVec3],
    /// ω(t+dt/2).
    pub angular_velocity: &'a mut [DVec3],
}

/// Whether the sum of `values` is finite, which it is not if any value is a
/// NaN or an infinity: `true` is certain, while `false` (perhaps only a
/// finite sum that overflowed) calls for the exact search. A pass that sums
/// each chunk it wrote while the chunk is still in cache spares the step a
/// separate pass over the arrays, and its fork–join.
///
/// Any order of the adds keeps `true` certain (a NaN or an infinity, once
/// in a partial sum, leaves every later one non-finite), so the components
/// go to eight independent sums: one running sum was a chain of dependent
/// adds, several µs per step of the dense packing for each array checked.
#[inline]
pub fn sum_is_finite(values: &[DVec3]) -> bool {
    let (eights, rest) = bytemuck::cast_slice::<DVec3, f64>(values).as_chunks::<8>();
    let sums = eights.iter().fold([0.0; 8], |mut s, c| {
        for (s, c) in s.iter_mut().zip(c) {
            *s += c;
        }
        s
    });
    (sums.iter().sum::<f64>() + rest.iter().sum::<f64>()).is_finite()
}

/// Bodies whose motion something other than their own forces sets (the
/// members of rigid clumps); the kicks leave those to it, in the same pass,
/// so that a member's state is written once per half step.
pub trait Placement: Sync {
    /// Body `i`'s position, velocity and angular velocity after the first
    /// half of the step, given its position before it; `None` for a body
    /// the kicks move.
    fn placed(&self, i: usize, position: DVec3) -> Option<(DVec3, DVec3, DVec3)>;
    /// Body `i`'s velocity and angular velocity after the second half of
    /// the step; `None` for a body the kicks move.
    fn spun(&self, i: usize) -> Option<(DVec3, DVec3)>;
}

/// Every body moves under its own forces (a world without clumps): the
/// kicks' loop keeps no test per body.
pub struct AllFree;

impl Placement for AllFree {
    #[inline(always)]
    fn placed(&self, _: usize, _: DVec3) -> Option<(DVec3, DVec3, DVec3)> {
        None
    }

    #[inline(always)]
    fn spun(&self, _: usize) -> Option<(DVec3, DVec3)> {
        None
    }
}

/// First half kick and drift of the bodies `placement` does not place;
/// returns whether every new position is certainly finite
/// ([`sum_is_finite`]).
pub fn kick_drift(
    inp: &KickInputs,
    s: &StepStart,
    dt: f64,
    out: Drifted,
    placement: &impl Placement,
) -> bool {
    let local = inp.local_damping > 0.0;
    out.position
        .par_chunks_mut(CHUNK)
        .zip(out.velocity.par_chunks_mut(CHUNK))
        .zip(out.angular_velocity.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, ((x, v), w))| {
            let base = c * CHUNK;
            let n = x.len();
            let (v, w) = (&mut v[..n], &mut w[..n]);
            let chunk = s.chunk(base, n);
            let masses = inp.chunk(base, n);
            for k in 0..n {
                let i = base + k;
                if let Some((xp, vp, wp)) = placement.placed(i, chunk.position[k]) {
                    (x[k], v[k], w[k]) = (xp, vp, wp);
                    continue;
                }
                let (a, alpha) = accelerations(
                    &masses,
                    k,
                    chunk.force[k],
                    chunk.torque[k],
                    chunk.velocity[k],
                    chunk.angular_velocity[k],
                    local,
                );
                v[k] = chunk.velocity[k] + a * (0.5 * dt);
                w[k] = chunk.angular_velocity[k] + alpha * (0.5 * dt);
                x[k] = chunk.position[k] + v[k] * dt;
            }
            sum_is_finite(x)
        })
        .reduce(|| true, |a, b| a & b)
}

/// Second half kick in place: v(t+dt) from v(t+dt/2) and the new forces, of
/// the bodies `placement` does not place; returns whether every new
/// velocity is certainly finite (as [`kick_drift`]).
pub fn kick(
    inp: &KickInputs,
    (force, torque): (&[DVec3], &[DVec3]),
    dt: f64,
    (velocity, angular_velocity): (&mut [DVec3], &mut [DVec3]),
    placement: &impl Placement,
) -> bool {
    let local = inp.local_damping > 0.0;
    velocity
        .par_chunks_mut(CHUNK)
        .zip(angular_velocity.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (v, w))| {
            let base = c * CHUNK;
            let n = v.len();
            let w = &mut w[..n];
            let (force, torque) = (&force[base..base + n], &torque[base..base + n]);
            let masses = inp.chunk(base, n);
            for k in 0..n {
                if let Some((vp, wp)) = placement.spun(base + k) {
                    (v[k], w[k]) = (vp, wp);
                    continue;
                }
                let (a, alpha) = accelerations(&masses, k, force[k], torque[k], v[k], w[k], local);
                v[k] += a * (0.5 * dt);
                w[k] += alpha * (0.5 * dt);
            }
            sum_is_finite(v) & sum_is_finite(w)
        })
        .reduce(|| true, |a, b| a & b)
}
