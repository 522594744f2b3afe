//! The cost of one step on one thread, as a sum of what the step works on:
//! spheres, clump members and clumps (integration, neighbour search, the
//! gather), touching contacts (the contact law), and mesh-wall triangles
//! times the spheres near them (each neighbour rebuild tests every triangle
//! of a mesh against each sphere within reach of the mesh's bounding box). The coefficients are fitted by
//! `ballast bench --cost` on the scenes it names, in seconds of the machine
//! that ran the fit; a probe rescales them to the machine an estimate is
//! made on (`probe.rs`).

use glam::DVec3;

use super::probe::Machine;
use crate::dem::{Wall, World};

/// What a step works on.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Load {
    /// Free spheres.
    pub spheres: f64,
    /// Clump members.
    pub members: f64,
    /// Clumps.
    pub clumps: f64,
    /// Touching contacts: sphere pairs and sphere–wall contacts.
    pub contacts: f64,
    /// Triangles of the mesh walls present.
    pub triangles: f64,
    /// Over the mesh walls present, their triangles times the spheres
    /// within reach of their bounding box.
    pub mesh_pairs: f64,
}

impl Load {
    /// What `world` works on at its last step.
    pub fn of(world: &World) -> Load {
        let members = (0..world.clumps.len())
            .map(|c| world.clumps.members(c).len())
            .sum::<usize>();
        let present = || world.walls.iter().filter(|w| !w.is_withdrawn());
        let largest = world.spheres.radius.iter().copied().fold(0.0, f64::max);
        let reach = DVec3::splat(largest + world.config.skin);
        let mesh_pairs = present()
            .filter_map(|w| Some((w.triangle_count(), w.mesh_bounds()?)))
            .map(|(triangles, (lo, hi))| {
                let (lo, hi) = (lo - reach, hi + reach);
                let near = world
                    .spheres
                    .position
                    .iter()
                    .filter(|p| p.cmpge(lo).all() && p.cmple(hi).all())
                    .count();
                (triangles * near) as f64
            })
            .sum();
        Load {
            spheres: (world.spheres.len() - members) as f64,
            members: members as f64,
            clumps: world.clumps.len() as f64,
            contacts: world.contact_count() as f64,
            triangles: present().map(Wall::triangle_count).sum::<usize>() as f64,
            mesh_pairs,
        }
    }

    /// The terms of the cost model, in the order of [`CostModel::terms`]
    /// (the first is each step's fixed cost).
    pub fn terms(&self) -> [f64; 6] {
        [
            1.0,
            self.spheres,
            self.members,
            self.clumps,
            self.contacts,
            self.mesh_pairs,
        ]
    }
}

/// Seconds one step costs on one thread of the machine the model was
/// fitted on, per unit of each term of a [`Load`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostModel {
    /// Per step, whatever it holds (the runner's bookkeeping, the walls' motion).
    pub per_step: f64,
    /// Per free sphere.
    pub per_sphere: f64,
    /// Per clump member.
    pub per_member: f64,
    /// Per clump.
    pub per_clump: f64,
    /// Per touching contact.
    pub per_contact: f64,
    /// Per mesh-wall triangle and sphere.
    pub per_triangle: f64,
    /// Seconds per step of the large probe world on one thread on that machine.
    pub probe: f64,
    /// Seconds per step of the one-sphere probe world on one thread there.
    pub overhead: f64,
}

/// Names of the terms, as the estimate says what dominates.
pub const TERM_NAMES: [&str; 6] = [
    "the step itself",
    "free spheres",
    "clump members",
    "clumps",
    "contacts",
    "mesh triangles x spheres near them",
];

impl CostModel {
    /// The coefficients in the order of [`Load::terms`].
    pub fn terms(&self) -> [f64; 6] {
        [
            self.per_step,
            self.per_sphere,
            self.per_member,
            self.per_clump,
            self.per_contact,
            self.per_triangle,
        ]
    }

    /// A model from coefficients in the order of [`Load::terms`], fitted
    /// on a machine that timed the probes `probe` and `overhead`.
    pub fn from_terms(c: [f64; 6], probe: f64, overhead: f64) -> CostModel {
        CostModel {
            per_step: c[0],
            per_sphere: c[1],
            per_member: c[2],
            per_clump: c[3],
            per_contact: c[4],
            per_triangle: c[5],
            probe,
            overhead,
        }
    }

    /// Seconds each term of `load` costs per step, on one thread of the
    /// fitting machine.
    pub fn parts(&self, load: &Load) -> [f64; 6] {
        let (c, x) = (self.terms(), load.terms());
        std::array::from_fn(|i| c[i] * x[i])
    }

    /// Seconds one step of `load` costs on one thread of the fitting machine.
    pub fn seconds_per_step(&self, load: &Load) -> f64 {
        self.parts(load).iter().sum()
    }

    /// Seconds each term of `load` costs per step on one thread of
    /// `machine`: the step's own cost scaled by the one-sphere probe, the
    /// rest by the large one.
    pub fn parts_on(&self, load: &Load, machine: &Machine) -> [f64; 6] {
        let mut parts = self.parts(load);
        parts[0] *= machine.overhead / self.overhead;
        for p in &mut parts[1..] {
            *p *= machine.one_thread / self.probe;
        }
        parts
    }
}

/// The model `ballast bench --cost` fitted on the 2-core development
/// machine, ci profile (README, "What a run costs": the scenes, the fit's
/// errors and the held-out scenes).
pub const FITTED: CostModel = CostModel {
    per_step: 7.514e-7,
    per_sphere: 1.376e-8,
    per_member: 1.487e-8,
    per_clump: 1.822e-7,
    per_contact: 5.616e-8,
    per_triangle: 4.867e-10,
    probe: 4.437e-4,
    overhead: 6.111e-7,
};
