//! A force-controlled (servo) wall pressing on a granular bed reaches its target
//! force and holds it within 2 %; a rigid-body wall (mass under gravity) comes to
//! rest carrying its weight.

use crate::common::*;
use ballast::dem::{
    Domain, Interaction, Motion, RigidWall, Servo, SphereSpec, TimeStep, Wall, WallShape, World,
    WorldBuilder, WorldConfig,
};
use glam::DVec3;

/// A settled periodic bed of 300 spheres (r = 10 mm) on a floor.
fn bed(top: Wall) -> World {
    let mut b = WorldBuilder::new(WorldConfig {
        domain: Domain::new(DVec3::ZERO, DVec3::new(0.2, 0.2, 0.5))
            .with_periodic([true, true, false]),
        time_step: TimeStep::Auto,
        ..WorldConfig::default()
    });
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.3));
    for k in 0..300u64 {
        let (i, j, l) = (k % 8, (k / 8) % 8, k / 64);
        let wobble = ((k.wrapping_mul(2654435761) % 1000) as f64 / 1000.0 - 0.5) * 0.003;
        b.sphere(SphereSpec::at_rest(
            0.01,
            m,
            DVec3::new(
                0.0125 + i as f64 * 0.025 + wobble,
                0.0125 + j as f64 * 0.025 - wobble,
                0.012 + l as f64 * 0.022,
            ),
        ));
    }
    b.wall(floor());
    b.wall(top);
    b.build().unwrap()
}

fn lid() -> Wall {
    Wall::new(
        WallShape::Plane {
            point: DVec3::new(0.0, 0.0, 0.13),
            normal: -DVec3::Z,
        },
        0,
    )
}

#[test]
fn servo_wall_reaches_and_holds_its_target() {
    let target = 200.0;
    let mut w = bed(lid().with_motion(Motion::Servo(Servo {
        direction: -DVec3::Z,
        target,
        gain: 0.02,
        max_speed: 0.5,
    })));
    let dt = w.dt();
    w.run((0.5 / dt) as u64).unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        w.run((0.0005 / dt) as u64).unwrap();
        let reaction = w.walls[1].force.z;
        worst = worst.max((reaction - target).abs() / target);
    }
    eprintln!("servo: worst deviation {worst:.4} over the last 0.1 s");
    assert!(worst < 0.02, "servo force off target by {worst}");
}

#[test]
fn rigid_body_wall_settles_carrying_its_weight() {
    let mass = 5.0;
    let mut w = bed(lid().with_motion(Motion::RigidBody(RigidWall::translating(
        mass,
        DVec3::ZERO,
        DVec3::Z,
    ))));
    w.run((0.4 / w.dt()) as u64).unwrap();
    let carried = w.walls[1].force.z;
    let weight = mass * 9.81;
    eprintln!(
        "rigid lid: contact force {carried} N vs weight {weight} N, speed {}",
        w.walls[1].velocity.z
    );
    assert!(
        rel(carried, weight) < 0.02,
        "lid carries {carried} N, weighs {weight} N"
    );
    assert!(w.walls[1].velocity.z.abs() < 1e-3);
}
