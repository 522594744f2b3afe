//! The contact store: one slot per Verlet pair, holding that pair's history and
//! the force it produced this step, plus the per-body index that gathers pair
//! forces in a fixed order (no atomics, no order-dependent sums).

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// What one pair did to its two bodies this step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PairOutput {
    /// Force on the first body (the second gets the opposite), N.
    pub force: DVec3,
    /// Torque on the first body, N·m.
    pub torque_first: DVec3,
    /// Torque on the second body, N·m.
    pub torque_second: DVec3,
    /// Overlap, m (0 when the pair does not touch).
    pub overlap: f64,
}

/// Verlet pairs with their histories, sorted by (first, second).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PairStore {
    /// Body indices, first < second.
    pub pairs: Vec<[u32; 2]>,
    /// Elastic tangential displacement ξ of each pair, first body frame (empty without friction), m.
    pub shear: Vec<DVec3>,
    /// Rolling resistance torque on the first body (empty without rolling), N·m.
    pub rolling: Vec<DVec3>,
    /// This step's output per pair.
    pub out: Vec<PairOutput>,
    /// Pairs whose first body is b: `first_start[b]..first_start[b + 1]`.
    first_start: Vec<u32>,
    /// Pairs whose second body is b: `second[second_start[b]..second_start[b + 1]]`.
    second_start: Vec<u32>,
    second: Vec<u32>,
}

impl PairStore {
    /// Replaces the pair list, carrying over the history of pairs present in both.
    pub fn rebuild(&mut self, new_pairs: Vec<[u32; 2]>, n_bodies: usize, friction: bool, rolling: bool) {
        let carry = |old: &[DVec3], enabled: bool| -> Vec<DVec3> {
            if !enabled {
                return Vec::new();
            }
            let mut fresh = vec![DVec3::ZERO; new_pairs.len()];
            if old.len() == self.pairs.len() {
                let mut k = 0;
                for (slot, pair) in fresh.iter_mut().zip(&new_pairs) {
                    while k < self.pairs.len() && self.pairs[k] < *pair {
                        k += 1;
                    }
                    if k < self.pairs.len() && self.pairs[k] == *pair {
                        *slot = old[k];
                    }
                }
            }
            fresh
        };
        self.shear = carry(&self.shear, friction);
        self.rolling = carry(&self.rolling, rolling);
        self.out = vec![PairOutput::default(); new_pairs.len()];
        self.pairs = new_pairs;
        self.index(n_bodies);
    }

    fn index(&mut self, n_bodies: usize) {
        self.first_start = vec![0; n_bodies + 1];
        self.second_start = vec![0; n_bodies + 1];
        for [i, j] in &self.pairs {
            self.first_start[*i as usize + 1] += 1;
            self.second_start[*j as usize + 1] += 1;
        }
        for b in 0..n_bodies {
            self.first_start[b + 1] += self.first_start[b];
            self.second_start[b + 1] += self.second_start[b];
        }
        let mut fill = self.second_start.clone();
        self.second = vec![0; self.pairs.len()];
        for (p, [_, j]) in self.pairs.iter().enumerate() {
            let slot = &mut fill[*j as usize];
            self.second[*slot as usize] = p as u32;
            *slot += 1;
        }
    }

    /// Sum of pair forces and torques on body `b`, in pair order.
    #[inline]
    pub fn gather(&self, b: usize) -> (DVec3, DVec3) {
        let mut force = DVec3::ZERO;
        let mut torque = DVec3::ZERO;
        for o in &self.out[self.first_start[b] as usize..self.first_start[b + 1] as usize] {
            force += o.force;
            torque += o.torque_first;
        }
        for &p in &self.second[self.second_start[b] as usize..self.second_start[b + 1] as usize] {
            let o = &self.out[p as usize];
            force -= o.force;
            torque += o.torque_second;
        }
        (force, torque)
    }

    /// Number of touching pairs this step.
    pub fn touching(&self) -> usize {
        self.out.iter().filter(|o| o.overlap > 0.0).count()
    }

    /// Heap bytes held (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.pairs.capacity() * 8
            + (self.shear.capacity() + self.rolling.capacity()) * 24
            + self.out.capacity() * std::mem::size_of::<PairOutput>()
            + (self.first_start.capacity() + self.second_start.capacity() + self.second.capacity()) * 4
    }
}
