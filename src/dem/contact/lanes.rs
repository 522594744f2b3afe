//! The touching sphere pairs of a chunk, four at a time in SIMD lanes.
//!
//! Most touching pairs of a packing take one path through the contact law: a
//! contact that touched last step, neither starting nor ending within this
//! one, in compression and sticking. Four such pairs of one material pair are
//! evaluated here together with the same IEEE operations, in the same order,
//! as [`super::pairs`] and [`super::law::evaluate`] apply to each, so every
//! result is bit for bit the same (the tests of `pairs` hold the two to that
//! on every SIMD level the processor has). A lane that leaves that path is
//! handed back to the scalar code, which stays the reference for every case.
//!
//! Why: the law is bound by its square roots and divisions, which a processor
//! issues one per several cycles; four in one instruction cost about as much
//! as one. `fearless_simd` picks the widest instructions the processor has
//! at run time; nothing fuses a multiply with an add, so every level, its
//! scalar fallback included, gives the same bits.

use fearless_simd::{f64x4, mask64x4, Simd, SimdBase, SimdFloat};
use glam::DVec3;

use super::law::{Effects, NormalLaw};
use super::pairs::PairInputs;
use super::params::PairParams;
use super::store::{PairOutput, PairState};

/// Lanes per group.
pub const LANES: usize = 4;

/// A 3-vector per lane.
#[derive(Clone, Copy)]
pub(super) struct V3<S: Simd> {
    pub(super) x: f64x4<S>,
    pub(super) y: f64x4<S>,
    pub(super) z: f64x4<S>,
}

impl<S: Simd> V3<S> {
    /// Loads lane values.
    #[inline(always)]
    fn load(simd: S, v: &[DVec3; LANES]) -> Self {
        V3 {
            x: f64x4::from_slice(simd, &v.map(|v| v.x)),
            y: f64x4::from_slice(simd, &v.map(|v| v.y)),
            z: f64x4::from_slice(simd, &v.map(|v| v.z)),
        }
    }

    /// The lanes as vectors.
    #[inline(always)]
    pub(super) fn lanes(self, simd: S) -> [DVec3; LANES] {
        let (x, y, z) = (
            simd.as_array_f64x4(self.x),
            simd.as_array_f64x4(self.y),
            simd.as_array_f64x4(self.z),
        );
        std::array::from_fn(|l| DVec3::new(x[l], y[l], z[l]))
    }

    /// As glam's `DVec3::dot`.
    #[inline(always)]
    pub(super) fn dot(self, o: Self) -> f64x4<S> {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// As glam's `DVec3::cross`.
    #[inline(always)]
    fn cross(self, o: Self) -> Self {
        V3 {
            x: self.y * o.z - o.y * self.z,
            y: self.z * o.x - o.z * self.x,
            z: self.x * o.y - o.x * self.y,
        }
    }

    #[inline(always)]
    fn scale(self, s: f64x4<S>) -> Self {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }

    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }

    #[inline(always)]
    pub(super) fn sub(self, o: Self) -> Self {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

/// Lanes as a bit set, lane l at bit l.
#[inline(always)]
pub(super) fn bits<S: Simd>(simd: S, m: mask64x4<S>) -> u8 {
    let a = simd.as_array_mask64x4(m);
    (0..LANES).fold(0, |b, l| b | (u8::from(a[l] != 0) << l))
}

/// Lane values `f(l)`.
#[inline(always)]
pub(super) fn gather<S: Simd>(simd: S, f: impl Fn(usize) -> f64) -> f64x4<S> {
    f64x4::from_slice(simd, &[f(0), f(1), f(2), f(3)])
}

/// Lane vectors `f(l)`.
#[inline(always)]
pub(super) fn gather3<S: Simd>(simd: S, f: impl Fn(usize) -> DVec3) -> V3<S> {
    V3::load(simd, &[f(0), f(1), f(2), f(3)])
}

/// The committed histories of one chunk's pairs that the lanes read, indexed
/// by the pair's place in the chunk.
pub struct ChunkHistory<'c> {
    /// Tangential displacements (empty without friction).
    pub shear: &'c [DVec3],
    /// Dashpot rate memories (empty without damping).
    pub rate_memory: &'c [f64],
}

impl<'c> ChunkHistory<'c> {
    /// The histories of the `n` pairs from slot `base` that the effects `E`
    /// keep. Made inside the loop's function, the two share one length, so a
    /// lane's index is checked once for both (as `BodyView::same_length`).
    #[inline(always)]
    pub fn of<E: Effects>(old: &'c PairState, base: usize, n: usize) -> Self {
        ChunkHistory {
            shear: if E::FRICTION {
                &old.shear[base..base + n]
            } else {
                &[]
            },
            rate_memory: if E::DAMPING {
                &old.rate_memory[base..base + n]
            } else {
                &[]
            },
        }
    }
}

/// One group's inputs, gathered per lane.
pub struct Group<'p> {
    /// The pairs' indices in their chunk.
    pub index: [usize; LANES],
    /// First and second bodies.
    pub body: [[usize; 2]; LANES],
    /// Minimum-image separations, first body to second.
    pub separation: [DVec3; LANES],
    /// The material pair all four share.
    pub params: &'p PairParams,
}

/// What the lanes produced: per lane the outputs, or the lanes (bit set) the
/// scalar code must redo.
pub struct GroupResult {
    /// Output per lane.
    pub output: [PairOutput; LANES],
    /// Tangential displacement per lane (zero without friction).
    pub shear: [DVec3; LANES],
    /// Rate memory per lane (zero without damping).
    pub rate_memory: [f64; LANES],
    /// Lanes off the common path, to be evaluated by the scalar code.
    pub redo: u8,
}

