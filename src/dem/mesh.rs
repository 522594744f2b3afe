//! Triangle meshes built for contact: welded vertices, no degenerate triangles,
//! closest-point queries that know whether they hit a face, an edge or a vertex.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::error::DemError;

/// Which part of a triangle a closest point lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// Strictly inside the face.
    Face,
    /// On an edge (not at a vertex).
    Edge,
    /// At a vertex.
    Vertex,
}

/// A triangle mesh in its reference frame plus its current world-frame vertices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TriMesh {
    /// Welded vertices, reference frame, m.
    pub vertices: Vec<DVec3>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
    /// Vertices at the wall's current pose, m.
    pub world: Vec<DVec3>,
    /// Whether every edge joins exactly two triangles: the mesh bounds a
    /// solid (a sleeper, a tine), so points can be inside it.
    #[serde(default)]
    pub closed: bool,
}

impl TriMesh {
    /// Builds a mesh from a triangle soup, welding vertices closer than
    /// `weld_tolerance` (m) and dropping triangles of (near) zero area.
    pub fn from_soup(soup: &[[DVec3; 3]], weld_tolerance: f64) -> Result<Self, DemError> {
        let (vertices, all) = weld(soup, weld_tolerance)?;
        let triangles: Vec<[u32; 3]> = all
            .into_iter()
            .filter(|t| !is_degenerate(&vertices, *t))
            .collect();
        if triangles.is_empty() {
            return Err(DemError::InvalidParameter {
                what: "mesh triangles".into(),
                key: "stl",
                value: soup.len() as f64,
                allowed: "at least one non-degenerate triangle".into(),
            });
        }
        let closed = every_edge_shared_twice(&triangles);
        Ok(TriMesh {
            world: vertices.clone(),
            vertices,
            triangles,
            closed,
        })
    }

    /// Whether `p` lies inside the solid a closed mesh bounds, at the current
    /// pose (always false for an open mesh): the triangles' solid angles seen
    /// from `p` sum to ±4π inside and to 0 outside.
    pub fn contains(&self, p: DVec3) -> bool {
        if !self.closed {
            return false;
        }
        let winding: f64 = (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                solid_angle(p, a, b, c)
            })
            .sum();
        winding.abs() > 2.0 * std::f64::consts::PI
    }

    /// Distance from `p` to the closest point of any triangle at the current pose, m.
    pub fn distance(&self, p: DVec3) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                closest_point_on_triangle(p, a, b, c).0.distance(p)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Corner positions of triangle `t` at the current pose.
    #[inline]
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.world[a as usize],
            self.world[b as usize],
            self.world[c as usize],
        ]
    }

    /// Largest distance of a reference vertex from `pivot`, m.
    pub fn reach_from(&self, pivot: DVec3) -> f64 {
        self.vertices
            .iter()
            .map(|v| v.distance(pivot))
            .fold(0.0, f64::max)
    }

    /// Axis-aligned bounds of the current vertices.
    pub fn world_bounds(&self) -> (DVec3, DVec3) {
        self.world.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        )
    }
}

/// Signed solid angle of triangle `a b c` seen from `p`, sr (Van Oosterom &
/// Strackee 1983): positive when the triangle turns counter-clockwise seen from `p`.
pub fn solid_angle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (x, y, z) = (a - p, b - p, c - p);
    let (lx, ly, lz) = (x.length(), y.length(), z.length());
    let num = x.dot(y.cross(z));
    let den = lx * ly * lz + x.dot(y) * lz + y.dot(z) * lx + z.dot(x) * ly;
    2.0 * num.atan2(den)
}

/// Whether every edge of `triangles` belongs to exactly two of them.
fn every_edge_shared_twice(triangles: &[[u32; 3]]) -> bool {
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    edges.sort_unstable();
    edges
        .chunk_by(|a, b| a == b)
        .all(|shared| shared.len() == 2)
}

/// Welds a triangle soup: vertices closer than `tolerance` (m) become one, and
/// each triangle becomes three vertex indices (degenerate ones included).
pub fn weld(soup: &[[DVec3; 3]], tolerance: f64) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), DemError> {
    let mut welder = Welder {
        vertices: Vec::new(),
        lookup: std::collections::HashMap::new(),
        cell: tolerance.max(1e-12) * 4.0,
        tolerance,
    };
    let mut triangles = Vec::with_capacity(soup.len());
    for tri in soup {
        if tri.iter().any(|p| !p.is_finite()) {
            return Err(DemError::InvalidParameter {
                what: "mesh vertex".into(),
                key: "stl",
                value: f64::NAN,
                allowed: "finite coordinates".into(),
            });
        }
        triangles.push(tri.map(|p| welder.weld(p)));
    }
    Ok((welder.vertices, triangles))
}

/// Whether triangle `t` has (near) zero area: repeated vertices, or an area
/// below 1e-12 of its longest edge squared.
pub fn is_degenerate(vertices: &[DVec3], t: [u32; 3]) -> bool {
    if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
        return true;
    }
    let [a, b, c] = t.map(|i| vertices[i as usize]);
    let longest = (b - a).length().max((c - b).length()).max((a - c).length());
    (b - a).cross(c - a).length() <= 1e-12 * longest * longest
}

/// Merges vertices closer than a tolerance, through a hash of coarse cells.
struct Welder {
    vertices: Vec<DVec3>,
    lookup: std::collections::HashMap<[i64; 3], Vec<u32>>,
    cell: f64,
    tolerance: f64,
}

impl Welder {
    fn weld(&mut self, p: DVec3) -> u32 {
        let k = (p / self.cell).floor();
        let k = [k.x as i64, k.y as i64, k.z as i64];
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = self.lookup.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        if let Some(&v) = list
                            .iter()
                            .find(|&&v| self.vertices[v as usize].distance(p) <= self.tolerance)
                        {
                            return v;
                        }
                    }
                }
            }
        }
        let id = self.vertices.len() as u32;
        self.vertices.push(p);
        self.lookup.entry(k).or_default().push(id);
        id
    }
}

/// Closest point of triangle (a, b, c) to `p` and the feature it lies on
/// (Ericson, Real-Time Collision Detection, 5.1.5).
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, Feature::Edge);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, Feature::Edge);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, Feature::Edge);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, Feature::Face)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_point_regions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let (q, f) = closest_point_on_triangle(DVec3::new(0.2, 0.2, 1.0), a, b, c);
        assert_eq!(f, Feature::Face);
        assert!((q - DVec3::new(0.2, 0.2, 0.0)).length() < 1e-15);
        let (q, f) = closest_point_on_triangle(DVec3::new(0.5, -1.0, 0.3), a, b, c);
        assert_eq!(f, Feature::Edge);
        assert!((q - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-15);
        let (q, f) = closest_point_on_triangle(DVec3::new(-1.0, -1.0, 0.0), a, b, c);
        assert_eq!(f, Feature::Vertex);
        assert_eq!(q, a);
    }

    #[test]
    fn welding_merges_shared_corners_and_drops_slivers() {
        let soup = [
            [DVec3::ZERO, DVec3::X, DVec3::Y],
            [
                DVec3::X,
                DVec3::new(1.0, 1.0, 0.0),
                DVec3::Y + DVec3::splat(1e-12),
            ],
            [DVec3::ZERO, DVec3::X, DVec3::X * 2.0],
        ];
        let m = TriMesh::from_soup(&soup, 1e-9).unwrap();
        assert_eq!(m.vertices.len(), 5, "the sliver keeps its own far vertex");
        assert_eq!(m.triangles.len(), 2);
    }
}
