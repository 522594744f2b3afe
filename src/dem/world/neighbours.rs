//! The neighbour lists: the Verlet list and the wall candidates, built
//! again when anything moved half the skin, the near list filtered from it,
//! and the bonds made from it at build.

use rayon::prelude::*;

use super::{World, WorldConfig, PAR_MIN};
use crate::dem::clump::rigid::Clumps;
use crate::dem::contact::near::{near_skin, VerletInputs};
use crate::dem::error::DemError;
use crate::dem::grid::Periodicity;
use crate::dem::integrate::{Moved, VerletCheck};
use crate::dem::spheres::Spheres;

impl World {
    /// The near skin ([`near_skin`]) of this world, m; `None` where the
    /// contact stage keeps the whole Verlet list.
    pub(super) fn near_skin(&self) -> Option<f64> {
        near_skin(self.config.skin, self.active.bonds)
    }

    /// Rebuilds neighbour and wall candidate lists when anything moved more
    /// than skin/2, and filters the near list again when a body moved more
    /// than half the near skin; whether a body did is `displaced` when the
    /// drift pass found it, else looked up here. Returns whether the lists
    /// were rebuilt.
    pub(super) fn rebuild_if_needed(&mut self, displaced: Option<Moved>) -> Result<bool, DemError> {
        let half_skin = 0.5 * self.config.skin;
        let near_skin = self.near_skin();
        let moved = displaced.unwrap_or_else(|| {
            let position = &self.scratch.position;
            let near = near_skin.map(|skin| (self.neighbours.position_at_filter(), skin));
            let verlet = VerletCheck::new(
                &self.position_at_build,
                self.config.skin,
                near,
                position.len(),
            );
            position
                .par_chunks(PAR_MIN)
                .enumerate()
                .map(|(c, x)| verlet.moved(x, c * PAR_MIN))
                .reduce(Moved::default, Moved::or)
        });
        let rebuild = self.needs_rebuild || moved.beyond_half_skin || {
            let reach = self.config.domain.size().length() + self.config.skin;
            self.walls
                .iter()
                .any(|w| w.moved_since_build(reach) > half_skin)
        };
        if rebuild {
            self.rebuild()?;
        }
        let Some(near_skin) = near_skin else {
            return Ok(rebuild);
        };
        if !(rebuild || moved.beyond_half_near_skin) {
            return Ok(false);
        }
        let lists = &mut self.neighbours;
        if !lists.verlet_current() {
            // read from a snapshot: the list is the one built where the
            // bodies were at the last build
            let inputs = verlet_inputs(&self.spheres, &self.config, &self.clumps);
            lists.build_verlet(&self.position_at_build, inputs)?;
        }
        let s = &mut self.scratch;
        lists.list_near(
            (&s.position, &self.spheres.radius),
            (Periodicity::of(&self.config.domain), near_skin),
            self.active.histories(),
            &mut s.pairs,
        );
        Ok(rebuild)
    }

    /// Builds the neighbour and wall candidate lists at this step's
    /// positions (wrapped into the domain first); the contact store takes
    /// the whole Verlet list where the world keeps no near list.
    pub(super) fn rebuild(&mut self) -> Result<(), DemError> {
        let keeps_near_list = self.near_skin().is_some();
        let s = &mut self.scratch;
        let domain = self.config.domain;
        if domain.any_periodic() {
            s.position
                .par_iter_mut()
                .with_min_len(PAR_MIN)
                .for_each(|p| *p = domain.wrap(*p));
        }
        let lists = &mut self.neighbours;
        let inputs = verlet_inputs(&self.spheres, &self.config, &self.clumps);
        lists.build_verlet(&s.position, inputs)?;
        if !keeps_near_list {
            lists.list_all(self.spheres.len(), self.active.histories(), &mut s.pairs);
        }
        self.wall_store.rebuild(
            &s.position,
            &self.spheres.radius,
            &self.walls,
            self.config.skin,
        );
        self.position_at_build.clone_from(&s.position);
        for w in &mut self.walls {
            w.pose_at_build = w.pose;
        }
        self.needs_rebuild = false;
        Ok(())
    }

    /// Bonds every listed pair whose interaction has a bond and whose gap is
    /// below its creation gap (the list holds every pair within the skin, and
    /// the build checks the creation gap does not exceed it).
    pub(super) fn create_bonds(&mut self) {
        let period = Periodicity::of(&self.config.domain);
        let b = &self.spheres;
        let state = &mut self.neighbours.store.state;
        for (p, [i, j]) in self.neighbours.store.pairs.iter().enumerate() {
            let (i, j) = (*i as usize, *j as usize);
            let params = self
                .table
                .get(b.material[i] as usize, b.material[j] as usize);
            let Some(bond) = params.and_then(|p| p.bond) else {
                continue;
            };
            let gap = period.min_image(b.position[j] - b.position[i]).length()
                - b.radius[i]
                - b.radius[j];
            if gap < bond.creation_gap {
                state.bonded[p] = true;
                state.touching[p] = true;
            }
        }
        // the wall stage's positions (wrapped into the domain at the rebuild)
        let position = &self.scratch.position;
        let (radius, material) = (&b.radius, &b.material);
        self.wall_store
            .create_bonds(position, radius, material, &self.walls, &self.table);
    }
}

/// What a world's Verlet list is built from besides positions, taken from
/// its parts (so that its scratch and lists can be borrowed besides).
fn verlet_inputs<'a>(
    bodies: &'a Spheres,
    config: &'a WorldConfig,
    clumps: &'a Clumps,
) -> VerletInputs<'a> {
    VerletInputs {
        radius: &bodies.radius,
        domain: &config.domain,
        skin: config.skin,
        owner: (!clumps.is_empty()).then_some(&clumps.owner[..]),
    }
}
