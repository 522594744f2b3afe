//! The near list: the Verlet pairs within a quarter of the skin, which the
//! contact stage looks at each step instead of the whole Verlet list.
//!
//! Why: the skin has to cover the bodies' motion between two builds of the
//! grid, so most of the pairs it lists are far from touching (in a settled
//! bed of clumps, some fifty listed pairs for each that touches), yet every
//! step would sift all of them and the gather look at each. Filtering the
//! Verlet list down to the near skin is one
//! pass over it, far cheaper than the grid, and is redone whenever a body
//! has moved half the near skin since the last filtering.
//!
//! Bit for bit the same as stepping with the whole list: the near list is
//! the Verlet list in its order, less pairs that cannot touch before the
//! next filtering (their gap was at least the near skin, and neither body
//! may move more than half of it). So the same pairs touch and are summed
//! in the same order, and a pair left out keeps no history, since only
//! pairs that touch do.
//!
//! A snapshot keeps the contact store as the whole Verlet list would hold
//! it (the pairs left out hold zeros), and a world read from one filters
//! again at its first step, from the Verlet list built again where the
//! bodies were at the last build: so a snapshot is what it was before
//! there was a near list, and a resumed run writes the same snapshots,
//! byte for byte, as one that never stopped.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::store::{Histories, PairState, PairStore};
use crate::dem::clump::rigid::FREE;
use crate::dem::domain::Domain;
use crate::dem::error::DemError;
use crate::dem::grid::{PairBuilder, Periodicity};

/// The near skin as a fraction of the Verlet skin: a quarter filters the
/// Verlet list eight times per build of the grid where every body moves
/// steadily, and keeps a tenth of the shape study's pairs.
pub const NEAR_FRACTION: f64 = 0.25;

/// The near skin of a world with Verlet skin `skin`, m; `None` where the
/// contact stage keeps the whole Verlet list: with bonds, which are
/// created from the listed pairs within a creation gap up to the whole
/// skin, and with no skin.
pub fn near_skin(skin: f64, bonds: bool) -> Option<f64> {
    (!bonds && skin > 0.0).then_some(skin * NEAR_FRACTION)
}

/// Which Verlet pairs are near, with the positions they were judged at.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NearFilter {
    /// Per piece of the Verlet list ([`PairBuilder::pieces`]), whether each
    /// pair is near: a byte per pair, where a copy of the near pairs would
    /// take eight per pair kept.
    near: Vec<Vec<bool>>,
    /// Positions at the last filtering; empty before the first, and after
    /// a snapshot is read (which calls for a filtering).
    position_at_filter: Vec<DVec3>,
}

impl NearFilter {
    /// Marks the pairs of `verlet` whose gap at `position` is below
    /// `near_skin`, and keeps `position` for the displacement check.
    pub fn filter(
        &mut self,
        verlet: &PairBuilder,
        (position, radius): (&[DVec3], &[f64]),
        period: Periodicity,
        near_skin: f64,
    ) {
        let pieces = verlet.pieces();
        self.near.resize_with(pieces.len(), Vec::new);
        self.near
            .par_iter_mut()
            .zip(pieces)
            .for_each(|(near, piece)| {
                near.clear();
                near.extend(piece.iter().map(|&[i, j]| {
                    let (i, j) = (i as usize, j as usize);
                    let d = period.min_image(position[j] - position[i]);
                    let reach = radius[i] + radius[j] + near_skin;
                    d.length_squared() < reach * reach
                }));
            });
        self.position_at_filter.clear();
        self.position_at_filter.extend_from_slice(position);
    }

    /// The near pairs of `verlet` as of the last [`Self::filter`] of it, in
    /// its order.
    pub fn pairs<'a>(
        &'a self,
        verlet: &'a PairBuilder,
    ) -> impl Iterator<Item = [u32; 2]> + Clone + 'a {
        verlet
            .pieces()
            .iter()
            .zip(&self.near)
            .flat_map(|(piece, near)| {
                piece
                    .iter()
                    .zip(near)
                    .filter(|(_, &near)| near)
                    .map(|(pair, _)| *pair)
            })
    }

    /// Heap bytes held (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.near.iter().map(Vec::capacity).sum::<usize>()
            + self.position_at_filter.capacity() * std::mem::size_of::<DVec3>()
    }
}

