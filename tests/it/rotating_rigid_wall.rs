//! Rigid-body walls that turn about their centre of mass: a sphere striking
//! a hinged bar exchanges momentum as the rigid-body collision law says, and
//! a free body spinning with no moment keeps its spin.

use crate::common::*;
use ballast::dem::clump::Solid;
use ballast::dem::{
    Interaction, Motion, RigidWall, SphereSpec, TimeStep, TriMesh, Wall, WallShape, World,
    WorldBuilder,
};
use ballast::scene::{examples, LoadedScene, SceneSource};
use glam::{DMat3, DQuat, DVec3};

/// A bar of `half` half-extents around the origin as a rigid body of `mass`
/// kg, free to turn about `free_rotation` and to translate along `free_axes`,
/// its inertia that of the uniform box.
fn bar(half: DVec3, mass: f64, free_axes: DVec3, free_rotation: DVec3, turn: DQuat) -> Wall {
    let soup: Vec<[DVec3; 3]> = box_soup(-half, half)
        .into_iter()
        .map(|t| t.map(|v| turn * v))
        .collect();
    let props = Solid::from_soup(&soup, 1e-12).unwrap().mass_properties();
    assert!(props.centroid.length() < 1e-12);
    let body = RigidWall {
        inertia: props.inertia * (mass / props.volume),
        free_rotation,
        ..RigidWall::translating(mass, DVec3::ZERO, free_axes)
    };
    Wall::new(
        WallShape::Mesh(TriMesh::from_soup(&soup, 1e-12).unwrap()),
        0,
    )
    .with_motion(Motion::RigidBody(body))
}

fn world_with(wall: Wall, spheres: &[SphereSpec]) -> World {
    let mut b = WorldBuilder::new(config(TimeStep::Auto));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.0, 1.0));
    for s in spheres {
        b.sphere(*s);
    }
    b.wall(wall);
    b.build().unwrap()
}

/// A frictionless elastic sphere of mass m strikes a bar hinged at its centre
/// of mass at lever arm r: as a collision with the effective mass I/r² the bar
/// leaves at ω = 2 m v r / (I + m r²) and the sphere at v (m r² − I)/(m r² + I).
/// Both within 0.1 % of the impact speed, and the kinetic energy and the angular
/// momentum about the hinge within 0.5 %.
#[test]
fn sphere_strikes_a_hinged_bar_as_rigid_body_collision_predicts() {
    let (radius, arm, speed) = (0.05, 0.2, 1.0);
    let half = DVec3::new(0.3, 0.05, 0.025);
    let mass_bar = 2.0;
    let wall = bar(half, mass_bar, DVec3::ZERO, DVec3::Y, DQuat::IDENTITY);
    let at = DVec3::new(arm, 0.0, half.z + radius * 1.000001);
    let mut w = world_with(
        wall,
        &[SphereSpec {
            velocity: DVec3::new(0.0, 0.0, -speed),
            ..SphereSpec::at_rest(radius, 0, at)
        }],
    );
    let m = w.spheres.mass[0];
    let inertia = mass_bar / 12.0 * (4.0 * half.x * half.x + 4.0 * half.z * half.z);
    let spin_momentum = |w: &World| {
        let r = w.spheres.position[0] - w.walls[0].pose.offset;
        (r.cross(w.spheres.velocity[0] * m)).y + inertia * w.walls[0].angular_velocity.y
    };
    let energy = |w: &World| {
        0.5 * m * w.spheres.velocity[0].length_squared()
            + 0.5 * inertia * w.walls[0].angular_velocity.length_squared()
    };
    let (l0, e0) = (spin_momentum(&w), energy(&w));
    run_impact(&mut w, 200_000, |w| (w.max_overlap(), 0.0));
    let omega = w.walls[0].angular_velocity;
    let v = w.spheres.velocity[0];
    let lever = m * arm * arm;
    let omega_expected = 2.0 * m * speed * arm / (inertia + lever);
    let v_expected = -speed * (lever - inertia) / (lever + inertia);
    eprintln!(
        "bar ω {omega} (expected {omega_expected:.5} about y), sphere v {v} (expected z {v_expected:.5}), \
         turned {:.2e} rad",
        w.walls[0].pose.rotation.to_scaled_axis().length()
    );
    assert!(
        omega.x == 0.0 && omega.z == 0.0,
        "turns about y only: {omega}"
    );
    assert!(
        (omega.y - omega_expected).abs() * arm < 0.001 * speed,
        "ω {} vs {omega_expected}",
        omega.y
    );
    assert!(
        (v.z - v_expected).abs() < 0.001 * speed,
        "v {v} vs {v_expected}"
    );
    assert!(w.walls[0].pose.offset == DVec3::ZERO, "the hinge holds");
    assert!(rel(energy(&w), e0) < 0.005, "energy {} vs {e0}", energy(&w));
    assert!(
        rel(spin_momentum(&w), l0) < 0.005,
        "L {} vs {l0}",
        spin_momentum(&w)
    );
}

