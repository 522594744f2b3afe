//! Rolling resistance: a sphere rolling without slip on a plane under a fully
//! mobilised rolling torque μ_r R* F_n decelerates at a = 5/7 μ_r g
//! (m a = F, I a / R = −F R − μ_r R m g). Tolerance 1 % on the deceleration.

use crate::common::*;
use ballast::dem::{
    Domain, EffectSwitches, Interaction, SphereSpec, TimeStep, WorldBuilder, WorldConfig,
};
use glam::DVec3;

#[test]
fn rolling_sphere_decelerates_at_five_sevenths_mu_r_g() {
    let (r, mu_r, g, v0): (f64, f64, f64, f64) = (0.02, 0.1, 9.81, 1.0);
    let mut b = WorldBuilder::new(WorldConfig {
        gravity: DVec3::new(0.0, 0.0, -g),
        domain: Domain::new(DVec3::splat(-1.0), DVec3::splat(1.0)),
        time_step: TimeStep::Auto,
        effects: EffectSwitches {
            rolling_resistance: true,
            ..EffectSwitches::default()
        },
        ..WorldConfig::default()
    });
    let m = b.material(basalt());
    let mut law = Interaction::hertz(0.5, 0.3);
    law.rolling_friction = mu_r;
    b.interaction(m, m, law);
    // resting at the static Hertz overlap, rolling along +x
    let mat = basalt();
    let mass = mat.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let e_star = mat.youngs_modulus / (2.0 * (1.0 - mat.poisson.powi(2)));
    let overlap = (mass * g / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    b.sphere(SphereSpec {
        radius: r,
        material: m,
        position: DVec3::new(0.0, 0.0, r - overlap),
        velocity: DVec3::new(v0, 0.0, 0.0),
        angular_velocity: DVec3::new(0.0, v0 / r, 0.0),
    });
    b.wall(floor());
    let mut w = b.build().unwrap();
    w.run((0.02 / w.dt()) as u64).unwrap();
    let (t0, v_start) = (w.time(), w.spheres.velocity[0].x);
    w.run((0.2 / w.dt()) as u64).unwrap();
    let decel = (v_start - w.spheres.velocity[0].x) / (w.time() - t0);
    let expect = 5.0 / 7.0 * mu_r * g;
    eprintln!("deceleration {decel} m/s² (expect {expect})");
    assert!(
        rel(decel, expect) < 0.01,
        "deceleration {decel} vs {expect}"
    );
    // still rolling without slip
    let slip = w.spheres.velocity[0].x - w.spheres.angular_velocity[0].y * r;
    assert!(slip.abs() < 1e-3, "slip {slip}");
}
