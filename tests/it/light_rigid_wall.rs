//! A rigid-body wall too light for the contacts holding it: a lid pressed
//! onto a layer of spheres oscillates at ω = √(K/M) on their summed contact
//! stiffness K, and central differences are stable only while ω dt < 2. The
//! bodies' critical step cannot see this (it depends on how many contacts the
//! wall gathers), so the step is refused with the wall, its stiffness and the
//! step it needs, before anything is not finite; at a step below that limit the
//! same lid settles where Hertz theory puts it.

use crate::common::*;
use ballast::dem::{
    DemError, Interaction, Motion, RigidWall, SphereSpec, TimeStep, Wall, WallShape, World,
    WorldBuilder,
};
use glam::DVec3;

const RADIUS: f64 = 0.02;
/// Spheres per side of the layer (spaced so that they do not touch).
const SIDE: usize = 5;
/// Force pressing the lid down, N.
const LOAD: f64 = 1000.0;

/// A 5 × 5 layer of spheres on a floor under a lid of `mass` kg free to move
/// along z and pressed down by [`LOAD`].
fn pressed_layer(mass: f64, dt: TimeStep) -> World {
    let mut b = WorldBuilder::new(config(dt));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.0, 0.1));
    for i in 0..SIDE * SIDE {
        let at = DVec3::new((i % SIDE) as f64, (i / SIDE) as f64, 0.0) * 2.5 * RADIUS;
        b.sphere(SphereSpec::at_rest(RADIUS, m, at + DVec3::Z * RADIUS));
    }
    b.wall(floor());
    let lid = Wall::new(
        WallShape::Plane {
            point: DVec3::Z * 2.0 * RADIUS,
            normal: -DVec3::Z,
        },
        m,
    )
    .with_motion(Motion::RigidBody(RigidWall::translating(
        mass,
        -DVec3::Z * LOAD,
        DVec3::Z,
    )));
    b.wall(lid);
    b.build().expect("valid world")
}

/// Hertz sphere–plane overlap under force `f`: f = 4/3 E* √R δ^(3/2), with
/// E* = E / (2 (1 − ν²)) for two basalt bodies.
fn hertz_overlap(f: f64) -> f64 {
    let m = basalt();
    let e_star = m.youngs_modulus / (2.0 * (1.0 - m.poisson * m.poisson));
    (0.75 * f / (e_star * RADIUS.sqrt())).powf(2.0 / 3.0)
}

/// Summed tangent stiffness of the lid's contacts at rest, 2 E* √(R δ) each.
fn resting_stiffness() -> f64 {
    let m = basalt();
    let e_star = m.youngs_modulus / (2.0 * (1.0 - m.poisson * m.poisson));
    let per_contact = 2.0 * e_star * (RADIUS * hertz_overlap(LOAD / 25.0)).sqrt();
    (SIDE * SIDE) as f64 * per_contact
}

/// A 1 g lid under 1 kN: its contacts reach about 3.7e8 N/m, so it needs a
/// step near 3e-6 s while the spheres' own automatic step is about 5e-6 s.
/// The run stops with the lid's error, at the last good state, all finite.
#[test]
fn a_lid_too_light_for_its_contacts_is_refused_before_it_blows_up() {
    let mut w = pressed_layer(0.001, TimeStep::Auto);
    let auto = w.dt();
    let err = w.run(20_000).expect_err("the light lid is refused");
    let DemError::WallTooLight {
        wall,
        mass,
        stiffness,
        dt,
        limit,
        last_good,
        ..
    } = err.clone()
    else {
        panic!("not the lid's error: {err}");
    };
    assert_eq!((wall, mass, dt), (1, 0.001, auto));
    assert!(limit < dt && stiffness > 0.0, "{err}");
    assert_eq!(w.steps(), last_good);
    assert!(w.spheres.position.iter().all(|p| p.is_finite()));
    assert!(w.walls[1].pose.offset.is_finite());
    let text = err.to_string();
    for part in [
        "rigid-body wall 1",
        "0.001 kg",
        "more mass",
        "simulation.dt",
    ] {
        assert!(text.contains(part), "{part:?} not in: {text}");
    }
    println!("{text}");
}

/// The same light lid at a tenth of the step its resting contacts need
/// (its landing stiffens them to over twice that) runs without refusal.
#[test]
fn the_light_lid_runs_at_a_step_well_below_its_limit() {
    let limit = 2.0 * (0.001 / resting_stiffness()).sqrt();
    let mut w = pressed_layer(0.001, TimeStep::Fixed(0.1 * limit));
    w.run(50_000).expect("stable below the limit");
    assert!(w.walls[1].pose.offset.is_finite());
}

/// A 50 kg lid is far from its limit: it runs at the spheres' own automatic
/// step.
#[test]
fn a_heavy_lid_runs_at_the_automatic_step() {
    let mut w = pressed_layer(50.0, TimeStep::Auto);
    w.run(20_000).expect("a heavy lid is stable");
}

/// At that step the 50 kg lid comes to rest where Hertz theory puts it, two
/// overlaps down (the lid and floor contacts of each sphere, each carrying
/// LOAD / 25), within 1e-6. This is what a dashpot that predicts its
/// end-of-step rate from its own force alone misses: at rest it still holds
/// back F β ω dt / (1 + β ω dt) of the force, and the lid sank 1.8 % too deep
/// at this step with e = 0.1.
#[test]
fn a_heavy_lid_settles_where_hertz_says() {
    let mut w = pressed_layer(50.0, TimeStep::Auto);
    w.run(40_000).expect("a heavy lid is stable");
    let sink = -w.walls[1].pose.offset.z;
    let expected = 2.0 * hertz_overlap(LOAD / 25.0);
    println!("lid sank {sink:e} m, Hertz says {expected:e} m");
    assert!(
        (sink / expected - 1.0).abs() < 1e-6,
        "lid sank {sink:e} m, Hertz says {expected:e} m"
    );
}