/// A free asymmetric body turned off the world axes, spinning about its axis
/// of largest inertia with no moment on it, keeps that spin: after 20 000
/// automatic steps the angular velocity is within 1e-6 of where it started
/// and the body has turned through ω t about it (1e-6 rad).
#[test]
fn free_body_keeps_a_spin_about_its_principal_axis() {
    let turn = DQuat::from_euler(glam::EulerRot::XYZ, 0.4, -0.7, 1.1);
    let half = DVec3::new(0.2, 0.1, 0.05);
    let wall = bar(half, 3.0, DVec3::ONE, DVec3::ONE, turn);
    // the largest moment of a box is about its shortest side (z here)
    let axis = turn * DVec3::Z;
    let mut w = world_with(
        wall,
        &[SphereSpec::at_rest(0.02, 0, DVec3::new(0.0, 0.0, 0.9))],
    );
    let spin = 5.0;
    w.walls[0].angular_velocity = axis * spin;
    let steps = 20_000;
    w.run(steps).unwrap();
    let t = w.time();
    let omega = w.walls[0].angular_velocity;
    let turned = w.walls[0].pose.rotation.to_scaled_axis();
    eprintln!(
        "ω {omega} after {t:.4} s; turned {turned} (expected {})",
        axis * spin * t
    );
    assert!((omega - axis * spin).length() < 1e-6 * spin, "ω {omega}");
    let expected = (spin * t).rem_euclid(std::f64::consts::TAU);
    let angle = DQuat::from_scaled_axis(turned).to_axis_angle();
    let about_axis = if angle.0.dot(axis) > 0.0 {
        angle.1
    } else {
        -angle.1
    };
    assert!(
        (about_axis.rem_euclid(std::f64::consts::TAU) - expected).abs() < 1e-6,
        "turned {about_axis} vs {expected}"
    );
}

/// The same body spinning about an axis off its principal axes tumbles; with
/// no moment its angular momentum in the world (I ω with I = R I₀ Rᵀ) and its
/// kinetic energy stay put: both within 0.01 % over 20 000 automatic steps.
#[test]
fn free_body_tumbling_keeps_angular_momentum_and_energy() {
    let turn = DQuat::from_euler(glam::EulerRot::XYZ, 0.4, -0.7, 1.1);
    let half = DVec3::new(0.2, 0.1, 0.05);
    let wall = bar(half, 3.0, DVec3::ONE, DVec3::ONE, turn);
    let RigidWall { inertia, .. } = match &wall.motion {
        Motion::RigidBody(b) => *b,
        _ => unreachable!(),
    };
    let mut w = world_with(
        wall,
        &[SphereSpec::at_rest(0.02, 0, DVec3::new(0.0, 0.0, 0.9))],
    );
    w.walls[0].angular_velocity = DVec3::new(3.0, -2.0, 4.0);
    let state = |w: &World| {
        let r = DMat3::from_quat(w.walls[0].pose.rotation);
        let world_inertia = r * inertia * r.transpose();
        let omega = w.walls[0].angular_velocity;
        (
            world_inertia * omega,
            0.5 * omega.dot(world_inertia * omega),
        )
    };
    let (l0, e0) = state(&w);
    w.run(20_000).unwrap();
    let (l, e) = state(&w);
    eprintln!("L {l0} → {l}, E {e0:.6} → {e:.6} over {:.4} s", w.time());
    assert!((l - l0).length() < 1e-4 * l0.length(), "L {l0} → {l}");
    assert!(rel(e, e0) < 1e-4, "E {e0} → {e}");
}

