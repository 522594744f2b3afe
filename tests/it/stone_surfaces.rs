//! Clumps drawn as stones: a clump packed from an STL keeps that STL's
//! surface, posed so that it encloses the clump's member spheres wherever
//! the clump has moved and turned; one stored surface serves every clump of
//! a template; the surfaces survive a checkpoint; frames draw either the
//! stones or the members, never both; a stone that crossed a periodic
//! boundary is drawn in the primary cell.

use crate::common;

use std::sync::Arc;

use ballast::dem::clump::{ClumpSpec, ScaledSurface, Solid, Surface};
use ballast::dem::{Domain, Interaction, World, WorldBuilder, WorldConfig};
use ballast::run::checkpoint::{self, Checkpoint};
use ballast::scene::{LoadedScene, SceneSource};
use ballast::view::{ClumpLook, Frame, FrameOptions, StoneInstance};
use glam::{DQuat, DVec3};

fn example(name: &str) -> World {
    let loaded = LoadedScene::load(SceneSource::example(name).unwrap(), &[]).unwrap();
    loaded.build().unwrap().world
}

/// Solid angle of triangle `abc` seen from the origin (Van Oosterom and
/// Strackee), signed by the triangle's orientation.
fn solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let numerator = a.dot(b.cross(c));
    let denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    2.0 * numerator.atan2(denominator)
}

/// Winding number of the posed surface of `instance` (its image nearest
/// `p`) about `p`: 1 inside a closed outward surface, 0 outside.
fn winding(world: &World, c: usize, instance: &StoneInstance, p: DVec3) -> f64 {
    let (surface, scale) = world.surfaces.of(c).unwrap();
    let q = DQuat::from_array(instance.rotation.map(f64::from));
    let centre = DVec3::from_array(instance.position.map(f64::from));
    assert!((scale - f64::from(instance.scale)).abs() <= 1e-6 * scale);
    // the nearest image of the stone (a member may sit one period away)
    let to_centre = world.config.domain.min_image(centre - p);
    let posed: Vec<DVec3> = surface
        .vertices
        .iter()
        .map(|v| to_centre + q * (*v * scale))
        .collect();
    surface
        .triangles
        .iter()
        .map(|t| {
            solid_angle(
                posed[t[0] as usize],
                posed[t[1] as usize],
                posed[t[2] as usize],
            )
        })
        .sum::<f64>()
        / (4.0 * std::f64::consts::PI)
}

/// Every member centre of every clump lies inside its drawn stone
/// (winding number 1 within 1e-6), and a point well outside does not.
fn assert_stones_hold_their_members(world: &World) {
    let frame = Frame::of_world(world, &FrameOptions::default()).unwrap();
    let stones = &frame.stones;
    assert_eq!(stones.instances.len(), world.clumps.len());
    for (c, instance) in (0..world.clumps.len()).zip(ordered(world, &frame)) {
        for p in world.clumps.members(c) {
            let w = winding(world, c, &instance, world.spheres.position[p]);
            assert!((w - 1.0).abs() < 1e-6, "clump {c} member {p}: winding {w}");
        }
        let far = world.clumps.motion.position[c] + DVec3::Z * 1.0;
        assert!(winding(world, c, &instance, far).abs() < 1e-6);
    }
}

/// The frame's instances in clump order (they come grouped by surface):
/// matched by centre of mass, which no two clumps share.
fn ordered(world: &World, frame: &Frame) -> Vec<StoneInstance> {
    (0..world.clumps.len())
        .map(|c| {
            let at = world.clumps.motion.position[c].as_vec3().to_array();
            *frame
                .stones
                .instances
                .iter()
                .find(|s| s.position == at)
                .unwrap_or_else(|| panic!("no stone at clump {c}'s centre"))
        })
        .collect()
}

#[test]
fn drawn_stones_enclose_their_members_before_and_after_they_tumble() {
    let mut world = example("stones_drop");
    assert_eq!(world.clumps.len(), 4);
    assert_stones_hold_their_members(&world);
    let turned_from = world.clumps.motion.orientation.clone();
    // the scene's whole drop: the stones land on the spheres and tip over
    while world.time() < 0.15 {
        world.run(1000).unwrap();
    }
    let turned = world
        .clumps
        .motion
        .orientation
        .iter()
        .zip(&turned_from)
        .map(|(a, b)| a.angle_between(*b))
        .fold(0.0, f64::max);
    assert!(turned > 0.1, "the stones turned only {turned} rad");
    assert_stones_hold_their_members(&world);
}