/// The contact store with the Verlet list its pairs come from.
#[derive(Debug, Clone, Default)]
pub struct PairLists {
    /// The pairs the contact stage looks at, with their histories.
    pub store: PairStore,
    /// The Verlet list of the last build.
    pub verlet: PairBuilder,
    /// Whether `verlet` holds the list of the last build: not in a world
    /// just read from a snapshot, nor after a build that failed.
    verlet_current: bool,
    /// Which of the Verlet list's pairs are near.
    near: NearFilter,
    /// Whether `store` lists the near pairs of `verlet` (else the pairs of
    /// a whole Verlet list).
    near_listed: bool,
}

/// What a Verlet list is built from besides positions.
pub struct VerletInputs<'a> {
    /// Radius per sphere, m.
    pub radius: &'a [f64],
    /// The domain (periodic axes).
    pub domain: &'a Domain,
    /// Verlet skin, m.
    pub skin: f64,
    /// Clump of each sphere ([`FREE`] for a free one), in a world with clumps.
    pub owner: Option<&'a [u32]>,
}

impl PairLists {
    /// Builds the Verlet list of the spheres at `position`, less pairs of
    /// one clump's members, who never touch each other.
    pub fn build_verlet(
        &mut self,
        position: &[DVec3],
        inputs: VerletInputs,
    ) -> Result<(), DemError> {
        self.verlet_current = false;
        self.verlet
            .build(position, inputs.radius, inputs.domain, inputs.skin)?;
        if let Some(owner) = inputs.owner {
            self.verlet.retain(|[i, j]| {
                let o = owner[*i as usize];
                o == FREE || o != owner[*j as usize]
            });
        }
        self.verlet_current = true;
        Ok(())
    }

    /// Lists the whole Verlet list in the store, carrying states over
    /// ([`PairStore::rebuild`]; `keep` and `spare` as there).
    pub fn list_all(&mut self, n_bodies: usize, keep: Histories, spare: &mut PairState) {
        self.store
            .rebuild(self.verlet.pairs(), n_bodies, keep, spare);
        self.near_listed = false;
    }

    /// Lists the Verlet pairs near at `bodies` (positions, radii) in the
    /// store, carrying states over ([`PairStore::rebuild`]; `keep` and
    /// `spare` as there).
    pub fn list_near(
        &mut self,
        bodies: (&[DVec3], &[f64]),
        (period, near_skin): (Periodicity, f64),
        keep: Histories,
        spare: &mut PairState,
    ) {
        self.near.filter(&self.verlet, bodies, period, near_skin);
        let n_bodies = bodies.0.len();
        self.store
            .rebuild(self.near.pairs(&self.verlet), n_bodies, keep, spare);
        self.near_listed = true;
    }

    /// Stops listing near pairs only (a world whose bonds are switched on):
    /// the store widens to the whole Verlet list, states and outputs kept;
    /// returns `false` where the Verlet list is not at hand and a build
    /// is due instead.
    pub fn widen(&mut self) -> bool {
        if self.near_listed {
            if !self.verlet_current {
                return false;
            }
            self.store = self.store.widened(self.verlet.pairs());
            self.near_listed = false;
        }
        true
    }

    /// Whether the Verlet list of the last build is at hand ([`Self::build_verlet`]
    /// makes it again where not).
    pub fn verlet_current(&self) -> bool {
        self.verlet_current
    }

    /// Positions at the last filtering of the near list (empty before it).
    pub fn position_at_filter(&self) -> &[DVec3] {
        &self.near.position_at_filter
    }

    /// Heap bytes held (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.store.heap_bytes() + self.verlet.heap_bytes() + self.near.heap_bytes()
    }
}

impl Serialize for PairLists {
    /// The store as the whole Verlet list would hold it, where the Verlet
    /// list is at hand (else as it is: a valid list all the same).
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        if self.near_listed && self.verlet_current {
            self.store
                .widened(self.verlet.pairs())
                .serialize(serializer)
        } else {
            self.store.serialize(serializer)
        }
    }
}

