//! Energy conservation: 512 spheres packed in a closed box of six planes, each
//! pressed 0.1 % of its diameter into its neighbours so every contact lasts,
//! shaken by random velocities, gravity on, no damping, no friction: total
//! energy (kinetic + gravitational + elastic) drifts less than 0.5 % over 10⁵
//! steps at the automatic time step.
//! Heavy: run in release (`cargo test --release`).

use crate::common::*;
use ballast::dem::{
    Domain, EffectSwitches, Interaction, SphereSpec, TimeStep, Wall, WallShape, WorldBuilder,
    WorldConfig,
};
use glam::DVec3;

#[test]
fn closed_box_conserves_energy() {
    let r = 0.01;
    let spacing = 2.0 * r * (1.0 - 1e-3);
    let side = 8.0 * spacing;
    let mut b = WorldBuilder::new(WorldConfig {
        domain: Domain::new(DVec3::ZERO, DVec3::splat(side)),
        time_step: TimeStep::Auto,
        effects: EffectSwitches {
            friction: false,
            viscous_damping: false,
            ..EffectSwitches::default()
        },
        ..WorldConfig::default()
    });
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.0, 1.0));
    let mut k = 0u64;
    for i in 0..8 {
        for j in 0..8 {
            for l in 0..8 {
                k += 1;
                let jitter =
                    |s: u64| ((s.wrapping_mul(2654435761) % 1000) as f64 / 1000.0 - 0.5) * 0.2;
                b.sphere(SphereSpec {
                    velocity: DVec3::new(jitter(k), jitter(k + 7), jitter(k + 13)),
                    ..SphereSpec::at_rest(
                        r,
                        m,
                        DVec3::new(i as f64 + 0.5, j as f64 + 0.5, l as f64 + 0.5) * spacing,
                    )
                });
            }
        }
    }
    for axis in 0..3 {
        for (point, sign) in [(0.0, 1.0), (side, -1.0)] {
            let mut p = DVec3::ZERO;
            p[axis] = point;
            let mut n = DVec3::ZERO;
            n[axis] = sign;
            b.wall(Wall::new(
                WallShape::Plane {
                    point: p,
                    normal: n,
                },
                m,
            ));
        }
    }
    let mut w = b.build().unwrap();
    let e0 = w.energy().total();
    let mut worst: f64 = 0.0;
    let mut contacts = 0;
    for _ in 0..1000 {
        w.run(100).unwrap();
        worst = worst.max(((w.energy().total() - e0) / e0).abs());
        contacts += w.contact_count();
    }
    let mean_contacts = contacts as f64 / 1000.0;
    eprintln!(
        "dt {:e} s, worst energy drift {:.3e} over 1e5 steps, {mean_contacts} contacts on average",
        w.dt(),
        worst
    );
    assert!(
        mean_contacts > 1000.0,
        "the packing must stay in contact, got {mean_contacts} contacts on average"
    );
    assert!(worst < 0.005, "energy drift {worst}");
}
