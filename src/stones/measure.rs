//! How a stone is described in the library: the smallest square sieve it
//! passes, its axis lengths and shape ratios, its sphericity.

use glam::DVec3;

use crate::dem::clump::Solid;

/// Size and shape of a stone, in the units of its mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StoneShape {
    /// Side of the smallest square aperture it passes, long axis first.
    pub sieve_size: f64,
    /// Volume.
    pub volume: f64,
    /// Extent along the principal axis of least inertia.
    pub long: f64,
    /// Extent along the intermediate axis.
    pub intermediate: f64,
    /// Extent along the axis of most inertia.
    pub short: f64,
    /// Wadell sphericity π^{1/3} (6V)^{2/3} / A.
    pub sphericity: f64,
}

impl StoneShape {
    /// Intermediate / long.
    pub fn elongation(&self) -> f64 {
        self.intermediate / self.long
    }

    /// Short / intermediate.
    pub fn flatness(&self) -> f64 {
        self.short / self.intermediate
    }
}

/// Measures a solid stone.
pub fn measure(solid: &Solid) -> StoneShape {
    let m = solid.mass_properties();
    // principal axes in the mesh frame, least inertia (longest) first
    let axes = [m.axes * DVec3::X, m.axes * DVec3::Y, m.axes * DVec3::Z];
    let extent = |a: DVec3| {
        let (lo, hi) = solid
            .vertices
            .iter()
            .map(|v| v.dot(a))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
        hi - lo
    };
    let mut dims = axes.map(extent);
    dims.sort_by(|a, b| b.total_cmp(a));
    // through the aperture long axis first: the cross-section must fit a square
    let (u, v) = (axes[1], axes[2]);
    let section: Vec<(f64, f64)> = solid
        .vertices
        .iter()
        .map(|p| (p.dot(u), p.dot(v)))
        .collect();
    let square = |theta: f64| {
        let (c, s) = (theta.cos(), theta.sin());
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &(x, y) in &section {
            let r = [c * x - s * y, s * x + c * y];
            for k in 0..2 {
                lo[k] = lo[k].min(r[k]);
                hi[k] = hi[k].max(r[k]);
            }
        }
        (hi[0] - lo[0]).max(hi[1] - lo[1])
    };
    let steps = 360;
    let sieve_size = (0..steps)
        .map(|i| square(std::f64::consts::FRAC_PI_2 * i as f64 / steps as f64))
        .fold(f64::INFINITY, f64::min);
    let area = solid.area();
    StoneShape {
        sieve_size,
        volume: m.volume,
        long: dims[0],
        intermediate: dims[1],
        short: dims[2],
        sphericity: std::f64::consts::PI.cbrt() * (6.0 * m.volume).powf(2.0 / 3.0) / area,
    }
}
