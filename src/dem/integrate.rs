//! Velocity Verlet for translation and rotation of spheres, with optional local
//! (Cundall) damping. Spheres have isotropic inertia, so ω̇ = T / I exactly.

use std::ops::Range;

use glam::DVec3;
use rayon::prelude::*;

/// Spheres per parallel work item: small enough that two threads get even
/// shares of a packing of some thousands of bodies (with a few large chunks,
/// one thread gets more of them, and the kicks take longer on two threads
/// than on one).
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

/// The positions of the last neighbour-list build and of the last
/// filtering of the near list, against which the drift pass checks each
/// chunk it wrote: a pass of its own was a fork–join and a second read of
/// the new positions, most of the neighbour stage's time on the dense
/// packing.
pub struct VerletCheck<'a> {
    /// The Verlet list's build.
    verlet: ListCheck<'a>,
    /// The near list's filtering (`contact::near`); `None` in a world that
    /// keeps none.
    near: Option<ListCheck<'a>>,
}

/// Positions a pair list was made at, and how far a body may move from
/// them before the list may miss a pair.
#[derive(Clone, Copy)]
struct ListCheck<'a> {
    /// Positions when the list was made; `None` when the bodies are not
    /// those of that time (bodies were added since, or a snapshot was read
    /// that does not keep them), and the list is due again.
    made_at: Option<&'a [DVec3]>,
    /// Half the list's skin, m.
    half_skin: f64,
}

impl<'a> ListCheck<'a> {
    fn new(made_at: &'a [DVec3], skin: f64, n: usize) -> Self {
        ListCheck {
            made_at: (made_at.len() == n).then_some(made_at),
            half_skin: 0.5 * skin,
        }
    }

    /// Whether a body of the run `x`, the bodies from `base`, moved more
    /// than half the skin since the list was made (so that a pair may have
    /// come within reach unlisted).
    #[inline]
    fn beyond_half_skin(&self, x: &[DVec3], base: usize) -> bool {
        let Some(made_at) = self.made_at else {
            return true;
        };
        let reach2 = self.half_skin * self.half_skin;
        // every body, no early exit: a branch-free loop the compiler
        // vectorizes (with `any` it added about 12 µs to a 1-thread step of
        // the dense packing, as much as the separate pass had cost)
        x.iter()
            .zip(&made_at[base..base + x.len()])
            .fold(false, |beyond, (p, q)| {
                beyond | (p.distance_squared(*q) > reach2)
            })
    }
}

impl<'a> VerletCheck<'a> {
    /// The check of `n` bodies against the build at `position_at_build`
    /// with Verlet skin `skin`, and against the filtering at `near.0` with
    /// near skin `near.1` where the world keeps a near list.
    pub fn new(
        position_at_build: &'a [DVec3],
        skin: f64,
        near: Option<(&'a [DVec3], f64)>,
        n: usize,
    ) -> Self {
        VerletCheck {
            verlet: ListCheck::new(position_at_build, skin, n),
            near: near.map(|(at, skin)| ListCheck::new(at, skin, n)),
        }
    }

    /// How far the bodies of the run `x`, the bodies from `base`, moved
    /// since the lists were made.
    #[inline]
    pub fn moved(&self, x: &[DVec3], base: usize) -> Moved {
        Moved {
            beyond_half_skin: self.verlet.beyond_half_skin(x, base),
            beyond_half_near_skin: self.near.is_some_and(|near| near.beyond_half_skin(x, base)),
        }
    }
}

/// Whether some body moved beyond what a pair list covers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Moved {
    /// Beyond half the Verlet skin since the last build: the grid is due.
    pub beyond_half_skin: bool,
    /// Beyond half the near skin since the last filtering: the near list
    /// is due.
    pub beyond_half_near_skin: bool,
}

impl Moved {
    /// What two runs of bodies found together.
    pub fn or(self, other: Moved) -> Moved {
        Moved {
            beyond_half_skin: self.beyond_half_skin | other.beyond_half_skin,
            beyond_half_near_skin: self.beyond_half_near_skin | other.beyond_half_near_skin,
        }
    }
}

/// What the drift pass found.
#[derive(Debug, Clone, Copy)]
pub struct DriftCheck {
    /// Every new position is certainly finite ([`sum_is_finite`]).
    pub positions_finite: bool,
    /// How far bodies moved since the lists were made ([`VerletCheck::moved`]).
    pub moved: Moved,
}

impl DriftCheck {
    /// What a pass over no bodies finds: nothing moved, nothing not finite.
    pub const NOTHING: DriftCheck = DriftCheck {
        positions_finite: true,
        moved: Moved {
            beyond_half_skin: false,
            beyond_half_near_skin: false,
        },
    };

