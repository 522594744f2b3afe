//! Linear contact bonds break at their strength: two bonded spheres pulled
//! (or sheared) apart carry the load up to the tensile (shear) strength and
//! break within one step's load increment k·|v|·Δt of it, for good.

mod common;
use ballast::dem::{BondStrength, EffectSwitches, Interaction, SphereSpec, TimeStep, WorldBuilder};
use common::*;
use glam::DVec3;

const KN: f64 = 1e6;
const KS: f64 = 5e5;
const STRENGTH: f64 = 50.0;

/// Runs two bonded spheres moving apart at `v` (body 1; body 0 at −v) and
/// returns the largest load the bond carried, the step increment bound and
/// whether it broke.
fn pull(v: DVec3, load: impl Fn(DVec3, DVec3) -> f64) -> (f64, f64, bool) {
    let mut b = WorldBuilder::new(ballast::dem::WorldConfig {
        effects: EffectSwitches {
            bonds: true,
            ..EffectSwitches::default()
        },
        ..config(TimeStep::Auto)
    });
    let m = b.material(basalt());
    let mut law = Interaction::linear(KN, KS, 0.5, 1.0);
    law.bond = Some(BondStrength {
        tensile: STRENGTH,
        shear: STRENGTH,
        creation_gap: 1e-4,
    });
    b.interaction(m, m, law);
    let r = 0.01;
    b.sphere(SphereSpec {
        velocity: -v,
        ..SphereSpec::at_rest(r, m, DVec3::new(-r - 1e-9, 0.0, 0.0))
    });
    b.sphere(SphereSpec {
        velocity: v,
        ..SphereSpec::at_rest(r, m, DVec3::new(r + 1e-9, 0.0, 0.0))
    });
    let mut w = b.build().unwrap();
    assert_eq!(w.bonds().count(), 1, "the close pair is bonded at build");
    // a finer step than the automatic one keeps the load increment small
    let fine = w.dt() / 10.0;
    w.set_time_step(TimeStep::Fixed(fine)).unwrap();
    let increment = KN.max(KS) * 2.0 * v.length() * w.dt();
    let mut most: f64 = 0.0;
    for _ in 0..200_000 {
        w.step().unwrap();
        let Some((_, _, force)) = w.bonds().next() else {
            return (most, increment, true);
        };
        let n = (w.bodies.position[1] - w.bodies.position[0]).normalize();
        most = most.max(load(force, n));
    }
    (most, increment, false)
}

#[test]
fn bond_breaks_at_its_tensile_strength() {
    // force on the first body points towards the second under tension
    let (most, increment, broke) = pull(DVec3::new(1.0, 0.0, 0.0), |f, n| f.dot(n));
    eprintln!("largest tension {most} N, strength {STRENGTH} N, step increment {increment} N");
    assert!(broke, "the bond must break");
    assert!(most <= STRENGTH, "carried {most} N above its strength");
    assert!(most >= STRENGTH - increment, "broke early at {most} N");
}

#[test]
fn bond_breaks_at_its_shear_strength() {
    let (most, increment, broke) = pull(DVec3::new(0.0, 1.0, 0.0), |f, n| {
        (f - n * f.dot(n)).length()
    });
    eprintln!("largest shear {most} N, strength {STRENGTH} N, step increment {increment} N");
    assert!(broke, "the bond must break");
    assert!(most <= STRENGTH, "carried {most} N above its strength");
    assert!(most >= STRENGTH - increment, "broke early at {most} N");
}

#[test]
fn weak_pull_leaves_the_bond_intact() {
    let (most, _, broke) = pull(DVec3::new(0.1, 0.0, 0.0), |f, n| f.dot(n));
    assert!(
        !broke,
        "15 N of peak tension must not break a 50 N bond (carried {most} N)"
    );
    assert!(most > 5.0, "the bond carried tension");
}
