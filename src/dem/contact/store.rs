//! The contact store: one slot per Verlet pair, holding that pair's history and
//! the force it produced this step, plus the per-body index that gathers pair
//! forces in a fixed order (no atomics, no order-dependent sums).
//!
//! A flag per pair says whether it touched; histories are only meaningful
//! where it is set, and histories and outputs are kept zero where it is not
//! (cleared when a pair lets go), so a pair that does not touch costs one byte
//! written per step, the gather sums without looking at flags, and a snapshot
//! holds nothing but state.

use bytemuck::{Pod, Zeroable};
use fearless_simd::{f64x2, f64x4, Simd, SimdBase};
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dem::buffers::{reserve_tight, resize_tight};

/// What one touching pair did to its two bodies this step. Six plain
/// doubles in order (`repr(C)`), so that the gather reads one as a four-lane
/// and a two-lane vector ([`PairSums::of`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, Pod, Zeroable)]
pub struct PairOutput {
    /// Force on the first body (the second gets the opposite), N.
    pub force: DVec3,
    /// n × F scaled by d / (R₁ + R₂): body k's torque from the force is R_k times this.
    pub arm: DVec3,
}

/// Per-pair state one step writes, double-buffered so a failed step leaves the
/// committed state untouched.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PairState {
    /// Whether each pair touches.
    pub touching: Vec<bool>,
    /// Elastic tangential displacement ξ, first body frame (empty without friction), m.
    pub shear: Vec<DVec3>,
    /// Rolling resistance torque on the first body (empty without rolling), N·m.
    pub rolling: Vec<DVec3>,
    /// Whether each pair holds an intact contact bond (empty without bonds).
    pub bonded: Vec<bool>,
    /// What each touching pair keeps for its dashpot's rate prediction
    /// (`law::rate_memory`; empty without damping), m/s.
    pub rate_memory: Vec<f64>,
}

/// Which optional per-pair buffers a world keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Histories {
    /// Tangential displacement (friction or bonds).
    pub shear: bool,
    /// Rolling torque.
    pub rolling: bool,
    /// Bond flags.
    pub bonds: bool,
    /// Dashpot rate memory.
    pub damping: bool,
}

impl PairState {
    /// Sizes the buffers for `n` pairs.
    pub fn resize(&mut self, n: usize, keep: Histories) {
        resize_tight(&mut self.touching, n, false);
        resize_tight(&mut self.shear, if keep.shear { n } else { 0 }, DVec3::ZERO);
        resize_tight(
            &mut self.rolling,
            if keep.rolling { n } else { 0 },
            DVec3::ZERO,
        );
        resize_tight(&mut self.bonded, if keep.bonds { n } else { 0 }, false);
        resize_tight(&mut self.rate_memory, if keep.damping { n } else { 0 }, 0.0);
    }

    /// Zeroes the tangential springs of the pairs a bond does not hold
    /// (friction switched off; a bond's own shear stays).
    pub fn release_springs(&mut self) {
        for (p, shear) in self.shear.iter_mut().enumerate() {
            if !self.bonded.get(p).copied().unwrap_or(false) {
                *shear = DVec3::ZERO;
            }
        }
    }

    /// Empties the buffers, keeping their allocations.
    fn clear(&mut self) {
        self.touching.clear();
        self.shear.clear();
        self.rolling.clear();
        self.bonded.clear();
        self.rate_memory.clear();
    }

    /// Copies pair `k`'s state in `from` into pair `p`, in the buffers both keep.
    fn copy_pair(&mut self, p: usize, from: &PairState, k: usize) {
        fn copy<T: Copy>(to: &mut [T], p: usize, from: &[T], k: usize) {
            if let (Some(t), Some(f)) = (to.get_mut(p), from.get(k)) {
                *t = *f;
            }
        }
        self.touching[p] = from.touching[k];
        copy(&mut self.shear, p, &from.shear, k);
        copy(&mut self.rolling, p, &from.rolling, k);
        copy(&mut self.bonded, p, &from.bonded, k);
        copy(&mut self.rate_memory, p, &from.rate_memory, k);
    }

