//! Elastic Hertz impacts against Hertz theory (Johnson, Contact Mechanics §11.4):
//! δ_max = (15 m* v² / (16 E* √R*))^{2/5}, F_max = 4/3 E* √R* δ_max^{3/2},
//! t_c = 2 · 1.47162 · δ_max / v. Tolerances: 1 % on all three, 0.5 % on the
//! rebound speed, at a time step of t_c / 1000.

use crate::common::*;
use ballast::dem::{Interaction, SphereSpec, TimeStep, WorldBuilder};
use glam::DVec3;

const V: f64 = 1.0;
const R: f64 = 0.02;

fn theory(m_star: f64, r_star: f64, e_star: f64) -> (f64, f64, f64) {
    let delta = (15.0 * m_star * V * V / (16.0 * e_star * r_star.sqrt())).powf(0.4);
    let force = 4.0 / 3.0 * e_star * r_star.sqrt() * delta.powf(1.5);
    let duration = 2.0 * 1.47162 * delta / V;
    (delta, force, duration)
}

/// E* of basalt on basalt (the floor is basalt too).
fn e_star() -> f64 {
    let m = basalt();
    1.0 / (2.0 * (1.0 - m.poisson * m.poisson) / m.youngs_modulus)
}

fn mass() -> f64 {
    2750.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3)
}

#[test]
fn sphere_plane_matches_hertz() {
    let (delta, force, duration) = theory(mass(), R, e_star());
    let dt = duration / 1000.0;
    let mut w = sphere_on_floor(
        Interaction::hertz(0.0, 1.0),
        R,
        DVec3::new(0.0, 0.0, -V),
        DVec3::ZERO,
        TimeStep::Fixed(dt),
    );
    let (d, f, t) = run_impact(&mut w, 10_000, |w| {
        (w.max_overlap(), w.walls[0].force.z.abs())
    });
    assert!(rel(d, delta) < 0.01, "overlap {d} vs {delta}");
    assert!(rel(f, force) < 0.01, "force {f} vs {force}");
    assert!(rel(t, duration) < 0.01, "duration {t} vs {duration}");
    let rebound = w.spheres.velocity[0].z;
    assert!(rel(rebound, V) < 0.005, "rebound {rebound}");
}

#[test]
fn sphere_sphere_matches_hertz() {
    // two equal spheres approaching at ±V/2: relative speed V, m* = m/2, R* = R/2
    let (delta, force, duration) = theory(mass() / 2.0, R / 2.0, e_star());
    let mut b = WorldBuilder::new(config(TimeStep::Fixed(duration / 1000.0)));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.0, 1.0));
    for s in [-1.0, 1.0] {
        b.sphere(SphereSpec {
            velocity: DVec3::new(-s * V / 2.0, 0.0, 0.0),
            ..SphereSpec::at_rest(R, m, DVec3::new(s * R * 1.000001, 0.0, 0.0))
        });
    }
    let mut w = b.build().unwrap();
    let (d, f, t) = run_impact(&mut w, 10_000, |w| {
        let c: Vec<_> = w.pair_contacts().collect();
        c.first().map_or((0.0, 0.0), |c| (c.3, c.2.length()))
    });
    assert!(rel(d, delta) < 0.01, "overlap {d} vs {delta}");
    assert!(rel(f, force) < 0.01, "force {f} vs {force}");
    assert!(rel(t, duration) < 0.01, "duration {t} vs {duration}");
    let separation_speed = w.spheres.velocity[1].x - w.spheres.velocity[0].x;
    assert!(
        rel(separation_speed, V) < 0.005,
        "rebound {separation_speed}"
    );
}
