//! Mass properties of closed STL solids against exact values (1e-9 relative),
//! and the meshes that are not solids refused with the reason.

use crate::common::box_soup;
use ballast::dem::clump::{Solid, SolidError};
use ballast::io::stl::read_placed;
use glam::{DMat3, DQuat, DVec3};

/// The box [0, s] (s per axis) as ASCII STL.
fn box_stl(s: DVec3) -> String {
    let mut text = String::from("solid box\n");
    for tri in box_soup(DVec3::ZERO, s) {
        text.push_str(" facet normal 0 0 0\n  outer loop\n");
        for p in tri {
            text.push_str(&format!("   vertex {} {} {}\n", p.x, p.y, p.z));
        }
        text.push_str("  endloop\n endfacet\n");
    }
    text + "endsolid box\n"
}

fn close(a: f64, b: f64, what: &str) {
    let scale = a.abs().max(b.abs()).max(1e-300);
    assert!((a - b).abs() <= 1e-9 * scale, "{what}: {a} vs {b}");
}

#[test]
fn box_mass_properties_are_exact() {
    // 40 × 30 × 20 mm in millimetres, scaled to metres, rotated and moved
    let q = DQuat::from_euler(glam::EulerRot::ZYX, 0.4, -0.2, 1.1);
    let at = DVec3::new(0.3, -0.2, 0.15);
    let soup = read_placed(
        box_stl(DVec3::new(40.0, 30.0, 20.0)).as_bytes(),
        1e-3,
        q,
        at,
    )
    .unwrap();
    let solid = Solid::from_soup(&soup, 1e-9).unwrap();
    let m = solid.mass_properties();
    let (a, b, c) = (0.04, 0.03, 0.02);
    let v = a * b * c;
    close(m.volume, v, "volume");
    let centre = at + q * DVec3::new(a, b, c) * 0.5;
    for k in 0..3 {
        close(m.centroid[k], centre[k], "centroid");
    }
    let expected = DVec3::new(b * b + c * c, a * a + c * c, a * a + b * b) * (v / 12.0);
    // principal moments ascending: about the long axis a is smallest
    let mut want = expected.to_array();
    want.sort_by(f64::total_cmp);
    for (got, want) in m.principal.to_array().iter().zip(want) {
        close(*got, want, "principal moment");
    }
    // the full tensor is R diag Rᵀ in the mesh frame
    let r = DMat3::from_quat(q);
    let tensor = r * DMat3::from_diagonal(expected) * r.transpose();
    for (x, y) in m.inertia.to_cols_array().iter().zip(tensor.to_cols_array()) {
        assert!((x - y).abs() <= 1e-9 * expected.max_element(), "{x} vs {y}");
    }
    close(solid.area(), 2.0 * (a * b + b * c + a * c), "area");
}

#[test]
fn tetrahedron_mass_properties_are_exact() {
    let (o, x, y, z) = (DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z);
    let soup = [[o, y, x], [o, x, z], [o, z, y], [x, y, z]];
    let m = Solid::from_soup(&soup, 1e-12).unwrap().mass_properties();
    close(m.volume, 1.0 / 6.0, "volume");
    for k in 0..3 {
        close(m.centroid[k], 0.25, "centroid");
    }
    // about the centroid: I_xx = 1/80, I_xy = +1/480 (unit density)
    close(m.inertia.x_axis.x, 1.0 / 80.0, "Ixx");
    close(m.inertia.y_axis.y, 1.0 / 80.0, "Iyy");
    close(m.inertia.z_axis.z, 1.0 / 80.0, "Izz");
    close(m.inertia.y_axis.x, 1.0 / 480.0, "Ixy");
    close(m.inertia.z_axis.x, 1.0 / 480.0, "Ixz");
    // principal: the symmetry axis (1,1,1) gets 1/80 + 2/480, the others 1/80 − 1/480
    close(m.principal.x, 1.0 / 80.0 - 1.0 / 480.0, "principal 1");
    close(m.principal.y, 1.0 / 80.0 - 1.0 / 480.0, "principal 2");
    close(m.principal.z, 1.0 / 80.0 + 2.0 / 480.0, "principal 3");
    let axis = m.axes * DVec3::Z;
    close(axis.dot(DVec3::ONE).abs(), 3f64.sqrt(), "symmetry axis");
    // an inside-out copy is turned around, not refused
    let inside_out: Vec<_> = soup.iter().map(|t| [t[0], t[2], t[1]]).collect();
    close(
        Solid::from_soup(&inside_out, 1e-12)
            .unwrap()
            .mass_properties()
            .volume,
        1.0 / 6.0,
        "flipped",
    );
}

#[test]
fn meshes_that_are_not_solids_are_refused_with_the_reason() {
    let soup = read_placed(
        box_stl(DVec3::ONE).as_bytes(),
        1.0,
        DQuat::IDENTITY,
        DVec3::ZERO,
    )
    .unwrap();
    let open = &soup[..10];
    assert!(matches!(
        Solid::from_soup(open, 1e-9),
        Err(SolidError::Open { count: 4, .. })
    ));
    let mut flipped = soup.clone();
    flipped[3] = [flipped[3][0], flipped[3][2], flipped[3][1]];
    assert!(matches!(
        Solid::from_soup(&flipped, 1e-9),
        Err(SolidError::Inconsistent { .. })
    ));
    let mut fin = soup.clone();
    let (a, b) = (soup[0][0], soup[0][1]);
    fin.extend([
        [a, b, DVec3::new(0.5, 0.5, -1.0)],
        [b, a, DVec3::new(0.5, 0.5, -1.0)],
    ]);
    assert!(matches!(
        Solid::from_soup(&fin, 1e-9),
        Err(SolidError::NonManifold { triangles: 4, .. })
    ));
    let mut sliver = soup.clone();
    sliver.push([a, a, b]);
    let e = Solid::from_soup(&sliver, 1e-9).unwrap_err();
    assert_eq!(e, SolidError::Degenerate(12));
    assert!(e.to_string().contains("degenerate"));
}