    /// Heap bytes held (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.touching.capacity()
            + self.bonded.capacity()
            + (self.shear.capacity() + self.rolling.capacity()) * std::mem::size_of::<DVec3>()
            + self.rate_memory.capacity() * std::mem::size_of::<f64>()
    }

    /// The buffers this state keeps.
    pub fn histories(&self) -> Histories {
        Histories {
            shear: !self.shear.is_empty(),
            rolling: !self.rolling.is_empty(),
            bonds: !self.bonded.is_empty(),
            damping: !self.rate_memory.is_empty(),
        }
    }
}

/// Verlet pairs with their histories, sorted by (first, second).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PairStore {
    /// Body indices, first < second.
    pub pairs: Vec<[u32; 2]>,
    /// Committed state of the last completed step.
    pub state: PairState,
    /// This step's output per pair, zero where the pair does not touch.
    pub out: Vec<PairOutput>,
    /// This step's rolling torque on the first body per pair (empty without rolling).
    pub rolling_out: Vec<DVec3>,
    /// Pairs whose first body is b: `first_start[b]..first_start[b + 1]`.
    first_start: Vec<u32>,
    /// Pairs whose second body is b: `second[second_start[b]..second_start[b + 1]]`.
    second_start: Vec<u32>,
    second: Vec<u32>,
}

impl PairStore {
    /// Replaces the pair list by `found` (sorted by (first, second)), carrying
    /// over the state of pairs present in both. The carried state is written
    /// into `spare`, whose contents are not state (the step's output buffer,
    /// rewritten by every pair stage), and `spare` gets the old state's
    /// buffers back. Intact bonds stay listed however far their bodies have
    /// been pulled apart.
    pub fn rebuild(
        &mut self,
        found: impl Iterator<Item = [u32; 2]> + Clone,
        n_bodies: usize,
        keep: Histories,
        spare: &mut PairState,
    ) {
        if keep.bonds {
            let bonded: Vec<[u32; 2]> = self
                .pairs
                .iter()
                .zip(&self.state.bonded)
                .filter(|(_, &b)| b)
                .map(|(p, _)| *p)
                .collect();
            let listed = SortedUnion {
                a: found.peekable(),
                b: bonded.iter().copied().peekable(),
            };
            self.adopt(listed, n_bodies, keep, spare);
        } else {
            self.adopt(found, n_bodies, keep, spare);
        }
    }

    /// This store as a store listing `wider` would be (`wider` sorted by
    /// (first, second) and holding every pair listed here): the pairs
    /// listed here keep their state and outputs, the others get zeros, which
    /// is what they hold where they do not touch. A snapshot keeps the near
    /// list's store in the Verlet list's form this way (`contact::near`).
    pub fn widened(&self, wider: impl Iterator<Item = [u32; 2]> + Clone) -> PairStore {
        let n = wider.clone().count();
        let keep = self.state.histories();
        let mut wide = PairStore::default();
        wide.state.resize(n, keep);
        wide.out = vec![PairOutput::default(); n];
        wide.rolling_out = vec![DVec3::ZERO; if keep.rolling { n } else { 0 }];
        let (old, new) = (&self.state, &mut wide.state);
        let mut k = 0;
        for (p, pair) in wider.clone().enumerate() {
            if self.pairs.get(k) != Some(&pair) {
                continue;
            }
            new.copy_pair(p, old, k);
            wide.out[p] = self.out[k];
            if keep.rolling {
                wide.rolling_out[p] = self.rolling_out[k];
            }
            k += 1;
        }
        assert_eq!(
            k,
            self.pairs.len(),
            "the wider list holds every pair listed here"
        );
        wide.pairs = wider.collect();
        wide.index(self.first_start.len().saturating_sub(1));
        wide
    }

    /// [`Self::rebuild`] once the new list is complete.
    fn adopt(
        &mut self,
        new_pairs: impl Iterator<Item = [u32; 2]> + Clone,
        n_bodies: usize,
        keep: Histories,
        spare: &mut PairState,
    ) {
        let n = new_pairs.clone().count();
        let old = &self.state;
        let fresh = spare;
        fresh.clear();
        fresh.resize(n, keep);
        let mut k = 0;
        for (p, pair) in new_pairs.clone().enumerate() {
            while k < self.pairs.len() && self.pairs[k] < pair {
                k += 1;
            }
            if k < self.pairs.len() && self.pairs[k] == pair && old.touching.get(k) == Some(&true) {
                fresh.copy_pair(p, old, k);
            }
        }
        // carried-over contacts get their outputs back at the next evaluation
        std::mem::swap(&mut self.state, fresh);
        self.pairs.clear();
        reserve_tight(&mut self.pairs, n);
        self.pairs.extend(new_pairs);
        self.out.clear();
        resize_tight(&mut self.out, n, PairOutput::default());
        self.rolling_out.clear();
        resize_tight(
            &mut self.rolling_out,
            if keep.rolling { n } else { 0 },
            DVec3::ZERO,
        );
        self.index(n_bodies);
    }