    /// What two runs of bodies found together.
    pub fn and(self, other: DriftCheck) -> DriftCheck {
        DriftCheck {
            positions_finite: self.positions_finite & other.positions_finite,
            moved: self.moved.or(other.moved),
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

/// First half kick and drift of the free spheres `run` (the clumps move
/// their own members), checking the new positions against `verlet` in the
/// same pass.
pub fn kick_drift(
    inp: &KickInputs,
    s: &StepStart,
    dt: f64,
    out: Drifted,
    run: Range<usize>,
    verlet: &VerletCheck,
) -> DriftCheck {
    let local = inp.local_damping > 0.0;
    out.position[run.clone()]
        .par_chunks_mut(CHUNK)
        .zip(out.velocity[run.clone()].par_chunks_mut(CHUNK))
        .zip(out.angular_velocity[run.clone()].par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, ((x, v), w))| {
            let base = run.start + c * CHUNK;
            let n = x.len();
            let (v, w) = (&mut v[..n], &mut w[..n]);
            let chunk = s.chunk(base, n);
            let masses = inp.chunk(base, n);
            for k in 0..n {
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
                moved: verlet.moved(x, base),
            }
        })
        .reduce(|| DriftCheck::NOTHING, DriftCheck::and)
}

/// Second half kick in place: v(t+dt) from v(t+dt/2) and the new forces, of
/// the free spheres `run`; returns whether every new velocity is certainly
/// finite (as [`kick_drift`]).
pub fn kick(
    inp: &KickInputs,
    (force, torque): (&[DVec3], &[DVec3]),
    dt: f64,
    (velocity, angular_velocity): (&mut [DVec3], &mut [DVec3]),
    run: Range<usize>,
) -> bool {
    let local = inp.local_damping > 0.0;
    velocity[run.clone()]
        .par_chunks_mut(CHUNK)
        .zip(angular_velocity[run.clone()].par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (v, w))| {
            let base = run.start + c * CHUNK;
            let n = v.len();
            let w = &mut w[..n];
            let (force, torque) = (&force[base..base + n], &torque[base..base + n]);
            let masses = inp.chunk(base, n);
            for k in 0..n {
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
    /// one step of 1 ms, checked against a build where they all were with
    /// Verlet skin `skin`, and a near list filtered there with a quarter of it.
    fn drift(n: usize, moving: usize, speed: f64, skin: f64) -> DriftCheck {
        drift_run(0..n, n, moving, speed, skin).0
    }

    /// [`drift`] of the bodies `run` only, with the new positions of all.
    fn drift_run(
        run: Range<usize>,
        n: usize,
        moving: usize,
        speed: f64,
        skin: f64,
    ) -> (DriftCheck, Vec<DVec3>) {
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
        let verlet = VerletCheck::new(&position, skin, Some((&position, 0.25 * skin)), n);
        let found = kick_drift(&inputs, &start, 1e-3, out, run, &verlet);
        (found, x)
    }

    #[test]
    fn a_run_of_bodies_drifts_only_those_and_checks_them_against_their_own_build_positions() {
        let n = 2 * CHUNK + 9;
        let run = CHUNK + 3..n - 4;
        let unwritten = DVec3::ZERO;
        for moving in [run.start, run.start + CHUNK, run.end - 1] {
            let (found, x) = drift_run(run.clone(), n, moving, 1.0, 1e-3);
            assert!(found.moved.beyond_half_skin, "body {moving}");
            assert_eq!(x[moving], DVec3::new(moving as f64, 1e-3, 0.0));
            assert_eq!(x[run.start - 1], unwritten);
            assert_eq!(x[run.end], unwritten);
            assert_eq!(x[run.end - 2].x, (run.end - 2) as f64);
        }
        // a body outside the run is not the run's to move or to find
        for moving in [0, run.start - 1, run.end] {
            let (found, x) = drift_run(run.clone(), n, moving, 1.0, 1e-3);
            assert_eq!(found.moved, Moved::default(), "body {moving}");
            assert_eq!(x[moving], unwritten);
        }
    }

    #[test]
    fn the_drift_pass_finds_a_body_beyond_half_of_either_skin_in_any_chunk() {
        let n = 3 * CHUNK + 17;
        for moving in [0, CHUNK - 1, CHUNK, 2 * CHUNK + 5, n - 1] {
            // half skins of 0.5 mm (Verlet) and 0.125 mm (near): 1 mm in
            // the step is beyond both, 0.4 mm beyond the near one only,
            // 0.1 mm beyond neither
            let far = drift(n, moving, 1.0, 1e-3);
            assert!(far.moved.beyond_half_skin, "body {moving}");
            assert!(far.moved.beyond_half_near_skin, "body {moving}");
            assert!(far.positions_finite);
            let between = drift(n, moving, 0.4, 1e-3).moved;
            assert!(!between.beyond_half_skin, "body {moving}");
            assert!(between.beyond_half_near_skin, "body {moving}");
            assert_eq!(drift(n, moving, 0.1, 1e-3).moved, Moved::default());
        }
    }

    #[test]
    fn a_check_against_another_set_of_bodies_always_calls_for_the_list_again() {
        let built = vec![DVec3::ZERO; 4];
        let (four, five) = (vec![DVec3::ZERO; 4], vec![DVec3::ZERO; 5]);
        let check = VerletCheck::new(&built, 1.0, None, 5).moved(&five, 0);
        assert!(check.beyond_half_skin && !check.beyond_half_near_skin);
        // a snapshot read keeps no filtering positions
        let unfiltered = VerletCheck::new(&built, 1.0, Some((&[], 0.25)), 4).moved(&four, 0);
        assert!(!unfiltered.beyond_half_skin && unfiltered.beyond_half_near_skin);
        let same = VerletCheck::new(&built, 1.0, Some((&built, 0.25)), 4);
        assert_eq!(same.moved(&[DVec3::X * 0.1; 4], 0), Moved::default());
        // strictly beyond: exactly half the skin away is still covered
        let half = same.moved(&[DVec3::X * 0.5; 4], 0);
        assert!(!half.beyond_half_skin && half.beyond_half_near_skin);
        assert!(same.moved(&[DVec3::X * 0.5001; 4], 0).beyond_half_skin);
        assert!(!same.moved(&[DVec3::X * 0.125; 4], 0).beyond_half_near_skin);
        assert!(same.moved(&[DVec3::X * 0.1251; 4], 0).beyond_half_near_skin);
    }
}
