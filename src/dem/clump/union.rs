//! Mass properties of a union of overlapping spheres, for clumps that have no
//! STL surface: adding up the member spheres would count every overlap twice.
//!
//! The union is cut into columns along z over an adaptive quadtree in x–y. In
//! a column over the rectangle R, sphere i covers all of R between
//! z_i ± √(r_i² − ρ_max²) and can reach no further than z_i ± √(r_i² − ρ_min²),
//! where ρ_min and ρ_max are the nearest and farthest distances of R from the
//! sphere's axis. The merged inner intervals give a set inside the union and
//! the merged outer ones a set that holds it, so every integral lies between
//! the two and the gap bounds the error rigorously. Columns with the largest
//! gap are split first until the bound meets the tolerance.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::{DMat3, DQuat, DVec2, DVec3};

use super::solid::{outer, MassProperties};
use crate::dem::eigen::symmetric_eigen;

/// Most columns a computation may use; the bound it reaches is reported either way.
const MAX_COLUMNS: usize = 1 << 20;

/// Mass properties of a sphere union with what they are guaranteed to be within.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnionMass {
    /// Midpoint estimates, unit density.
    pub properties: MassProperties,
    /// |true − estimated| volume is at most this, m³.
    pub volume_bound: f64,
    /// Distance of the true centroid from the estimate is at most this, m.
    pub centroid_bound: f64,
    /// |true − estimated| of every principal moment is at most this, m⁵
    /// (Weyl's inequality on the inertia tensor's error bound).
    pub moment_bound: f64,
    /// Columns the last refinement used.
    pub columns: usize,
}

/// Integrals over one set of z intervals of 1, z and z² (and of |z|).
#[derive(Debug, Clone, Copy, Default)]
struct ZMoments {
    z: [f64; 3],
    abs_z1: f64,
}

impl ZMoments {
    fn of(intervals: &[(f64, f64)]) -> Self {
        intervals
            .iter()
            .fold(Self::default(), |m, &(a, b)| ZMoments {
                z: [
                    m.z[0] + (b - a),
                    m.z[1] + 0.5 * (b * b - a * a),
                    m.z[2] + (b * b * b - a * a * a) / 3.0,
                ],
                abs_z1: m.abs_z1 + 0.5 * (b * b.abs() - a * a.abs()),
            })
    }
}

/// One column: its rectangle, what the union is sure to fill in it and what it may.
struct Column {
    min: DVec2,
    max: DVec2,
    inner: ZMoments,
    outer: ZMoments,
    /// Spheres that reach into the column: the only ones its parts can meet.
    touching: Vec<u32>,
}

impl Column {
    fn new(min: DVec2, max: DVec2, spheres: &[(DVec3, f64)], candidates: &[u32]) -> Self {
        let mut inner = Vec::new();
        let mut outer = Vec::new();
        let mut touching = Vec::new();
        for &i in candidates {
            let (c, r) = spheres[i as usize];
            let axis = c.truncate();
            let near = axis.clamp(min, max) - axis;
            let far = (axis - min).abs().max((max - axis).abs());
            let (near2, far2) = (near.length_squared(), far.length_squared());
            if near2 < r * r {
                touching.push(i);
                let h = (r * r - near2).sqrt();
                outer.push((c.z - h, c.z + h));
                if far2 < r * r {
                    let h = (r * r - far2).sqrt();
                    inner.push((c.z - h, c.z + h));
                }
            }
        }
        Column {
            min,
            max,
            inner: ZMoments::of(&merge(inner)),
            outer: ZMoments::of(&merge(outer)),
            touching,
        }
    }

    fn area(&self) -> f64 {
        let d = self.max - self.min;
        d.x * d.y
    }

    /// Volume the union may or may not fill in this column.
    fn gap(&self) -> f64 {
        self.area() * (self.outer.z[0] - self.inner.z[0])
    }

    fn split(&self, spheres: &[(DVec3, f64)]) -> [Column; 4] {
        let mid = 0.5 * (self.min + self.max);
        let (a, b) = (self.min, self.max);
        [
            (a, mid),
            (DVec2::new(mid.x, a.y), DVec2::new(b.x, mid.y)),
            (DVec2::new(a.x, mid.y), DVec2::new(mid.x, b.y)),
            (mid, b),
        ]
        .map(|(lo, hi)| Column::new(lo, hi, spheres, &self.touching))
    }

    /// Adds this column's estimates and error bounds of ∫ x^a y^b z^c dV
    /// (a + b + c ≤ 2, coordinates about the sums' origin).
    fn add_to(&self, sums: &mut Sums) {
        let x = axis_moments(self.min.x, self.max.x);
        let y = axis_moments(self.min.y, self.max.y);
        let gap_z = [
            self.outer.z[0] - self.inner.z[0],
            self.outer.abs_z1 - self.inner.abs_z1,
            self.outer.z[2] - self.inner.z[2],
        ];
        for (k, &[a, b, c]) in EXPONENTS.iter().enumerate() {
            let mid_z = 0.5 * (self.inner.z[c] + self.outer.z[c]);
            sums.estimate[k] += x.plain[a] * y.plain[b] * mid_z;
            sums.bound[k] += 0.5 * x.abs[a] * y.abs[b] * gap_z[c];
        }
    }
}

/// ∫ x^k dx and ∫ |x|^k dx over [lo, hi], k = 0, 1, 2.
struct AxisMoments {
    plain: [f64; 3],
    abs: [f64; 3],
}

fn axis_moments(lo: f64, hi: f64) -> AxisMoments {
    let plain = [
        hi - lo,
        0.5 * (hi * hi - lo * lo),
        (hi * hi * hi - lo * lo * lo) / 3.0,
    ];
    AxisMoments {
        plain,
        abs: [plain[0], 0.5 * (hi * hi.abs() - lo * lo.abs()), plain[2]],
    }
}