    fn index(&mut self, n_bodies: usize) {
        for v in [&mut self.first_start, &mut self.second_start] {
            v.clear();
            resize_tight(v, n_bodies + 1, 0);
        }
        for [i, j] in &self.pairs {
            self.first_start[*i as usize + 1] += 1;
            self.second_start[*j as usize + 1] += 1;
        }
        for b in 0..n_bodies {
            self.first_start[b + 1] += self.first_start[b];
            self.second_start[b + 1] += self.second_start[b];
        }
        self.second.clear();
        resize_tight(&mut self.second, self.pairs.len(), 0);
        // fill the second-body lists in pair order, walking a cursor per body
        let mut cursor = self.second_start.clone();
        for (p, [_, j]) in self.pairs.iter().enumerate() {
            let slot = &mut cursor[*j as usize];
            self.second[*slot as usize] = p as u32;
            *slot += 1;
        }
    }

    /// The pair sums of the `n` bodies from `base`.
    #[inline]
    pub fn sums(&self, base: usize, n: usize) -> PairSums<'_> {
        PairSums {
            first_start: &self.first_start[base..=base + n],
            second_start: &self.second_start[base..=base + n],
            second: &self.second,
            out: &self.out,
            rolling_out: &self.rolling_out,
        }
    }

    /// Every body's pair force and summed arm (its pair torque before the
    /// factor of its radius) from the pairs `touching` marks, into `force`
    /// and `arm`: bit for bit what [`PairSums::of`] sums, in its order (a
    /// body's pairs as the first body in pair order, then those as the
    /// second in pair order, its second-body list's order). For a store
    /// without rolling torques, which [`PairSums::of`] sums apart.
    ///
    /// Why it walks the pairs rather than the bodies: where few pairs touch
    /// (a bed of clumps, most of whose member spheres touch nothing),
    /// looking up each body's two ranges and its pairs' flags, with a
    /// branch mispredicted at nearly every body, costs more than the sums.
    pub fn sums_of_touching(&self, touching: &[bool], force: &mut [DVec3], arm: &mut [DVec3]) {
        const BODIES_PER_TASK: usize = 4096;
        debug_assert!(
            self.rolling_out.is_empty(),
            "rolling torques are summed apart"
        );
        // as the first body: each run of bodies holds its own run of pairs
        force
            .par_chunks_mut(BODIES_PER_TASK)
            .zip(arm.par_chunks_mut(BODIES_PER_TASK))
            .enumerate()
            .for_each(|(c, (f, a))| {
                let base = c * BODIES_PER_TASK;
                f.fill(DVec3::ZERO);
                a.fill(DVec3::ZERO);
                let run =
                    self.first_start[base] as usize..self.first_start[base + f.len()] as usize;
                for p in run.filter(|&p| touching[p]) {
                    let (k, o) = (self.pairs[p][0] as usize - base, &self.out[p]);
                    f[k] += o.force;
                    a[k] += o.arm;
                }
            });
        // as the second body: one pass in pair order (the touching pairs
        // are few, and a body's would be scattered across the list)
        for p in (0..self.pairs.len()).filter(|&p| touching[p]) {
            let (k, o) = (self.pairs[p][1] as usize, &self.out[p]);
            force[k] -= o.force;
            arm[k] += o.arm;
        }
    }

    /// Zeroes every output (after a failed step, whose outputs are not state).
    pub fn clear_outputs(&mut self) {
        self.out.fill(PairOutput::default());
        self.rolling_out.fill(DVec3::ZERO);
    }

    /// Number of touching pairs at the last completed step.
    pub fn touching(&self) -> usize {
        self.state.touching.iter().filter(|&&t| t).count()
    }

    /// Heap bytes held (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.pairs.capacity() * 8
            + self.state.heap_bytes()
            + self.out.capacity() * std::mem::size_of::<PairOutput>()
            + self.rolling_out.capacity() * 24
            + (self.first_start.capacity() + self.second_start.capacity() + self.second.capacity())
                * 4
    }
}