/// Evaluates a group of four touching pairs.
#[inline(always)]
pub fn evaluate_group<S: Simd, L: NormalLaw, E: Effects>(
    simd: S,
    inp: &PairInputs,
    old: &ChunkHistory,
    g: &Group,
) -> GroupResult {
    let b = &inp.bodies.same_length();
    let p = g.params;
    let dt = inp.dt;
    let splat = |v: f64| f64x4::splat(simd, v);
    let [i, j] = [0, 1].map(|s| g.body.map(|ij| ij[s]));
    let ri = gather(simd, |l| b.radius[i[l]]);
    let rj = gather(simd, |l| b.radius[j[l]]);
    let d = V3::load(simd, &g.separation);
    let reach = ri + rj;
    let dist = d.dot(d).sqrt();
    let normal = d.scale(splat(1.0) / dist);
    let inv_reach = splat(1.0) / reach;
    let lever_i = dist * ri * inv_reach;
    let lever_j = dist - lever_i;
    let wi = gather3(simd, |l| b.angular_velocity[i[l]]);
    let wj = gather3(simd, |l| b.angular_velocity[j[l]]);
    let v_i = gather3(simd, |l| b.velocity[i[l]]).add(wi.cross(normal.scale(lever_i)));
    let v_j = gather3(simd, |l| b.velocity[j[l]]).sub(wj.cross(normal.scale(lever_j)));
    let rel_vel = v_j.sub(v_i);
    let overlap = reach - dist;
    let r_star = ri * rj * inv_reach;
    let m_star =
        splat(1.0) / (gather(simd, |l| b.inv_mass[i[l]]) + gather(simd, |l| b.inv_mass[j[l]]));
    // law::evaluate
    let (elastic_force, k_normal, k_tangential) = L::stiffness_lanes(simd, p, overlap, r_star);
    let root = if E::DAMPING {
        (m_star * k_normal).sqrt()
    } else {
        splat(0.0)
    };
    let dot = rel_vel.dot(normal);
    let rate = -dot;
    let h = splat(0.5 * dt) / m_star;
    let c = splat(p.normal_dashpot) * root;
    // law::normal_force, for a contact that touched last step
    let others = if E::DAMPING {
        splat(0.5) * rate + gather(simd, |l| old.rate_memory[g.index[l]])
    } else {
        splat(0.0)
    };
    let rate_end = (rate + others - h * elastic_force) / (splat(1.0) + c * h);
    let half = splat(0.5) * rate_end * splat(dt);
    let zero = splat(0.0);
    let starts = (overlap - rate * splat(dt)).simd_le(zero) & rate_end.simd_gt(zero);
    let ends = (overlap + splat(2.0) * half).simd_le(zero) & rate_end.simd_lt(zero);
    let pushed = if E::DAMPING {
        elastic_force + c * rate_end
    } else {
        elastic_force
    };
    // a clamped force (a dashpot pulling), a contact that starts or ends
    // within the step, or no overlap at all go to the scalar code
    let pressed = pushed.simd_gt(zero) & overlap.simd_gt(zero);
    let mut redo = starts | ends | simd.not_mask64x4(pressed);
    // unclamped: the force is positive in every lane kept
    let f_n = pushed;
    let mut force = normal.scale(-f_n);
    let mut xi = V3 {
        x: zero,
        y: zero,
        z: zero,
    };
    if E::FRICTION {
        let v_t = rel_vel.sub(normal.scale(dot));
        // law::rotate_into_plane, for a history that neither is zero nor
        // stands along the normal
        let shear = gather3(simd, |l| old.shear[g.index[l]]);
        let len2 = shear.dot(shear);
        let projected = shear.sub(normal.scale(shear.dot(normal)));
        let p2 = projected.dot(projected);
        redo |= len2.simd_eq(zero) | p2.simd_eq(zero);
        xi = projected
            .scale((len2 / p2).sqrt())
            .add(v_t.scale(splat(dt)));
        let spring = xi.scale(k_tangential);
        let cap = splat(p.friction) * f_n;
        let cap2 = cap * cap;
        redo |= spring.dot(spring).simd_gt(cap2);
        let tangential = if E::DAMPING {
            let total = spring.add(v_t.scale(splat(p.shear_dashpot) * root));
            redo |= total.dot(total).simd_gt(cap2);
            total
        } else {
            spring
        };
        force = force.add(tangential);
    }
    let arm = normal.cross(force).scale(dist * inv_reach);
    let rate_memory = h * f_n - splat(0.5) * rate;
    let (force, arm) = (force.lanes(simd), arm.lanes(simd));
    GroupResult {
        output: std::array::from_fn(|l| PairOutput {
            force: force[l],
            arm: arm[l],
        }),
        shear: xi.lanes(simd),
        rate_memory: if E::DAMPING {
            simd.as_array_f64x4(rate_memory)
        } else {
            [0.0; LANES]
        },
        redo: bits(simd, redo),
    }
}

/// Every SIMD level this processor runs, for the tests that hold each to the
/// scalar code's bits.
#[cfg(test)]
pub(super) fn levels() -> Vec<fearless_simd::Level> {
    use fearless_simd::Level;
    let best = Level::new();
    let mut levels = vec![Level::baseline(), best];
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    levels.extend(best.as_sse4_2().map(Level::Sse4_2));
    levels
}
