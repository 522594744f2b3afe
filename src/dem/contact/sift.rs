//! Sorting a chunk's Verlet pairs into those that touch and those that do
//! not, four pairs at a time in SIMD lanes.
//!
//! Every pair of the list is looked at every step, and about four in ten of
//! a settled packing's do not touch; done one pair at a time, the minimum
//! image's six compares per pair make this sort a large part of a step. In
//! lanes what is left is its loads and stores, not its arithmetic.
//! The lanes apply the same IEEE operations in the same order as
//! [`separation`], so the separations and the verdicts are bit for bit the
//! same; the pairs that make no whole group of four take the scalar path.

use fearless_simd::{f64x4, Select, Simd, SimdBase, SimdFloat};
use glam::DVec3;

use super::lanes::{bits, gather, gather3, LANES, V3};
use super::pairs::{separation, PairInputs, CHUNK};

/// Where a chunk's pairs went: chunk indices of the pairs that touch, with
/// their separations, and of those that do not, each in list order.
pub struct Sifted<'b> {
    /// Chunk indices of the pairs that touch.
    pub hits: &'b mut [u16; CHUNK],
    /// Minimum-image separation (first body to second) of each hit.
    pub seps: &'b mut [DVec3; CHUNK],
    /// Chunk indices of the pairs that do not touch.
    pub misses: &'b mut [u16; CHUNK],
}

impl Sifted<'_> {
    /// Files chunk pair `n`, separation `d`, after the `n` pairs before it,
    /// `n_hits` of which touched; without a branch on `touches` (it goes
    /// either way at random). A method, not a closure, so that it inlines
    /// into the lanes' target features.
    ///
    /// Both places are below `n` < [`CHUNK`]; taken modulo `CHUNK` (a power
    /// of two, so one `and`), they are known to be inside the buffers, and
    /// the three stores need no bounds checks: they were a tenth of the
    /// sift's instructions.
    #[inline(always)]
    fn record(&mut self, n_hits: &mut usize, n: usize, d: DVec3, touches: bool) {
        let (hit, miss) = (*n_hits % CHUNK, (n - *n_hits) % CHUNK);
        self.hits[hit] = n as u16;
        self.seps[hit] = d;
        self.misses[miss] = n as u16;
        *n_hits += usize::from(touches);
    }
}

/// Sorts the chunk's pairs `here` (at most [`CHUNK`]) into `out`; returns
/// how many touch and how many do not. `out` is taken by value so that its
/// slices live in registers, not behind a pointer that every store would
/// make the compiler read again.
#[inline(always)]
pub fn sift<S: Simd>(
    simd: S,
    inp: &PairInputs,
    here: &[[u32; 2]],
    mut out: Sifted,
) -> (usize, usize) {
    assert!(here.len() <= CHUNK, "a chunk holds at most {CHUNK} pairs");
    let b = &inp.bodies.same_length();
    let (size, half) = inp.period.size_and_half();
    let mut n_hits = 0;
    let (quads, tail) = here.as_chunks::<LANES>();
    for (q, quad) in quads.iter().enumerate() {
        let [i, j] = [0, 1].map(|s| quad.map(|ij| ij[s] as usize));
        let raw = gather3(simd, |l| b.position[j[l]]).sub(gather3(simd, |l| b.position[i[l]]));
        let d = V3 {
            x: fold(simd, raw.x, size.x, half.x),
            y: fold(simd, raw.y, size.y, half.y),
            z: fold(simd, raw.z, size.z, half.z),
        };
        let reach = gather(simd, |l| b.radius[i[l]]) + gather(simd, |l| b.radius[j[l]]);
        let touches = bits(simd, d.dot(d).simd_lt(reach * reach));
        for (l, d) in d.lanes(simd).into_iter().enumerate() {
            out.record(&mut n_hits, q * LANES + l, d, touches & (1 << l) != 0);
        }
    }
    let first = here.len() - tail.len();
    for (k, &[i, j]) in tail.iter().enumerate() {
        let (d, touches) = separation(inp, i as usize, j as usize);
        out.record(&mut n_hits, first + k, d, touches);
    }
    (n_hits, here.len() - n_hits)
}

/// As `Periodicity::min_image` on one axis (period `l`, half of it `h`),
/// per lane. A function, not a closure: a closure does not inherit the
/// caller's target features, and its intrinsics would not inline.
#[inline(always)]
fn fold<S: Simd>(simd: S, d: f64x4<S>, l: f64, h: f64) -> f64x4<S> {
    let (far, near, period) = (
        f64x4::splat(simd, h),
        f64x4::splat(simd, -h),
        f64x4::splat(simd, l),
    );
    d.simd_gt(far)
        .select(d - period, d.simd_lt(near).select(d + period, d))
}