/// The index of a run of bodies' pairs, cut to the run so that summing its
/// body `k` checks `k` once, not once per index array.
pub struct PairSums<'a> {
    first_start: &'a [u32],
    second_start: &'a [u32],
    second: &'a [u32],
    out: &'a [PairOutput],
    rolling_out: &'a [DVec3],
}

impl PairSums<'_> {
    /// Sum of pair forces and torques on the run's body `k` (radius `r`), in
    /// pair order, over the pairs `p` that `counts`: every pair, or (with
    /// this step's touching flags) only those that touch.
    ///
    /// Each output is added as a four-lane vector (force, arm x) and a
    /// two-lane one (arm y, z), a pair where `k` is the second body with its
    /// force lanes negated first: x − y and x + (−y) are the same IEEE
    /// operation, so the sums are bit for bit those of adding component by
    /// component, in a third of the instructions. Why: the gather is a large
    /// part of a step on a dense packing, most of it loads and adds of
    /// single components.
    ///
    /// The outputs of a pair that does not touch are zeros, and a sum that
    /// starts at +0 is never −0, so skipping them changes no bit. Why skip:
    /// in a loose bed (a falling column) most listed pairs do not touch,
    /// and reading their 48-byte outputs, the second bodies' scattered
    /// across the list, costs more than the sums. Where most touch, a look
    /// at each flag costs more than it saves, so with `|_| true` it
    /// compiles away.
    #[inline(always)]
    pub fn of<S: Simd>(
        &self,
        simd: S,
        k: usize,
        r: f64,
        counts: impl Fn(usize) -> bool,
    ) -> (DVec3, DVec3) {
        let first = self.first_start[k] as usize..self.first_start[k + 1] as usize;
        let second = &self.second[self.second_start[k] as usize..self.second_start[k + 1] as usize];
        let out: &[[f64; 6]] = bytemuck::cast_slice(self.out);
        let (mut head, mut tail) = (f64x4::splat(simd, 0.0), f64x2::splat(simd, 0.0));
        for (p, o) in first.clone().zip(&out[first.clone()]) {
            if counts(p) {
                head += f64x4::from_slice(simd, &o[..4]);
                tail += f64x2::from_slice(simd, &o[4..]);
            }
        }
        let flip = f64x4::from_slice(simd, &[-1.0, -1.0, -1.0, 1.0]);
        for &p in second.iter().filter(|&&p| counts(p as usize)) {
            let o = &out[p as usize];
            head += f64x4::from_slice(simd, &o[..4]) * flip;
            tail += f64x2::from_slice(simd, &o[4..]);
        }
        let (head, tail) = (simd.as_array_f64x4(head), simd.as_array_f64x2(tail));
        let force = DVec3::new(head[0], head[1], head[2]);
        let mut torque = DVec3::new(head[3], tail[0], tail[1]) * r;
        if !self.rolling_out.is_empty() {
            let rolling = &self.rolling_out;
            torque += first
                .filter(|&p| counts(p))
                .map(|p| rolling[p])
                .sum::<DVec3>();
            for &p in second.iter().filter(|&&p| counts(p as usize)) {
                torque -= rolling[p as usize];
            }
        }
        (force, torque)
    }
}

/// The union of two sorted pair sequences without repeats, sorted and
/// without repeats: the pairs found and the intact bonds, merged as the
/// rebuild reads them instead of in a copy of the list.
#[derive(Clone)]
struct SortedUnion<A: Iterator<Item = [u32; 2]>, B: Iterator<Item = [u32; 2]>> {
    a: std::iter::Peekable<A>,
    b: std::iter::Peekable<B>,
}

impl<A: Iterator<Item = [u32; 2]>, B: Iterator<Item = [u32; 2]>> Iterator for SortedUnion<A, B> {
    type Item = [u32; 2];