/// The drop example with its plate replaced by `wall` (a `[[walls]]` table),
/// loaded from `dir` with a closed box STL `box.stl` of [0, 0.25] × [0, 0.125] ×
/// [0, 0.0625] m beside it (sides a float32 STL holds exactly).
fn scene_with(dir: &std::path::Path, wall: &str) -> Result<LoadedScene, String> {
    let stl =
        ballast::io::stl::soup_bytes(&box_soup(DVec3::ZERO, DVec3::new(0.25, 0.125, 0.0625)), 1.0);
    std::fs::write(dir.join("box.stl"), stl).unwrap();
    let text = examples::scene_text("drop").unwrap();
    let plate = text.find("[[walls]]").unwrap();
    let end = text.find("[output]").unwrap();
    let text = format!("{}{wall}\n{}", &text[..plate], &text[end..]);
    LoadedScene::load(SceneSource::from_text("bad.toml", &text, dir), &[])
        .map_err(|e| e.to_string())
}

/// The rigid body and pivot of the box mesh wall with `keys` (pivot, motion) added.
fn mesh_body(dir: &std::path::Path, keys: &str) -> (RigidWall, DVec3) {
    let scene = scene_with(dir, &format!("{MESH_BODY}{keys}")).unwrap();
    let built = scene.build().unwrap_or_else(|e| panic!("{e}"));
    let wall = &built.world.walls[0];
    match &wall.motion {
        Motion::RigidBody(b) => (*b, wall.pivot),
        other => panic!("not a rigid body: {other:?}"),
    }
}

const MESH_BODY: &str = r#"[[walls]]
kind = "mesh"
stl = "box.stl"
material = "steel"
"#;

/// A turning mesh wall takes the closed mesh's centroid as its pivot and
/// the uniform box's inertia m/12 (b² + c²) about it (1e-9); given moments
/// and a given pivot are used as they are.
#[test]
fn scene_rigid_body_turns_about_the_mesh_centre_of_mass() {
    let dir = tempfile::tempdir().unwrap();
    let (body, pivot) = mesh_body(
        dir.path(),
        "motion = { kind = \"rigid_body\", mass = 6.0, free_rotation = [true, true, false] }",
    );
    assert!(
        (pivot - DVec3::new(0.125, 0.0625, 0.03125)).length() < 1e-12,
        "{pivot}"
    );
    let (a, b, c) = (0.25f64, 0.125f64, 0.0625f64);
    let expected = DVec3::new(b * b + c * c, a * a + c * c, a * a + b * b) * (6.0 / 12.0);
    let diagonal = DVec3::new(
        body.inertia.x_axis.x,
        body.inertia.y_axis.y,
        body.inertia.z_axis.z,
    );
    assert!(
        (diagonal - expected).length() < 1e-9 * expected.length(),
        "{diagonal} vs {expected}"
    );
    assert!(
        body.inertia.x_axis.y.abs() < 1e-12,
        "principal along the box edges"
    );
    assert_eq!(body.free_rotation, DVec3::new(1.0, 1.0, 0.0));

    let (body, pivot) = mesh_body(
        dir.path(),
        "pivot = [0.0, 0.0, 0.0]\nmotion = { kind = \"rigid_body\", mass = 6.0, free_rotation = [false, false, true], inertia = [0.1, 0.2, 0.25] }",
    );
    assert_eq!(pivot, DVec3::ZERO);
    assert_eq!(
        body.inertia,
        DMat3::from_diagonal(DVec3::new(0.1, 0.2, 0.25))
    );
}

