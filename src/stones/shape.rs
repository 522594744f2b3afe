//! Angular stone shapes: the convex polytope cut from a box by random planes,
//! sampled along the rays of a geodesic sphere, then stretched to the
//! elongation and flatness asked for. Crushed rock is close to convex, with
//! flat fracture faces meeting at sharp edges; this is that, seeded.

use glam::DVec3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A closed triangle mesh, outward-oriented, in arbitrary units.
#[derive(Debug, Clone, PartialEq)]
pub struct StoneMesh {
    /// Vertices.
    pub vertices: Vec<DVec3>,
    /// Triangles, counter-clockwise from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Subdivisions of the icosahedron whose rays sample a stone (2 → 320 triangles).
const SUBDIVISIONS: usize = 2;

/// Shape controls of one stone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeSpec {
    /// Intermediate / long axis, (0, 1].
    pub elongation: f64,
    /// Short / intermediate axis, (0, 1].
    pub flatness: f64,
    /// Random fracture planes besides the six of the box.
    pub fractures: usize,
}

/// A seeded angular stone with long axis ≈ 2 along x.
pub fn stone(spec: ShapeSpec, rng: &mut ChaCha8Rng) -> StoneMesh {
    let sphere = icosphere(SUBDIVISIONS);
    // half-spaces n·x <= h: the six faces of a box, then random fractures
    let mut planes: Vec<(DVec3, f64)> = DVec3::AXES
        .iter()
        .flat_map(|a| [*a, -*a])
        .map(|n| (n, rng.random_range(0.85..1.0)))
        .collect();
    for _ in 0..spec.fractures {
        let n = loop {
            let v = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            if (0.01..=1.0).contains(&v.length_squared()) {
                break v.normalize();
            }
        };
        planes.push((n, rng.random_range(0.5..0.85)));
    }
    // the polytope's radial function along each ray
    let vertices = sphere
        .vertices
        .iter()
        .map(|u| {
            let r = planes
                .iter()
                .filter(|(n, _)| n.dot(*u) > 1e-9)
                .map(|(n, h)| h / n.dot(*u))
                .fold(f64::INFINITY, f64::min);
            *u * r
        })
        .map(|p| p * DVec3::new(1.0, spec.elongation, spec.elongation * spec.flatness))
        .collect();
    StoneMesh {
        vertices,
        triangles: sphere.triangles,
    }
}

/// Unit geodesic sphere: an icosahedron with each triangle split in four `n` times.
fn icosphere(n: usize) -> StoneMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut vertices: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..n {
        let mut midpoints = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, vertices: &mut Vec<DVec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                vertices.push(((vertices[a as usize] + vertices[b as usize]) * 0.5).normalize());
                (vertices.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let (ab, bc, ca) = (
                mid(a, b, &mut vertices),
                mid(b, c, &mut vertices),
                mid(c, a, &mut vertices),
            );
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    StoneMesh {
        vertices,
        triangles,
    }
}