    fn next(&mut self) -> Option<[u32; 2]> {
        use std::cmp::Ordering;
        match (self.a.peek(), self.b.peek()) {
            (Some(x), Some(y)) => match x.cmp(y) {
                Ordering::Less => self.a.next(),
                Ordering::Greater => self.b.next(),
                Ordering::Equal => {
                    self.b.next();
                    self.a.next()
                }
            },
            (Some(_), None) => self.a.next(),
            (None, _) => self.b.next(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KEEP: Histories = Histories {
        shear: true,
        rolling: false,
        bonds: false,
        damping: false,
    };

    #[test]
    fn rebuilds_keep_buffers_within_a_sixteenth_of_the_largest_list() {
        let mut store = PairStore::default();
        let mut scratch = PairState::default();
        let mut largest = 0;
        // lists that creep up one pair at a time, as a settling packing's do
        for n in [10u32, 11, 12, 13, 40, 41, 20] {
            largest = largest.max(n as usize);
            let list: Vec<[u32; 2]> = (0..n).map(|j| [0, j + 1]).collect();
            store.rebuild(list.iter().copied(), n as usize + 1, KEEP, &mut scratch);
            // the pair stage sizes the step's buffer from the list
            scratch.resize(store.pairs.len(), KEEP);
            for cap in [
                store.out.capacity(),
                store.state.shear.capacity(),
                store.state.touching.capacity(),
                scratch.shear.capacity(),
            ] {
                assert!(
                    cap <= largest + largest / 16,
                    "capacity {cap} after {n} pairs"
                );
            }
        }
    }

    #[test]
    fn a_rebuild_carries_the_history_of_pairs_that_stay() {
        let mut store = PairStore::default();
        let mut scratch = PairState::default();
        store.rebuild([[0, 1], [0, 2], [1, 2]].into_iter(), 3, KEEP, &mut scratch);
        store.state.touching[1] = true;
        store.state.shear[1] = DVec3::new(1.0, 2.0, 3.0);
        store.rebuild([[0, 2], [1, 2]].into_iter(), 3, KEEP, &mut scratch);
        assert_eq!(store.pairs, vec![[0, 2], [1, 2]]);
        assert_eq!(store.state.touching, vec![true, false]);
        assert_eq!(store.state.shear[0], DVec3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn an_intact_bond_stays_listed_in_order_when_the_search_no_longer_finds_it() {
        let keep = Histories {
            bonds: true,
            ..KEEP
        };
        let mut store = PairStore::default();
        let mut scratch = PairState::default();
        store.rebuild([[0, 1], [1, 3], [2, 3]].into_iter(), 4, keep, &mut scratch);
        for p in [0, 1] {
            store.state.touching[p] = true;
            store.state.bonded[p] = true;
        }
        store.state.shear[1] = DVec3::new(0.0, 4.0, 0.0);
        // the search now finds neither bonded pair, and one new pair between them
        store.rebuild([[0, 2], [2, 3]].into_iter(), 4, keep, &mut scratch);
        assert_eq!(store.pairs, vec![[0, 1], [0, 2], [1, 3], [2, 3]]);
        assert_eq!(store.state.bonded, vec![true, false, true, false]);
        assert_eq!(store.state.touching, vec![true, false, true, false]);
        assert_eq!(store.state.shear[2], DVec3::new(0.0, 4.0, 0.0));
        // the gather index follows the merged list
        store.out[2].force = DVec3::X;
        let simd = fearless_simd::Fallback::new();
        assert_eq!(store.sums(0, 4).of(simd, 3, 1.0, |_| true).0, -DVec3::X);
        assert_eq!(store.sums(0, 4).of(simd, 1, 1.0, |_| true).0, DVec3::X);
    }

    /// What [`PairSums::of`] must give: forces, arms and rolling torques
    /// summed component by component, in pair order, over every pair.
    fn component_sums(store: &PairStore, b: u32, r: f64) -> (DVec3, DVec3) {
        let (mut force, mut arm) = (DVec3::ZERO, DVec3::ZERO);
        for (pair, o) in store.pairs.iter().zip(&store.out) {
            if pair[0] == b {
                force += o.force;
                arm += o.arm;
            }
        }
        let mut torque = arm;
        for (pair, o) in store.pairs.iter().zip(&store.out) {
            if pair[1] == b {
                force -= o.force;
                torque += o.arm;
            }
        }
        torque *= r;
        if store.rolling_out.is_empty() {
            return (force, torque);
        }
        let mut rolling = DVec3::ZERO;
        for (pair, t) in store.pairs.iter().zip(&store.rolling_out) {
            if pair[0] == b {
                rolling += *t;
            }
        }
        torque += rolling;
        for (pair, t) in store.pairs.iter().zip(&store.rolling_out) {
            if pair[1] == b {
                torque -= *t;
            }
        }
        (force, torque)
    }

    /// A store of the pairs `list` among `n` bodies, each touching at
    /// random, with random outputs where it touches (magnitudes far apart,
    /// so that the order of the adds shows, and signed zeros) and zeros of
    /// either sign where not, and rolling torques if `rolling`.
    fn random_store(list: &[[u32; 2]], n: u32, rolling: bool, seed: u64) -> (PairStore, Vec<bool>) {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut store = PairStore::default();
        let keep = Histories { rolling, ..KEEP };
        store.rebuild(
            list.iter().copied(),
            n as usize,
            keep,
            &mut PairState::default(),
        );
        let touching: Vec<bool> = list.iter().map(|_| rng.random_bool(0.5)).collect();
        let mut value = |touches: bool| match rng.random_range(0..4) {
            _ if !touches => [0.0, -0.0][rng.random_range(0..2)],
            0 => 0.0,
            1 => -0.0,
            2 => rng.random_range(-1.0..1.0) * 1e12,
            _ => rng.random_range(-1.0..1.0),
        };
        let mut vector = |touches: bool| DVec3::new(value(touches), value(touches), value(touches));
        for (p, &touches) in touching.iter().enumerate() {
            (store.out[p].force, store.out[p].arm) = (vector(touches), vector(touches));
            if rolling {
                store.rolling_out[p] = vector(touches);
            }
        }
        (store, touching)
    }

    fn bits(v: DVec3) -> [u64; 3] {
        v.to_array().map(f64::to_bits)
    }

    #[test]
    fn the_vector_sums_give_the_component_sums_bit_for_bit_on_every_level() {
        let n = 12u32;
        let list: Vec<[u32; 2]> = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| [i, j]))
            .collect();
        let (store, touching) = random_store(&list, n, true, 7);
        for level in crate::dem::contact::lanes::levels() {
            let sums = store.sums(0, n as usize);
            for b in 0..n {
                let r = 0.02 + 0.001 * f64::from(b);
                let want = component_sums(&store, b, r);
                let every =
                    fearless_simd::dispatch!(level, simd => sums.of(simd, b as usize, r, |_| true));
                let skipping = fearless_simd::dispatch!(level, simd => sums.of(simd, b as usize, r, |p| touching[p]));
                for (got, how) in [(every, "every pair"), (skipping, "touching pairs")] {
                    assert_eq!(
                        bits(got.0),
                        bits(want.0),
                        "force on {b} at {level:?}, {how}"
                    );
                    assert_eq!(
                        bits(got.1),
                        bits(want.1),
                        "torque on {b} at {level:?}, {how}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_touching_pairs_walked_give_the_component_sums_bit_for_bit() {
        // more bodies than a task's run of 4096, pairs of near neighbours
        // and of bodies far apart, in different runs
        let n = 4200u32;
        let mut list: Vec<[u32; 2]> = (0..n)
            .flat_map(|i| (i + 1..n.min(i + 3)).map(move |j| [i, j]))
            .collect();
        list.extend(
            (0..n)
                .step_by(7)
                .map(|i| [i, (i * 31 + 4000) % n])
                .filter(|[i, j]| j > &(i + 2)),
        );
        list.sort();
        for seed in 0..3 {
            let (store, touching) = random_store(&list, n, false, seed);
            let (mut force, mut arm) = (vec![DVec3::NAN; n as usize], vec![DVec3::NAN; n as usize]);
            store.sums_of_touching(&touching, &mut force, &mut arm);
            for b in 0..n {
                let r = 0.02 + 1e-5 * f64::from(b);
                let want = component_sums(&store, b, r);
                let k = b as usize;
                assert_eq!(bits(force[k]), bits(want.0), "force on {b}, seed {seed}");
                assert_eq!(bits(arm[k] * r), bits(want.1), "torque on {b}, seed {seed}");
            }
        }
    }
}
