//! A flat plate made of many triangles behaves exactly like a plane: impacts on
//! a face, on a shared edge and on a shared vertex rebound as from a plane
//! (0.5 %), with one contact, never two or three.

use crate::common::*;
use ballast::dem::{Interaction, SphereSpec, TimeStep, TriMesh, Wall, WallShape, WorldBuilder};
use glam::DVec3;

const R: f64 = 0.02;

/// A square plate [-0.2, 0.2]² at z = 0 of 8 × 8 cells, two triangles each.
fn plate() -> Wall {
    let n = 8;
    let h = 0.4 / n as f64;
    let p = |i: usize, j: usize| DVec3::new(-0.2 + i as f64 * h, -0.2 + j as f64 * h, 0.0);
    let mut soup = Vec::new();
    for i in 0..n {
        for j in 0..n {
            soup.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
            soup.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
        }
    }
    Wall::new(WallShape::Mesh(TriMesh::from_soup(&soup, 1e-9).unwrap()), 0)
}

/// Rebound velocity, spin and the largest number of simultaneous contacts.
fn impact(wall: Wall, at: DVec3) -> (DVec3, DVec3, usize) {
    let mut b = WorldBuilder::new(config(TimeStep::Auto));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.3, 0.5));
    b.sphere(SphereSpec {
        velocity: DVec3::new(0.3, 0.1, -1.0),
        ..SphereSpec::at_rest(R, m, at + DVec3::new(0.0, 0.0, R * 1.000001))
    });
    b.wall(wall);
    let mut w = b.build().unwrap();
    let mut most = 0;
    run_impact(&mut w, 100_000, |w| {
        most = most.max(w.contact_count());
        (w.max_overlap(), 0.0)
    });
    (w.spheres.velocity[0], w.spheres.angular_velocity[0], most)
}

#[test]
fn triangulated_plate_rebounds_like_a_plane() {
    let h = 0.05;
    let spots = [
        ("face", DVec3::new(0.3 * h, 0.1 * h, 0.0)),
        ("diagonal edge", DVec3::new(0.5 * h, 0.5 * h, 0.0)),
        ("grid edge", DVec3::new(0.5 * h, 0.0, 0.0)),
        ("vertex", DVec3::new(0.0, 0.0, 0.0)),
        ("vertex off the origin", DVec3::new(2.0 * h, -h, 0.0)),
    ];
    for (name, at) in spots {
        // the reference plane sees the same relative path
        let (v_plane, w_plane, _) = impact(floor(), at);
        let (v_mesh, w_mesh, most) = impact(plate(), at);
        eprintln!(
            "{name}: mesh v {v_mesh} ω {w_mesh}, plane v {v_plane} ω {w_plane}, contacts {most}"
        );
        assert_eq!(most, 1, "{name}: one physical contact");
        assert!(
            (v_mesh - v_plane).length() < 0.005 * v_plane.length(),
            "{name}: {v_mesh} vs {v_plane}"
        );
        assert!(
            (w_mesh - w_plane).length() < 0.005 * w_plane.length(),
            "{name}: {w_mesh} vs {w_plane}"
        );
    }
}

#[test]
fn sphere_on_a_convex_edge_feels_one_contact() {
    // a box corner: the sphere lands on the top edge between two faces
    let a = DVec3::new(0.0, -0.1, 0.0);
    let b = DVec3::new(0.0, 0.1, 0.0);
    let soup = [
        [a, b, DVec3::new(-0.1, 0.1, 0.0)],
        [a, DVec3::new(-0.1, 0.1, 0.0), DVec3::new(-0.1, -0.1, 0.0)],
        [a, DVec3::new(0.0, -0.1, -0.1), b],
        [b, DVec3::new(0.0, -0.1, -0.1), DVec3::new(0.0, 0.1, -0.1)],
    ];
    let wall = Wall::new(WallShape::Mesh(TriMesh::from_soup(&soup, 1e-9).unwrap()), 0);
    let at = DVec3::new(0.005, 0.0, 0.0);
    let (_, _, most) = impact(wall, at);
    assert_eq!(most, 1);
}
