//! Load paths (thesis figures 4.10–4.11): each contact as a segment between
//! the centroids of the bodies it joins, or from a body's centroid to its
//! contact point on a wall, with the force it carries. What the renderer
//! draws as force chains and the VTK contact files hold.

use std::collections::BTreeMap;

use glam::DVec3;

use super::contacts::body_of;
use crate::dem::World;

/// One contact of a load path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainSegment {
    /// Centroid of the first body, m.
    pub from: DVec3,
    /// Centroid of the other body (its nearest periodic image), or the wall
    /// contact point, m.
    pub to: DVec3,
    /// Force on the first body, N (between two clumps, the sum over the
    /// member contacts that join them).
    pub force: DVec3,
}

/// Centroid of body `body` (as [`body_of`] numbers them).
fn centroid(world: &World, body: usize) -> DVec3 {
    let spheres = world.spheres.len();
    if body < spheres {
        world.spheres.position[body]
    } else {
        world.clumps.motion.position[body - spheres]
    }
}

/// The world's load paths at its last step: one segment per pair of bodies
/// in contact, in body order, then one per body on a wall.
pub fn segments(world: &World) -> Vec<ChainSegment> {
    let domain = &world.config.domain;
    let mut pairs: BTreeMap<(usize, usize), DVec3> = BTreeMap::new();
    for (i, j, f, _) in world.pair_contacts() {
        let (a, b) = (body_of(world, i), body_of(world, j));
        let (key, force) = if a < b { ((a, b), f) } else { ((b, a), -f) };
        *pairs.entry(key).or_insert(DVec3::ZERO) += force;
    }
    let mut out: Vec<ChainSegment> = pairs
        .into_iter()
        .map(|((a, b), force)| {
            let from = centroid(world, a);
            ChainSegment {
                from,
                to: from + domain.min_image(centroid(world, b) - from),
                force,
            }
        })
        .collect();
    let b = &world.spheres;
    out.extend(
        world
            .wall_contacts()
            .map(|(i, _, force, arm)| ChainSegment {
                from: centroid(world, body_of(world, i)),
                to: b.position[i] + arm,
                force,
            }),
    );
    out
}

/// The segments carrying at least `share` of the largest force (the
/// threshold slider: 0 keeps all, 1 only the strongest).
pub fn strongest(segments: &[ChainSegment], share: f64) -> Vec<ChainSegment> {
    let max = segments
        .iter()
        .map(|s| s.force.length())
        .fold(0.0, f64::max);
    segments
        .iter()
        .filter(|s| s.force.length() >= share * max)
        .copied()
        .collect()
}
