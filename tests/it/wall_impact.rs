//! The time step a fast wall sets: the stable step where an impact at the
//! wall's top speed is stiffest (2/ω at Hertz's peak overlap), times the
//! safety factor, so that the impact lasts ten steps or more at the default
//! safety. A world whose wall is fast enough takes that step; at it, an
//! elastic impact of a sphere, and of a clump struck through its centre,
//! keeps Hertz theory (Johnson §11.4: rebound at twice the wall's speed,
//! δ_max = (15 m v² / (16 E* √R))^{2/5}) within 0.2 % on the rebound and
//! 0.5 % on the peak overlap, as a run at a tenth of that step does: the
//! bound keeps the physics it is there for.

use crate::common::*;
use ballast::dem::clump::ClumpSpec;
use ballast::dem::wall::Motion;
use ballast::dem::world::timestep::{hertz_peak_overlap, impact_critical_step};
use ballast::dem::{Interaction, Material, SphereSpec, TimeStep, Wall, WallShape, WorldBuilder};
use glam::{DQuat, DVec3};

/// The wall's speed, m/s, a tine's top speed or so.
const V: f64 = 5.0;

/// Basalt softened a hundredfold, as a fidelity study's softest level.
fn soft_basalt() -> Material {
    let mut m = basalt();
    m.youngs_modulus *= 0.01;
    m
}

/// E* of the soft basalt on itself.
fn e_star() -> f64 {
    let m = soft_basalt();
    1.0 / (2.0 * (1.0 - m.poisson * m.poisson) / m.youngs_modulus)
}

/// Hertz's peak overlap of a body of mass `m` and radius `r` struck at `V`.
fn peak_overlap(m: f64, r: f64) -> f64 {
    (15.0 * m * V * V / (16.0 * e_star() * r.sqrt())).powf(0.4)
}

/// The step the wall's bound gives an impact at `speed` of a body of mass
/// `m` and radius `r` at the default safety.
fn wall_step(m: f64, r: f64, speed: f64) -> f64 {
    0.2 * impact_critical_step(hertz_peak_overlap(m, r, e_star(), speed), speed)
}

/// A plane of soft basalt through the origin with normal `normal`, moving
/// along it at `speed`.
fn moving_plane(normal: DVec3, speed: f64) -> Wall {
    Wall::new(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal,
        },
        0,
    )
    .with_motion(Motion::Velocity {
        linear: normal * speed,
        angular: DVec3::ZERO,
    })
}

/// A body at rest just clear of the moving plane, struck through its
/// centre by a wall at `speed`: a sphere of radius `r`, or the rod of three
/// such spheres along x (0.2 kg) struck at one end; `dt` the step,
/// automatic when `None`.
fn struck(clump: bool, r: f64, speed: f64, dt: Option<f64>) -> ballast::dem::World {
    let mut cfg = config(dt.map_or(TimeStep::Auto, TimeStep::Fixed));
    cfg.domain = ballast::dem::Domain::new(DVec3::splat(-0.5), DVec3::splat(0.5));
    let mut b = WorldBuilder::new(cfg);
    let m = b.material(soft_basalt());
    b.interaction(m, m, Interaction::hertz(0.0, 1.0));
    if clump {
        let at = DVec3::new(0.03 + r * 1.000001, 0.0, 0.0);
        b.clump(ClumpSpec {
            members: [-0.03, 0.0, 0.03]
                .map(|x| (DVec3::new(x, 0.0, 0.0), r))
                .to_vec(),
            material: m,
            mass: 0.2,
            inertia: DVec3::new(4e-5, 1.2e-4, 1.3e-4),
            position: at,
            orientation: DQuat::IDENTITY,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            surface: None,
        });
    } else {
        b.sphere(SphereSpec {
            radius: r,
            material: m,
            position: DVec3::new(r * 1.000001, 0.0, 0.0),
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
        });
    }
    b.wall(moving_plane(DVec3::X, speed));
    b.build().expect("valid world")
}

/// Peak overlap and the struck body's speed once it has left a wall at
/// `V`, at step `dt`.
fn impact(clump: bool, r: f64, dt: f64) -> (f64, f64) {
    let mut w = struck(clump, r, V, Some(dt));
    let (overlap, _, _) = run_impact(&mut w, 2_000_000, |w| (w.max_overlap(), 0.0));
    let speed = match clump {
        true => w.clumps.motion.velocity[0].x,
        false => w.spheres.velocity[0].x,
    };
    (overlap, speed)
}

fn check(clump: bool, r: f64, mass: f64) {
    // fast enough that the wall, not the Rayleigh time, sets the step: at a
    // tine's speed the Rayleigh time does, even at this soft modulus
    let fast = 400.0;
    let w = struck(clump, r, fast, None);
    assert!(
        w.critical().limit.contains("fastest wall"),
        "the wall sets the step: {}",
        w.critical().limit
    );
    // a member's impact moves less than its clump (the lever about each axis)
    let chosen = rel(w.dt(), wall_step(mass, r, fast));
    match clump {
        true => assert!(w.dt() < wall_step(mass, r, fast), "{chosen}"),
        false => assert!(chosen < 1e-12, "{chosen}"),
    }
    let dt = wall_step(mass, r, V);
    let (overlap, speed) = impact(clump, r, dt);
    let delta = peak_overlap(mass, r);
    assert!(
        rel(overlap, delta) < 5e-3,
        "overlap {overlap} vs Hertz {delta}"
    );
    assert!(rel(speed, 2.0 * V) < 2e-3, "rebound {speed} vs {}", 2.0 * V);
    let (fine_overlap, fine_speed) = impact(clump, r, dt / 10.0);
    assert!(
        rel(fine_overlap, delta) < 5e-3 && rel(fine_speed, 2.0 * V) < 2e-3,
        "at a tenth of the wall's step {fine_overlap} m, {fine_speed} m/s"
    );
    // the impact lasts ten steps or more (2.94 δ_max / V, Hertz)
    let steps = 2.94 * delta / V / dt;
    assert!(steps >= 10.0, "the impact takes {steps} steps");
}

#[test]
fn a_sphere_struck_by_a_fast_wall_at_the_step_it_sets_keeps_hertz() {
    let r = 0.005;
    check(
        false,
        r,
        2750.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3),
    );
}

#[test]
fn a_clump_struck_through_its_centre_at_the_step_the_wall_sets_keeps_hertz() {
    check(true, 0.005, 0.2);
}
