//! What a world reports of itself: its contacts and bonds, counts, memory
//! and energy.

use glam::DVec3;

use super::World;
use crate::dem::contact::law::{MixedLaw, NormalLaw};
use crate::dem::contact::walls::WallHistory;
use crate::dem::grid::Periodicity;

/// Energy of a world, J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// Translational + rotational kinetic energy of the bodies.
    pub kinetic: f64,
    /// Gravitational potential energy, −Σ m g·x.
    pub potential: f64,
    /// Elastic energy stored in normal contact springs.
    pub elastic: f64,
}

impl Energy {
    /// Sum of the parts.
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential + self.elastic
    }
}

impl World {
    /// Coulomb friction between materials `a` and `b` (none without an interaction).
    pub fn friction(&self, a: usize, b: usize) -> Option<f64> {
        self.table.get(a, b).map(|p| p.friction)
    }

    /// Touching sphere–sphere pairs at the last step: (first, second, force on first, overlap).
    pub fn pair_contacts(&self) -> impl Iterator<Item = (usize, usize, DVec3, f64)> + '_ {
        let period = Periodicity::of(&self.config.domain);
        let b = &self.spheres;
        self.neighbours
            .store
            .pairs
            .iter()
            .zip(&self.neighbours.store.out)
            .zip(&self.neighbours.store.state.touching)
            .filter(|(_, &t)| t)
            .map(move |(([i, j], o), _)| {
                let (i, j) = (*i as usize, *j as usize);
                let d = period.min_image(b.position[j] - b.position[i]).length();
                (i, j, o.force, b.radius[i] + b.radius[j] - d)
            })
    }

    /// Touching sphere–wall contacts at the last step, one per (body, wall):
    /// (body, engine wall index, force on the body, centre-to-contact arm).
    pub fn wall_contacts(&self) -> impl Iterator<Item = (usize, usize, DVec3, DVec3)> + '_ {
        self.wall_store
            .slots
            .iter()
            .zip(&self.wall_store.out)
            .filter(|(_, o)| o.contacts > 0)
            .map(|(s, o)| (s.body as usize, s.wall as usize, o.force, o.arm))
    }

    /// Intact contact bonds: (first, second, force on first).
    pub fn bonds(&self) -> impl Iterator<Item = (usize, usize, DVec3)> + '_ {
        let st = &self.neighbours.store.state;
        self.neighbours
            .store
            .pairs
            .iter()
            .zip(&self.neighbours.store.out)
            .zip(&st.bonded)
            .filter(|(_, &b)| b)
            .map(|(([i, j], o), _)| (*i as usize, *j as usize, o.force))
    }

    /// Intact sphere–wall bonds: (body, wall, force on the body).
    pub fn wall_bonds(&self) -> impl Iterator<Item = (usize, usize, DVec3)> + '_ {
        let store = &self.wall_store;
        store
            .slots
            .iter()
            .zip(&store.history)
            .zip(&store.out)
            .filter(|((_, h), _)| h.bonded)
            .map(|((s, _), o)| (s.body as usize, s.wall as usize, o.force))
    }

    /// Number of pairs the contact stage looks at each step: the near pairs
    /// of the Verlet list (`contact::near`), or all of it in a world with
    /// bonds.
    pub fn neighbour_pairs(&self) -> usize {
        self.neighbours.store.pairs.len()
    }

    /// Number of touching contacts (pairs plus sphere–wall contacts).
    pub fn contact_count(&self) -> usize {
        self.neighbours.store.touching()
            + self
                .wall_store
                .out
                .iter()
                .map(|o| o.contacts as usize)
                .sum::<usize>()
    }

    /// Deepest overlap of the last step, m.
    pub fn max_overlap(&self) -> f64 {
        let pairs = self.pair_contacts().map(|c| c.3).fold(0.0, f64::max);
        self.wall_store
            .out
            .iter()
            .map(|o| o.overlap)
            .fold(pairs, f64::max)
    }

    /// Heap bytes held by the state (capacities), scratch included.
    pub fn heap_bytes(&self) -> usize {
        let v3 = std::mem::size_of::<DVec3>();
        let s = &self.scratch;
        self.spheres.heap_bytes()
            + self.neighbours.heap_bytes()
            + self.wall_store.heap_bytes()
            + self.position_at_build.capacity() * v3
            + (s.position.capacity()
                + s.velocity.capacity()
                + s.angular_velocity.capacity()
                + s.force.capacity()
                + s.torque.capacity())
                * v3
            + s.pairs.heap_bytes()
            + s.wall_history.capacity() * std::mem::size_of::<WallHistory>()
    }

    /// Kinetic, gravitational and elastic (normal springs) energy.
    pub fn energy(&self) -> Energy {
        let b = &self.spheres;
        let c = &self.clumps;
        let potential = (0..b.len())
            .map(|i| -b.mass[i] * self.config.gravity.dot(b.position[i]))
            .sum::<f64>()
            + (0..c.len())
                .map(|k| -c.mass[k] * self.config.gravity.dot(c.motion.position[k]))
                .sum::<f64>();
        let period = Periodicity::of(&self.config.domain);
        let spring = MixedLaw::elastic_energy;
        let mut elastic = 0.0;
        for [i, j] in &self.neighbours.store.pairs {
            let (i, j) = (*i as usize, *j as usize);
            let d = period.min_image(b.position[j] - b.position[i]).length();
            let reach = b.radius[i] + b.radius[j];
            if d < reach {
                let p = self
                    .table
                    .get(b.material[i] as usize, b.material[j] as usize);
                if let Some(p) = p {
                    elastic += spring(p, reach - d, b.radius[i] * b.radius[j] / reach);
                }
            }
        }
        for (s, o) in self.wall_store.slots.iter().zip(&self.wall_store.out) {
            if o.contacts > 0 {
                let i = s.body as usize;
                let m = self.walls[s.wall as usize].material as usize;
                if let Some(p) = self.table.get(b.material[i] as usize, m) {
                    elastic += spring(p, o.overlap, b.radius[i]);
                }
            }
        }
        Energy {
            kinetic: self.kinetic_energy(),
            potential,
            elastic,
        }
    }

    /// Bodies: free spheres plus clumps (a clump's members are one body).
    pub fn body_count(&self) -> usize {
        let members: usize = self.clumps.count.iter().map(|&n| n as usize).sum();
        self.spheres.len() - members + self.clumps.len()
    }

    /// Kinetic energy of spheres and clumps, J.
    pub fn kinetic_energy(&self) -> f64 {
        self.spheres.kinetic_energy() + self.clumps.kinetic_energy()
    }
}