#[test]
fn a_template_is_stored_once_and_surfaces_survive_a_checkpoint() {
    let world = example("assorted_stones");
    let s = &world.surfaces;
    // 17 library stones fill the box: more clumps than templates
    assert!(world.clumps.len() > 17, "{} clumps", world.clumps.len());
    assert!(s.shapes.len() <= 17, "{} surfaces stored", s.shapes.len());
    let mut used = vec![false; s.shapes.len()];
    for c in 0..world.clumps.len() {
        used[s.index_of(c).expect("an STL clump has a surface")] = true;
    }
    assert!(used.iter().all(|&u| u), "a stored surface no clump uses");
    // enlargements differ (each stone is sized to its drawn sieve size)
    assert!(s.scale.iter().any(|&k| (k - s.scale[0]).abs() > 1e-3));

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("stones.ckpt");
    let saved = Checkpoint {
        program: "test".into(),
        scene: String::new(),
        world,
        cycle: None,
        stage: None,
    };
    checkpoint::write(&path, &saved).unwrap();
    let read = checkpoint::read(&path).unwrap();
    assert_eq!(read.world.surfaces, saved.world.surfaces);
}

#[test]
fn frames_show_stones_or_members_never_both() {
    let world = example("stones_drop");
    let members: usize = world.clumps.count.iter().map(|&n| n as usize).sum();
    let free = world.spheres.len() - members;
    assert!(free > 0 && members > 4);
    let as_stones = Frame::of_world(&world, &FrameOptions::default()).unwrap();
    assert_eq!(as_stones.spheres.len(), free);
    assert_eq!(as_stones.stones.instances.len(), 4);
    assert_eq!(as_stones.stones.batches.len(), 4, "four different STLs");
    assert!(as_stones.stones.triangles_drawn() >= 4 * 4);
    let as_members = Frame::of_world(
        &world,
        &FrameOptions {
            clumps: ClumpLook::Members,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(as_members.spheres.len(), world.spheres.len());
    assert!(as_members.stones.instances.is_empty());
    // the chains' view shrinks stones as it shrinks spheres
    let shrunk = Frame::of_world(
        &world,
        &FrameOptions {
            particle_scale: 0.3,
            ..Default::default()
        },
    )
    .unwrap();
    for (a, b) in shrunk
        .stones
        .instances
        .iter()
        .zip(&as_stones.stones.instances)
    {
        assert!((a.scale - 0.3 * b.scale).abs() <= 1e-6 * b.scale);
    }
}

/// A 60 × 20 × 20 mm box surface about its centre.
fn box_surface() -> Surface {
    let h = DVec3::new(0.03, 0.01, 0.01);
    let solid = Solid::from_soup(&common::box_soup(-h, h), 1e-12).unwrap();
    Surface {
        vertices: solid.vertices,
        triangles: solid.triangles,
    }
}

#[test]
fn a_stone_across_a_periodic_boundary_is_drawn_in_the_primary_cell() {
    let cfg = WorldConfig {
        domain: Domain::new(DVec3::ZERO, DVec3::new(0.2, 0.2, 0.2))
            .with_periodic([true, false, false]),
        gravity: DVec3::ZERO,
        ..WorldConfig::default()
    };
    let mut b = WorldBuilder::new(cfg);
    let m = b.material(common::basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    let surface = Arc::new(box_surface());
    b.clump(ClumpSpec {
        members: vec![(DVec3::X * -0.02, 0.01), (DVec3::X * 0.02, 0.01)],
        material: m,
        mass: 0.3,
        inertia: DVec3::new(1e-5, 1e-4, 1e-4),
        position: DVec3::new(0.19, 0.1, 0.1),
        orientation: DQuat::IDENTITY,
        // across x = 0.2 within 0.1 s
        velocity: DVec3::X * 0.5,
        angular_velocity: DVec3::ZERO,
        surface: Some(ScaledSurface {
            surface,
            scale: 1.0,
        }),
    });
    let mut world = b.build().unwrap();
    assert_stones_hold_their_members(&world);
    // the engine keeps the centre of mass unwrapped: past x = 0.2
    for _ in 0..200 {
        if world.clumps.motion.position[0].x >= 0.25 {
            break;
        }
        world.run(1000).unwrap();
    }
    assert!(world.clumps.motion.position[0].x >= 0.25);
    let frame = Frame::of_world(&world, &FrameOptions::default()).unwrap();
    let drawn = frame.stones.instances[0].position;
    let wrapped = world.config.domain.wrap(world.clumps.motion.position[0]);
    assert_eq!(drawn, wrapped.as_vec3().to_array());
    assert!((0.0..0.2).contains(&drawn[0]), "drawn at x = {}", drawn[0]);
}
