//! Closed triangle meshes as solids: checked to be watertight, manifold and
//! consistently oriented, with exact mass properties (volume, centroid,
//! inertia tensor, principal axes) by the divergence theorem.

use glam::{DMat3, DQuat, DVec3};
use thiserror::Error;

use crate::dem::eigen::symmetric_eigen;
use crate::dem::mesh::{is_degenerate, weld};

/// Why a mesh is not a solid.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SolidError {
    /// A vertex is not finite.
    #[error("a vertex is not finite")]
    NotFinite,
    /// A triangle has no area.
    #[error("triangle {0} is degenerate (zero area); remove it or repair the mesh")]
    Degenerate(usize),
    /// An edge belongs to one triangle only.
    #[error("the mesh is open: {count} edges border only one triangle (one near {near:?}); a solid needs a closed surface")]
    Open {
        /// Number of open edges.
        count: usize,
        /// A point on one of them.
        near: [f64; 3],
    },
    /// An edge belongs to three or more triangles.
    #[error("the mesh is not manifold: an edge near {near:?} belongs to {triangles} triangles")]
    NonManifold {
        /// Midpoint of the edge.
        near: [f64; 3],
        /// Triangles sharing it.
        triangles: usize,
    },
    /// Two neighbouring triangles face opposite ways.
    #[error(
        "the mesh is not consistently oriented: triangles meeting near {near:?} face opposite ways"
    )]
    Inconsistent {
        /// Midpoint of the shared edge.
        near: [f64; 3],
    },
    /// Zero enclosed volume.
    #[error("the mesh encloses no volume")]
    Flat,
}

/// A closed, manifold, outward-oriented triangle mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// Welded vertices, m.
    pub vertices: Vec<DVec3>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Mass properties of a solid of unit density (multiply mass and inertia by ρ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Volume, m³.
    pub volume: f64,
    /// Centroid, m.
    pub centroid: DVec3,
    /// Inertia tensor about the centroid, per unit density, m⁵.
    pub inertia: DMat3,
    /// Principal moments, ascending, per unit density, m⁵.
    pub principal: DVec3,
    /// Rotation from the principal frame to the mesh frame.
    pub axes: DQuat,
}

impl Solid {
    /// Welds `soup` (vertices closer than `tolerance` merge) and checks it is a
    /// solid. An inside-out mesh (all triangles clockwise) is turned around.
    pub fn from_soup(soup: &[[DVec3; 3]], tolerance: f64) -> Result<Self, SolidError> {
        let (vertices, mut triangles) = weld(soup, tolerance).map_err(|_| SolidError::NotFinite)?;
        if let Some(i) = triangles.iter().position(|t| is_degenerate(&vertices, *t)) {
            return Err(SolidError::Degenerate(i));
        }
        check_edges(&vertices, &triangles)?;
        let mut solid = Solid {
            vertices,
            triangles: triangles.clone(),
        };
        let v = solid.signed_volume();
        if v == 0.0 || !v.is_finite() {
            return Err(SolidError::Flat);
        }
        if v < 0.0 {
            for t in &mut triangles {
                t.swap(1, 2);
            }
            solid.triangles = triangles;
        }
        Ok(solid)
    }

    fn corners(&self, t: &[u32; 3]) -> [DVec3; 3] {
        t.map(|i| self.vertices[i as usize])
    }

    fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                a.dot(b.cross(c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Exact volume, centroid and inertia: each triangle and the origin span a
    /// signed tetrahedron whose moments are closed-form.
    pub fn mass_properties(&self) -> MassProperties {
        // shift to a point inside the bounding box so the sums do not cancel
        let origin =
            self.vertices.iter().fold(DVec3::ZERO, |s, v| s + *v) / self.vertices.len() as f64;
        let mut volume = 0.0;
        let mut first = DVec3::ZERO;
        let mut second = DMat3::ZERO; // ∫ x xᵀ dV about `origin`
        for t in &self.triangles {
            let [a, b, c] = self.corners(t).map(|p| p - origin);
            let det = a.dot(b.cross(c));
            volume += det / 6.0;
            first += (a + b + c) * (det / 24.0);
            // ∫ over the tetrahedron (0, a, b, c) of x xᵀ = det/120 · (Σ p pᵀ + s sᵀ), s = a + b + c
            let s = a + b + c;
            second += (outer(a, a) + outer(b, b) + outer(c, c) + outer(s, s)) * (det / 120.0);
        }
        let centroid_local = first / volume;
        let c = second - outer(centroid_local, centroid_local) * volume;
        let inertia = DMat3::from_diagonal(DVec3::splat(c.x_axis.x + c.y_axis.y + c.z_axis.z)) - c;
        let (principal, axes) = symmetric_eigen(inertia);
        MassProperties {
            volume,
            centroid: origin + centroid_local,
            inertia,
            principal,
            axes: DQuat::from_mat3(&axes).normalize(),
        }
    }

    /// Surface area, m².
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }
}

/// a bᵀ.
pub(super) fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Every edge must join exactly two triangles that traverse it in opposite directions.
fn check_edges(vertices: &[DVec3], triangles: &[[u32; 3]]) -> Result<(), SolidError> {
    use std::collections::HashMap;
    let mut edges: HashMap<(u32, u32), (usize, i32)> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_insert((0, 0));
            e.0 += 1;
            e.1 += if a < b { 1 } else { -1 };
        }
    }
    let mid = |(a, b): (u32, u32)| (0.5 * (vertices[a as usize] + vertices[b as usize])).to_array();
    let mut open: Vec<(u32, u32)> = edges
        .iter()
        .filter(|(_, u)| u.0 == 1)
        .map(|(e, _)| *e)
        .collect();
    open.sort_unstable();
    if let Some(&first) = open.first() {
        return Err(SolidError::Open {
            count: open.len(),
            near: mid(first),
        });
    }
    let mut keys: Vec<_> = edges.keys().copied().collect();
    keys.sort_unstable();
    for e in keys {
        let (count, direction) = edges[&e];
        if count > 2 {
            return Err(SolidError::NonManifold {
                near: mid(e),
                triangles: count,
            });
        }
        if direction != 0 {
            return Err(SolidError::Inconsistent { near: mid(e) });
        }
    }
    Ok(())
}
