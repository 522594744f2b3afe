//! A solid sampled on a regular grid of voxel centres, and the greedy choice
//! of inscribed spheres that cover most of its voxels.
//!
//! Each interior voxel centre knows its depth, the radius of the largest
//! sphere centred there that stays inside. Covering the solid's volume with
//! few such spheres is a coverage problem: the volume a sphere adds can only
//! shrink as others are placed, so the lazy greedy choice (re-count only the
//! candidate on top of the queue) picks, at each step, the sphere that adds
//! the most uncovered volume, at a small fraction of the cost of re-counting
//! every candidate.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glam::{DVec3, IVec3, UVec3};

use super::solid::Solid;
use crate::dem::mesh::{closest_point_on_triangle, solid_angle};

/// A solid's voxel centres and their depths.
pub struct VoxelGrid {
    /// Corner of the grid, m.
    lo: DVec3,
    /// Voxel spacing, m.
    pub h: f64,
    /// Voxels along each axis.
    n: UVec3,
    /// Per voxel (x fastest): depth, m, or `None` outside the solid.
    depth: Vec<Option<f64>>,
}

/// Distance from `p` to the surface and whether `p` is inside (winding number).
fn depth(solid: &Solid, p: DVec3) -> Option<f64> {
    let mut distance = f64::INFINITY;
    let mut winding = 0.0;
    for t in &solid.triangles {
        let [a, b, c] = t.map(|i| solid.vertices[i as usize]);
        distance = distance.min(closest_point_on_triangle(p, a, b, c).0.distance(p));
        winding += solid_angle(p, a, b, c);
    }
    (winding > 2.0 * std::f64::consts::PI).then_some(distance)
}

impl VoxelGrid {
    /// Samples `solid` on voxels of spacing `h` over the box from `lo` of
    /// extent `size`.
    pub fn sample(solid: &Solid, lo: DVec3, size: DVec3, h: f64) -> Self {
        let n = (size / h).ceil().as_uvec3();
        let mut grid = VoxelGrid {
            lo,
            h,
            n,
            depth: Vec::with_capacity((n.x * n.y * n.z) as usize),
        };
        for k in 0..n.z {
            for j in 0..n.y {
                for i in 0..n.x {
                    let p = grid.centre_of(UVec3::new(i, j, k));
                    grid.depth.push(depth(solid, p));
                }
            }
        }
        grid
    }

    fn centre_of(&self, ijk: UVec3) -> DVec3 {
        self.lo + (ijk.as_dvec3() + 0.5) * self.h
    }

    fn ijk(&self, v: usize) -> UVec3 {
        let v = v as u32;
        UVec3::new(
            v % self.n.x,
            (v / self.n.x) % self.n.y,
            v / (self.n.x * self.n.y),
        )
    }

    /// Centre of voxel `v`, m.
    pub fn centre(&self, v: usize) -> DVec3 {
        self.centre_of(self.ijk(v))
    }

    /// Depth of interior voxel `v`, m (0 outside).
    pub fn depth(&self, v: usize) -> f64 {
        self.depth[v].unwrap_or(0.0)
    }

    /// The interior voxels.
    pub fn interior(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.depth.len()).filter(|&v| self.depth[v].is_some())
    }

    /// At least as many voxels as a ball of radius `r` holds: their unit
    /// cells all lie in the ball enlarged by half a cell diagonal.
    fn ball_bound(&self, r: f64) -> usize {
        let reach = r / self.h + 0.5 * 3f64.sqrt();
        (4.0 / 3.0 * std::f64::consts::PI * reach.powi(3)).ceil() as usize
    }

    /// The voxels whose centres lie strictly within `r` of voxel `v`'s centre.
    fn ball(&self, v: usize, r: f64) -> impl Iterator<Item = usize> + '_ {
        let c = self.ijk(v).as_ivec3();
        let reach = (r / self.h).ceil() as i32;
        let span = -reach..=reach;
        let limit = (r / self.h).powi(2);
        let n = self.n.as_ivec3();
        span.clone().flat_map(move |dz| {
            let span = span.clone();
            span.clone().flat_map(move |dy| {
                span.clone().filter_map(move |dx| {
                    let d = IVec3::new(dx, dy, dz);
                    let p = c + d;
                    let inside = p.cmpge(IVec3::ZERO).all() && p.cmplt(n).all();
                    (inside && (d.length_squared() as f64) < limit)
                        .then(|| (p.x + n.x * (p.y + n.y * p.z)) as usize)
                })
            })
        })
    }
}

