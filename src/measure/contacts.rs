//! Contacts between bodies rather than between spheres: two clumps touching
//! at two of their members are one contact, as a neighbour count needs.

use crate::dem::clump::FREE;
use crate::dem::World;

/// Index of the body sphere `i` belongs to: free spheres by their own index,
/// clump `c` as `spheres + c`.
pub fn body_of(world: &World, i: usize) -> usize {
    match world.clumps.owner.get(i).copied().unwrap_or(FREE) {
        FREE => i,
        c => world.spheres.len() + c as usize,
    }
}

/// Number of body indices [`body_of`] uses (walls in [`touching`] come after).
pub fn body_slots(world: &World) -> usize {
    world.spheres.len() + world.clumps.len()
}

/// Every sphere–sphere and sphere–wall contact as the bodies it joins:
/// `(body, body)`, lower index first, and `(body, body_slots + wall)`; two
/// clumps touching at two members give their pair twice.
pub fn sphere_contacts(world: &World) -> impl Iterator<Item = (usize, usize)> + '_ {
    let walls_from = body_slots(world);
    world
        .pair_contacts()
        .map(|(i, j, _, _)| {
            let (a, b) = (body_of(world, i), body_of(world, j));
            (a.min(b), a.max(b))
        })
        .chain(
            world
                .wall_contacts()
                .map(move |(i, w, _, _)| (body_of(world, i), walls_from + w)),
        )
}

/// Distinct touching pairs, sorted: `(body, body)` for bodies in contact and
/// `(body, body_slots + wall)` for a body on a wall.
pub fn touching(world: &World) -> Vec<(usize, usize)> {
    distinct(sphere_contacts(world).collect())
}

/// `pairs` (as [`sphere_contacts`] gives them) once each, sorted.
pub fn distinct(mut pairs: Vec<(usize, usize)>) -> Vec<(usize, usize)> {
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// Contacts between distinct bodies, and between bodies and walls.
pub fn census(world: &World) -> (usize, usize) {
    let walls_from = body_slots(world);
    let pairs = touching(world);
    let on_walls = pairs.iter().filter(|&&(_, q)| q >= walls_from).count();
    (pairs.len() - on_walls, on_walls)
}