/// Scenes a turning body cannot have are refused, naming the key and why.
#[test]
fn scene_rigid_body_rotation_errors_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let refused = |wall: &str| match scene_with(dir.path(), wall)
        .and_then(|s| s.build().map(|_| ()).map_err(|e| e.to_string()))
    {
        Ok(()) => panic!("accepted: {wall}"),
        Err(e) => e,
    };
    let turning =
        "motion = { kind = \"rigid_body\", mass = 6.0, free_rotation = [false, true, false] }";
    let cases = [
        (
            format!("[[walls]]\nkind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nmaterial = \"steel\"\n{turning}"),
            vec!["walls[0].motion.free_rotation", "only a mesh wall may rotate"],
        ),
        (
            format!("[[walls]]\nkind = \"cylinder\"\ncenter = [0.0, 0.0, 0.0]\nradius = 0.05\nheight = 0.1\nmaterial = \"steel\"\n{turning}"),
            vec!["walls[0].motion.free_rotation", "turning needs", "closed mesh", "open"],
        ),
        (
            format!("{MESH_BODY}pivot = [0.0, 0.0, 0.0]\n{turning}"),
            vec!["walls[0].pivot", "centre of mass", "[0.125, 0.0625, 0.03125]"],
        ),
        (
            format!("{MESH_BODY}motion = {{ kind = \"rigid_body\", mass = 6.0, free_rotation = [true, false, false], inertia = [1.0, 0.2, 0.3] }}"),
            vec!["walls[0].motion.inertia", "no moment above the sum of the other two"],
        ),
        (
            format!("{MESH_BODY}motion = {{ kind = \"rigid_body\", mass = 6.0, free_rotation = [true, false, false], inertia = [0.0, 0.2, 0.3] }}"),
            vec!["walls[0].motion.inertia", "> 0"],
        ),
    ];
    for (wall, parts) in cases {
        let e = refused(&wall);
        eprintln!("{e}");
        for p in parts {
            assert!(e.contains(p), "'{p}' missing from: {e}");
        }
    }
}

/// A tamping sleeper free to turn pivots about its box centre with the
/// uniform box's inertia; one that is not keeps its bottom-centre pivot and
/// no rotation.
#[test]
fn tamping_sleeper_may_turn_about_its_centre() {
    let source = SceneSource::example("tamp_bed").unwrap();
    let sleeper = |sets: &[String]| {
        let scene = LoadedScene::load(source.clone(), sets).unwrap_or_else(|e| panic!("{e}"));
        let built = scene.built_tamping().unwrap().expect("a tamping scene");
        let spec = scene.scene.tamping.clone().unwrap().sleeper;
        match built.sleeper.motion {
            Motion::RigidBody(b) => (b, built.sleeper.pivot, spec),
            other => panic!("{other:?}"),
        }
    };
    let (fixed, bottom, spec) = sleeper(&[]);
    assert!(!fixed.rotates());
    assert_eq!(bottom, DVec3::from_array(spec.bottom_center));
    let (free, centre, _) = sleeper(&["tamping.sleeper.free_rotation=[true, false, false]".into()]);
    let [w, l, d] = spec.size;
    assert!(
        (centre - (bottom + DVec3::Z * 0.5 * d)).length() < 1e-9,
        "{centre}"
    );
    let expected = spec.mass / 12.0 * (l * l + d * d);
    assert!(
        rel(free.inertia.x_axis.x, expected) < 1e-9,
        "{} vs {expected}",
        free.inertia.x_axis.x
    );
    assert!(rel(free.inertia.y_axis.y, spec.mass / 12.0 * (w * w + d * d)) < 1e-9);
    assert_eq!(free.free_rotation, DVec3::X);
}

/// A contact's effective mass sees the wall's own: on a bar hinged about y,
/// a push along z at lever r moves that point as a mass I_yy / r² would
/// (1e-12), a push along the hinge not at all, and a bar that may also slide
/// along z adds 1/M.
#[test]
fn a_hinged_bar_yields_at_a_point_as_its_inertia_over_the_lever_squared() {
    let half = DVec3::new(0.3, 0.05, 0.025);
    let mass = 2.0;
    let inertia = mass / 12.0 * (4.0 * half.x * half.x + 4.0 * half.z * half.z);
    let point = DVec3::new(0.2, 0.0, half.z);
    let hinged = bar(half, mass, DVec3::ZERO, DVec3::Y, DQuat::IDENTITY);
    let c = hinged.compliance_at(point, DVec3::Z);
    assert!((c * inertia / 0.04 - 1.0).abs() < 1e-12, "{c}");
    assert!(hinged.compliance_at(point, DVec3::Y).abs() < 1e-15);
    let sliding = bar(half, mass, DVec3::Z, DVec3::Y, DQuat::IDENTITY);
    let c = sliding.compliance_at(point, DVec3::Z);
    assert!((c - (1.0 / mass + 0.04 / inertia)).abs() < 1e-12 * c, "{c}");
    assert_eq!(floor().compliance_at(point, DVec3::Z), 0.0);
}
