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

/// The positions of the last neighbour-list build, against which the drift
/// pass checks each chunk it wrote: a pass of its own was a fork–join and a
/// second read of the new positions, most of the neighbour stage's time on
/// the dense packing.
pub struct VerletCheck<'a> {
    /// Positions at the last build; `None` when the bodies are not those
    /// of the build (bodies were added since), and a rebuild is due.
    position_at_build: Option<&'a [DVec3]>,
    /// Half the Verlet skin, m.
    half_skin: f64,
}

impl<'a> VerletCheck<'a> {
    /// The check of `n` bodies against the build at `position_at_build`
    /// with Verlet skin `skin`.
    pub fn new(position_at_build: &'a [DVec3], skin: f64, n: usize) -> Self {
        VerletCheck {
            position_at_build: (position_at_build.len() == n).then_some(position_at_build),
            half_skin: 0.5 * skin,
        }
    }

    /// Whether a body of the run `x`, the bodies from `base`, moved more
    /// than half the skin since the last build (so that a pair may have
    /// come within reach unlisted).
    #[inline]
    pub fn beyond_half_skin(&self, x: &[DVec3], base: usize) -> bool {
        let Some(built) = self.position_at_build else {
            return true;
        };
        let reach2 = self.half_skin * self.half_skin;
        // every body, no early exit: a branch-free loop the compiler
        // vectorizes (with `any` it added about 12 µs to a 1-thread step of
        // the dense packing, as much as the separate pass had cost)
        x.iter()
            .zip(&built[base..base + x.len()])
            .fold(false, |beyond, (p, q)| {
                beyond | (p.distance_squared(*q) > reach2)
            })
    }
}

/// What the drift pass found.
#[derive(Debug, Clone, Copy)]
pub struct DriftCheck {
    /// Every new position is certainly finite ([`sum_is_finite`]).
    pub positions_finite: bool,
    /// Some body is beyond half the skin ([`VerletCheck::beyond_half_skin`]).
    pub beyond_half_skin: bool,
}

impl DriftCheck {
    /// What two runs of bodies found together.
    fn and(self, other: DriftCheck) -> DriftCheck {
        DriftCheck {
            positions_finite: self.positions_finite & other.positions_finite,
            beyond_half_skin: self.beyond_half_skin | other.beyond_half_skin,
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

/// First half kick and drift of the bodies `placement` does not place,
/// checking the new positions against `verlet` in the same pass.
pub fn kick_drift(
    inp: &KickInputs,
    s: &StepStart,
    dt: f64,
    out: Drifted,
    placement: &impl Placement,
    verlet: &VerletCheck,
) -> DriftCheck {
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
            DriftCheck {
                positions_finite: sum_is_finite(x),
                beyond_half_skin: verlet.beyond_half_skin(x, base),
            }
        })
        .reduce(
            || DriftCheck {
                positions_finite: true,
                beyond_half_skin: false,
            },
            DriftCheck::and,
        )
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Drifts `n` resting bodies with body `moving` at `speed` along y for
    /// one step of 1 ms, checked against a build where they all were.
    fn drift(n: usize, moving: usize, speed: f64, skin: f64) -> DriftCheck {
        let position: Vec<DVec3> = (0..n).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let mut velocity = vec![DVec3::ZERO; n];
        velocity[moving].y = speed;
        let zeros = vec![DVec3::ZERO; n];
        let ones = vec![1.0; n];
        let inputs = KickInputs {
            inv_mass: &ones,
            inv_inertia: &ones,
            gravity: DVec3::ZERO,
            local_damping: 0.0,
        };
        let start = StepStart {
            position: &position,
            velocity: &velocity,
            angular_velocity: &zeros,
            force: &zeros,
            torque: &zeros,
        };
        let (mut x, mut v, mut w) = (zeros.clone(), zeros.clone(), zeros.clone());
        let out = Drifted {
            position: &mut x,
            velocity: &mut v,
            angular_velocity: &mut w,
        };
        let verlet = VerletCheck::new(&position, skin, n);
        kick_drift(&inputs, &start, 1e-3, out, &AllFree, &verlet)
    }

    #[test]
    fn the_drift_pass_finds_a_body_beyond_half_the_skin_in_any_chunk() {
        let n = 3 * CHUNK + 17;
        for moving in [0, CHUNK - 1, CHUNK, 2 * CHUNK + 5, n - 1] {
            // 1 mm in the step against a half skin of 0.5 mm, then 0.4 mm
            let far = drift(n, moving, 1.0, 1e-3);
            assert!(far.beyond_half_skin, "body {moving}");
            assert!(far.positions_finite);
            assert!(
                !drift(n, moving, 0.4, 1e-3).beyond_half_skin,
                "body {moving}"
            );
        }
    }

    #[test]
    fn a_check_against_another_set_of_bodies_always_calls_for_a_rebuild() {
        let built = vec![DVec3::ZERO; 4];
        let check = VerletCheck::new(&built, 1.0, 5);
        assert!(check.beyond_half_skin(&[DVec3::ZERO; 5], 0));
        let same = VerletCheck::new(&built, 1.0, 4);
        assert!(!same.beyond_half_skin(&[DVec3::splat(0.25); 4], 0));
        // strictly beyond: exactly half the skin away is still covered
        assert!(!same.beyond_half_skin(&[DVec3::X * 0.5; 4], 0));
        assert!(same.beyond_half_skin(&[DVec3::X * 0.5001; 4], 0));
    }
}