impl<'de> Deserialize<'de> for PairLists {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Ok(PairLists {
            store: PairStore::deserialize(deserializer)?,
            ..PairLists::default()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::domain::Domain;

    /// Spheres of radius 1 on a line with the given gaps between neighbours.
    fn line(gaps: &[f64]) -> (Vec<DVec3>, Vec<f64>) {
        let mut x = vec![DVec3::ZERO];
        for g in gaps {
            let last = *x.last().expect("a first sphere");
            x.push(last + DVec3::X * (2.0 + g));
        }
        let r = vec![1.0; x.len()];
        (x, r)
    }

    #[test]
    fn the_near_pairs_are_the_verlet_pairs_within_the_near_skin_in_order() {
        // gaps 0.1, 0.9, -0.2 (touching), 0.5: a skin of 1 lists all four
        // neighbour pairs, a near skin of 0.5 the first and third only
        let (x, r) = line(&[0.1, 0.9, -0.2, 0.5]);
        let domain = Domain::new(DVec3::splat(-10.0), DVec3::new(20.0, 10.0, 10.0));
        let mut verlet = PairBuilder::default();
        verlet.build(&x, &r, &domain, 1.0).expect("build");
        assert_eq!(
            verlet.pieces().concat(),
            vec![[0, 1], [1, 2], [2, 3], [3, 4]]
        );
        let mut near = NearFilter::default();
        near.filter(&verlet, (&x, &r), Periodicity::of(&domain), 0.5);
        assert_eq!(near.pairs(&verlet).collect::<Vec<_>>(), [[0, 1], [2, 3]]);
        assert_eq!(near.position_at_filter, x);
    }

    #[test]
    fn the_near_filter_measures_gaps_across_a_periodic_boundary() {
        // two spheres 1.3 apart through the boundary of a period of 10
        let x = vec![DVec3::new(0.1, 0.0, 0.0), DVec3::new(8.8, 0.0, 0.0)];
        let r = vec![0.6; 2];
        let domain =
            Domain::new(DVec3::ZERO, DVec3::splat(10.0)).with_periodic([true, false, false]);
        let mut verlet = PairBuilder::default();
        verlet.build(&x, &r, &domain, 0.5).expect("build");
        let mut near = NearFilter::default();
        let period = Periodicity::of(&domain);
        near.filter(&verlet, (&x, &r), period, 0.2);
        assert_eq!(near.pairs(&verlet).collect::<Vec<_>>(), [[0, 1]]);
        near.filter(&verlet, (&x, &r), period, 0.05);
        assert_eq!(near.pairs(&verlet).count(), 0);
    }

    #[test]
    fn a_near_listed_store_is_saved_and_widened_as_the_whole_verlet_list_would_be() {
        let (x, r) = line(&[0.1, 0.9, -0.2, 0.5]);
        let domain = Domain::new(DVec3::splat(-10.0), DVec3::new(20.0, 10.0, 10.0));
        let mut whole = PairLists::default();
        let inputs = VerletInputs {
            radius: &r,
            domain: &domain,
            skin: 1.0,
            owner: None,
        };
        whole.build_verlet(&x, inputs).expect("build");
        let keep = Histories {
            shear: true,
            rolling: true,
            bonds: false,
            damping: true,
        };
        let mut spare = PairState::default();
        whole.list_all(x.len(), keep, &mut spare);
        let mut near = whole.clone();
        near.list_near((&x, &r), (Periodicity::of(&domain), 0.5), keep, &mut spare);
        // what a step leaves on the touching pair (2, 3): the third Verlet
        // pair, the second near one
        for (lists, p) in [(&mut whole, 2), (&mut near, 1)] {
            let store = &mut lists.store;
            assert_eq!(store.pairs[p], [2, 3]);
            store.state.touching[p] = true;
            store.state.shear[p] = DVec3::new(1e-6, -2e-6, 0.0);
            store.state.rolling[p] = DVec3::Y * 3e-3;
            store.state.rate_memory[p] = -0.25;
            store.out[p].force = DVec3::new(-40.0, 1.5, 0.0);
            store.rolling_out[p] = DVec3::Z * 0.5;
        }
        let bytes = |lists: &PairLists| {
            bincode::serde::encode_to_vec(lists, bincode::config::standard()).expect("encode")
        };
        assert_eq!(near.store.pairs.len(), 2);
        assert_eq!(bytes(&near), bytes(&whole));
        let (read, _): (PairLists, usize) =
            bincode::serde::decode_from_slice(&bytes(&near), bincode::config::standard())
                .expect("decode");
        assert_eq!(read.store, whole.store);
        assert!(!read.verlet_current && read.position_at_filter().is_empty());
        assert!(near.widen());
        assert_eq!(near.store, whole.store);
    }

    #[test]
    fn bonds_and_a_zero_skin_keep_the_whole_verlet_list() {
        assert_eq!(near_skin(0.004, false), Some(0.001));
        assert_eq!(near_skin(0.004, true), None);
        assert_eq!(near_skin(0.0, false), None);
    }
}