/// The greedy cover of a grid's interior by spheres inscribed at its voxels.
pub struct Coverage<'a> {
    grid: &'a VoxelGrid,
    /// Per voxel: interior and not yet inside a chosen sphere.
    open: Vec<bool>,
    /// (voxels it adds at most, the voxel, the sphere count when that was
    /// counted), most first, ties to the lowest voxel.
    queue: BinaryHeap<(usize, Reverse<usize>, usize)>,
    /// Spheres chosen so far.
    chosen: usize,
    /// Fewest voxels a sphere must add to be chosen.
    least_gain: usize,
}

impl<'a> Coverage<'a> {
    /// Candidates are the voxels at least `r_min` deep; a sphere is chosen
    /// only while it adds at least `least_gain` voxels.
    pub fn new(grid: &'a VoxelGrid, r_min: f64, least_gain: usize) -> Self {
        let open: Vec<bool> = grid.depth.iter().map(Option::is_some).collect();
        let queue = grid
            .interior()
            .filter(|&v| grid.depth(v) >= r_min)
            .map(|v| (grid.ball_bound(grid.depth(v)), Reverse(v), usize::MAX))
            .collect();
        Coverage {
            grid,
            open,
            queue,
            chosen: 0,
            least_gain,
        }
    }

    fn gain(&self, v: usize) -> usize {
        self.grid
            .ball(v, self.grid.depth(v))
            .filter(|&u| self.open[u])
            .count()
    }

    /// The voxel whose inscribed sphere adds the most open voxels, now
    /// marked covered; `None` once none adds `least_gain`.
    pub fn best(&mut self) -> Option<usize> {
        loop {
            let (gain, Reverse(v), counted_at) = self.queue.pop()?;
            if counted_at == self.chosen {
                if gain < self.least_gain.max(1) {
                    return None;
                }
                for u in self.grid.ball(v, self.grid.depth(v)) {
                    self.open[u] = false;
                }
                self.chosen += 1;
                return Some(v);
            }
            self.queue.push((self.gain(v), Reverse(v), self.chosen));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetrahedron() -> Solid {
        let v = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let soup: Vec<[DVec3; 3]> = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
            .iter()
            .map(|t| t.map(|i| v[i]))
            .collect();
        Solid::from_soup(&soup, 1e-12).unwrap()
    }

    /// Open voxels within `r` of `c`, counted over the whole grid.
    fn brute_gain(grid: &VoxelGrid, open: &[bool], c: DVec3, r: f64) -> usize {
        (0..open.len())
            .filter(|&u| open[u] && grid.centre(u).distance(c) < r)
            .count()
    }

    #[test]
    fn each_sphere_adds_the_most_open_volume() {
        let grid = VoxelGrid::sample(&tetrahedron(), DVec3::ZERO, DVec3::ONE, 0.04);
        let r_min = 0.03;
        let mut cover = Coverage::new(&grid, r_min, 1);
        for _ in 0..12 {
            let best = grid
                .interior()
                .filter(|&v| grid.depth(v) >= r_min)
                .map(|v| brute_gain(&grid, &cover.open, grid.centre(v), grid.depth(v)))
                .max()
                .unwrap();
            let open_before = cover.open.iter().filter(|&&o| o).count();
            let v = cover.best().unwrap();
            let added = open_before - cover.open.iter().filter(|&&o| o).count();
            assert_eq!(added, best, "sphere at voxel {v}");
            assert!(grid.depth(v) >= r_min);
        }
    }

    #[test]
    fn placing_stops_when_no_sphere_adds_enough() {
        let grid = VoxelGrid::sample(&tetrahedron(), DVec3::ZERO, DVec3::ONE, 0.04);
        let mut cover = Coverage::new(&grid, 0.03, 40);
        let mut count = 0;
        while cover.best().is_some() {
            count += 1;
        }
        assert!(count > 0);
        let left = grid
            .interior()
            .filter(|&v| grid.depth(v) >= 0.03)
            .map(|v| brute_gain(&grid, &cover.open, grid.centre(v), grid.depth(v)))
            .max()
            .unwrap();
        assert!(left < 40, "a sphere adding {left} voxels was left out");
    }
}