/// Exponents (a, b, c) of x^a y^b z^c: 1, x, y, z, xx, yy, zz, xy, xz, yz.
const EXPONENTS: [[usize; 3]; 10] = [
    [0, 0, 0],
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
    [2, 0, 0],
    [0, 2, 0],
    [0, 0, 2],
    [1, 1, 0],
    [1, 0, 1],
    [0, 1, 1],
];

#[derive(Default)]
struct Sums {
    estimate: [f64; 10],
    bound: [f64; 10],
}

/// A column waiting to be split, largest gap first (ties by position, so the
/// order, and so the result, never depends on anything but the input).
struct Pending(f64, Column);

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pending {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0
            .total_cmp(&other.0)
            .then(self.1.min.x.total_cmp(&other.1.min.x))
            .then(self.1.min.y.total_cmp(&other.1.min.y))
    }
}

/// Mass properties (unit density) of the union of `spheres` (centre, radius),
/// refined until the volume bound is at most `tolerance` × volume or the
/// column budget is spent. The spheres must have finite centres and positive
/// finite radii.
pub fn union_mass_properties(spheres: &[(DVec3, f64)], tolerance: f64) -> UnionMass {
    let lo = spheres
        .iter()
        .fold(DVec3::INFINITY, |m, (c, r)| m.min(*c - *r));
    let hi = spheres
        .iter()
        .fold(DVec3::NEG_INFINITY, |m, (c, r)| m.max(*c + *r));
    // coordinates about the box centre keep the sums from cancelling
    let origin = 0.5 * (lo + hi);
    let local: Vec<(DVec3, f64)> = spheres.iter().map(|(c, r)| (*c - origin, *r)).collect();
    let half = (0.5 * (hi - lo)).truncate();
    let all: Vec<u32> = (0..local.len() as u32).collect();
    let root = Column::new(-half, half, &local, &all);
    let sure = root.area() * root.inner.z[0];
    let mut sums = Sums::default();
    let mut gap = root.gap();
    let mut pending = BinaryHeap::from([Pending(gap, root)]);
    let mut columns = 1;
    let mut volume = sure.max(f64::MIN_POSITIVE);
    while 0.5 * gap > tolerance * volume && columns + 3 <= MAX_COLUMNS {
        let Some(Pending(g, column)) = pending.pop() else {
            break;
        };
        gap -= g;
        volume -= column.area() * column.inner.z[0];
        for child in column.split(&local) {
            let g = child.gap();
            gap += g;
            volume += child.area() * child.inner.z[0];
            if g > 0.0 {
                pending.push(Pending(g, child));
            } else {
                child.add_to(&mut sums);
            }
        }
        columns += 3;
    }
    for Pending(_, column) in pending {
        column.add_to(&mut sums);
    }
    finish(&sums, origin, columns)
}

/// Centroid, inertia about it and their bounds from the moment sums.
fn finish(sums: &Sums, origin: DVec3, columns: usize) -> UnionMass {
    let (e, b) = (&sums.estimate, &sums.bound);
    let (v, dv) = (e[0], b[0]);
    let first = DVec3::new(e[1], e[2], e[3]);
    let d_first = DVec3::new(b[1], b[2], b[3]);
    let v_low = (v - dv).max(f64::MIN_POSITIVE);
    // |a/v − a₀/v₀| ≤ δ/(v₀−Δ) + |a₀|Δ/(v₀(v₀−Δ))
    let d_centroid = d_first / v_low + first.abs() * dv / (v * v_low);
    let second = DMat3::from_cols_array(&[e[4], e[7], e[8], e[7], e[5], e[9], e[8], e[9], e[6]]);
    let d_second = DMat3::from_cols_array(&[b[4], b[7], b[8], b[7], b[5], b[9], b[8], b[9], b[6]]);
    // about the centroid: S_c = S − M Mᵀ / V, bounded entry by entry
    let shift = |i: usize, j: usize| {
        let (a, c) = (first[i], first[j]);
        let (da, dc) = (d_first[i], d_first[j]);
        (a.abs() * dc + c.abs() * da + da * dc) / v_low + (a * c).abs() * dv / (v * v_low)
    };
    let centred = second - outer(first, first) / v;
    let d_centred = d_second
        + DMat3::from_cols_array_2d(&std::array::from_fn(|j| {
            std::array::from_fn(|i| shift(i, j))
        }));
    let trace = centred.x_axis.x + centred.y_axis.y + centred.z_axis.z;
    let inertia = DMat3::from_diagonal(DVec3::splat(trace)) - centred;
    let d_diag = DVec3::new(d_centred.x_axis.x, d_centred.y_axis.y, d_centred.z_axis.z);
    let d_inertia = DMat3::from_cols_array_2d(&std::array::from_fn(|j| {
        std::array::from_fn(|i| {
            if i == j {
                d_diag.element_sum() - d_diag[i]
            } else {
                d_centred.col(j)[i]
            }
        })
    }));
    let frobenius = d_inertia
        .to_cols_array()
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt();
    let (principal, axes) = symmetric_eigen(inertia);
    UnionMass {
        properties: MassProperties {
            volume: v,
            centroid: origin + first / v,
            inertia,
            principal,
            axes: DQuat::from_mat3(&axes).normalize(),
        },
        volume_bound: dv,
        centroid_bound: d_centroid.length(),
        moment_bound: frobenius,
        columns,
    }
}

/// Sorted, disjoint union of closed intervals.
fn merge(mut intervals: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    intervals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged: Vec<(f64, f64)> = Vec::with_capacity(intervals.len());
    for (a, b) in intervals {
        match merged.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => merged.push((a, b)),
        }
    }
    merged
}
