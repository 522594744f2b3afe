//! Bubble packing: a clump template of overlapping spheres inscribed in a
//! closed solid, with PFC's two detail controls.
//!
//! The solid is sampled on a voxel grid ([`super::voxels`]); each sphere is
//! centred at an interior voxel with the radius of the largest sphere there
//! that stays inside. Each next sphere is the one that adds the most volume
//! not yet covered, so the first is the largest inscribed sphere. PFC's bubble
//! pack takes the deepest voxel not yet covered instead, which spends spheres
//! along the medial axis and leaves the corners empty. For stone s01 at the
//! shape study's controls this fills 79 % of the volume with 39 spheres
//! (inertia 30 % off), where deepest-first fills 70 % with 32 (39 % off) and
//! 76 % with 43: the solid the engine simulates is closer to the stone per
//! sphere. Placing stops when every surface sample lies within the distance
//! tolerance `smoothness` sets, or when no sphere of at least
//! `min_radius_ratio` × the largest would add `LEAST_GAIN` of the smallest
//! such sphere's volume.

use glam::{DMat3, DVec3};
use thiserror::Error;

use super::solid::Solid;
use super::voxels::{Coverage, VoxelGrid};

/// Most voxels a packing samples the solid with.
const MAX_VOXELS: usize = 400_000;

/// A sphere is placed only while it adds at least this share of the volume
/// of the smallest sphere allowed: one that adds less costs contacts and
/// time steps for a sliver of the stone.
const LEAST_GAIN: f64 = 0.5;

/// Detail controls of a packing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackSpec {
    /// Smallest / largest sphere radius, (0, 1].
    pub min_radius_ratio: f64,
    /// PFC-style smoothness in [0, 180): the union must come within
    /// (1 − smoothness/180) × ½ r_max of every surface sample; higher is smoother.
    pub smoothness: f64,
}

/// A packed template: sphere centres relative to the solid's centroid (mesh
/// axes) and radii, with how well they represent the solid.
#[derive(Debug, Clone, PartialEq)]
pub struct Packing {
    /// (centre − centroid, radius), largest first.
    pub spheres: Vec<(DVec3, f64)>,
    /// How well the union matches the solid.
    pub report: PackReport,
}

/// Errors of the union of spheres against the solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackReport {
    /// Number of spheres.
    pub spheres: usize,
    /// (V_solid − V_union) / V_solid, from the voxel sample (≥ 0: spheres are inscribed).
    pub volume_error: f64,
    /// ‖I_union − I_solid‖ / ‖I_solid‖ (Frobenius, about the solid's centroid, voxel sample).
    pub inertia_error: f64,
    /// Mean distance from the surface samples to the union's surface, m.
    pub surface_error_mean: f64,
    /// Largest such distance, m.
    pub surface_error_max: f64,
    /// Voxel spacing used, m (the sampling error of the volume figures scales with it).
    pub voxel: f64,
}

/// Bad detail controls.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PackError {
    /// min_radius_ratio out of range.
    #[error("min_radius_ratio = {0} is not allowed (allowed: 0 < min_radius_ratio <= 1)")]
    Ratio(f64),
    /// smoothness out of range.
    #[error("smoothness = {0} is not allowed (allowed: 0 <= smoothness < 180)")]
    Smoothness(f64),
}

/// Packs `solid` with spheres.
pub fn bubble_pack(solid: &Solid, spec: PackSpec) -> Result<Packing, PackError> {
    if !(spec.min_radius_ratio > 0.0 && spec.min_radius_ratio <= 1.0) {
        return Err(PackError::Ratio(spec.min_radius_ratio));
    }
    if !(0.0..180.0).contains(&spec.smoothness) {
        return Err(PackError::Smoothness(spec.smoothness));
    }
    let mass = solid.mass_properties();
    let (lo, hi) = solid.vertices.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(l, h), v| (l.min(*v), h.max(*v)),
    );
    let size = hi - lo;
    // fine enough for the smallest sphere, coarse enough to stay affordable
    let r_max_bound = 0.5 * size.min_element();
    let wanted = 0.5 * spec.min_radius_ratio * r_max_bound;
    let affordable = (size.element_product() / MAX_VOXELS as f64).cbrt();
    let grid = VoxelGrid::sample(solid, lo, size, wanted.max(affordable));
    let r_max = grid.interior().map(|v| grid.depth(v)).fold(0.0, f64::max);
    let r_min = spec.min_radius_ratio * r_max;
    let tolerance = (1.0 - spec.smoothness / 180.0) * 0.5 * r_max;
    let samples = surface_samples(solid);
    let mut gap = vec![f64::INFINITY; samples.len()];
    let mut spheres: Vec<(DVec3, f64)> = Vec::new();
    let smallest = 4.0 / 3.0 * std::f64::consts::PI * (r_min / grid.h).powi(3);
    let mut coverage = Coverage::new(&grid, r_min, (LEAST_GAIN * smallest) as usize);
    while gap.iter().any(|&g| g > tolerance) {
        let Some(v) = coverage.best() else { break };
        let (c, r) = (grid.centre(v), grid.depth(v));
        for (p, g) in samples.iter().zip(gap.iter_mut()) {
            *g = g.min(p.distance(c) - r);
        }
        spheres.push((c, r));
    }
    // the union against the solid on the voxel sample
    let inside_union = |p: DVec3| spheres.iter().any(|(c, r)| p.distance_squared(*c) < r * r);
    let (mut v_union, mut i_union, mut i_solid) = (0usize, DMat3::ZERO, DMat3::ZERO);
    let mut voxels = 0usize;
    for p in grid.interior().map(|v| grid.centre(v)) {
        voxels += 1;
        let d = p - mass.centroid;
        let cell = DMat3::from_diagonal(DVec3::splat(d.length_squared()))
            - DMat3::from_cols(d * d.x, d * d.y, d * d.z);
        i_solid += cell;
        if inside_union(p) {
            v_union += 1;
            i_union += cell;
        }
    }
    let frobenius = |m: DMat3| m.to_cols_array().iter().map(|x| x * x).sum::<f64>().sqrt();
    let report = PackReport {
        spheres: spheres.len(),
        volume_error: 1.0 - v_union as f64 / voxels.max(1) as f64,
        inertia_error: frobenius(i_union - i_solid) / frobenius(i_solid),
        surface_error_mean: gap.iter().sum::<f64>() / gap.len() as f64,
        surface_error_max: gap.iter().copied().fold(0.0, f64::max),
        voxel: grid.h,
    };
    Ok(Packing {
        spheres: spheres
            .into_iter()
            .map(|(c, r)| (c - mass.centroid, r))
            .collect(),
        report,
    })
}

/// Points on the surface: vertices, edge midpoints and triangle centroids.
fn surface_samples(solid: &Solid) -> Vec<DVec3> {
    let mut s = solid.vertices.clone();
    for t in &solid.triangles {
        let [a, b, c] = t.map(|i| solid.vertices[i as usize]);
        s.extend([
            (a + b + c) / 3.0,
            0.5 * (a + b),
            0.5 * (b + c),
            0.5 * (c + a),
        ]);
    }
    s
}
