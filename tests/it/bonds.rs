//! Linear contact bonds break at their strength: two bonded spheres pulled
//! (or sheared) apart carry the load up to the tensile (shear) strength and
//! break within one step's load increment k·|v|·Δt of it, for good; so does
//! a sphere bonded to a plane or to a mesh wall.

use crate::common::*;
use ballast::dem::{
    BondStrength, EffectSwitches, Interaction, SphereSpec, TimeStep, TriMesh, Wall, WallShape,
    World, WorldBuilder,
};
use glam::DVec3;

const KN: f64 = 1e6;
const KS: f64 = 5e5;
const STRENGTH: f64 = 50.0;

/// A world with bonds on, one basalt material whose interaction (with
/// itself and with walls of it) is linear and bonded, both strengths
/// `strength` N.
fn bonded_world(strength: f64) -> (WorldBuilder, usize) {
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
        tensile: strength,
        shear: strength,
        creation_gap: 1e-4,
    });
    b.interaction(m, m, law);
    (b, m)
}

/// Steps `w` at a tenth of its automatic step until `bond` (the force on the
/// body) is gone or 200 000 steps; returns the largest `load` it carried, the
/// step increment bound k·`speed`·Δt and whether it broke.
fn until_broken(
    mut w: World,
    speed: f64,
    bond: impl Fn(&World) -> Option<DVec3>,
    load: impl Fn(&World, DVec3) -> f64,
) -> (f64, f64, bool) {
    // a finer step than the automatic one keeps the load increment small
    let fine = w.dt() / 10.0;
    w.set_time_step(TimeStep::Fixed(fine)).unwrap();
    let increment = KN.max(KS) * speed * w.dt();
    let mut most: f64 = 0.0;
    for _ in 0..200_000 {
        w.step().unwrap();
        let Some(force) = bond(&w) else {
            return (most, increment, true);
        };
        most = most.max(load(&w, force));
    }
    (most, increment, false)
}

/// Runs two bonded spheres moving apart at `v` (body 1; body 0 at −v) and
/// returns the largest load the bond carried, the step increment bound and
/// whether it broke.
fn pull(v: DVec3, load: impl Fn(DVec3, DVec3) -> f64) -> (f64, f64, bool) {
    let (mut b, m) = bonded_world(STRENGTH);
    let r = 0.01;
    b.sphere(SphereSpec {
        velocity: -v,
        ..SphereSpec::at_rest(r, m, DVec3::new(-r - 1e-9, 0.0, 0.0))
    });
    b.sphere(SphereSpec {
        velocity: v,
        ..SphereSpec::at_rest(r, m, DVec3::new(r + 1e-9, 0.0, 0.0))
    });
    let w = b.build().unwrap();
    assert_eq!(w.bonds().count(), 1, "the close pair is bonded at build");
    until_broken(
        w,
        2.0 * v.length(),
        |w| w.bonds().next().map(|(_, _, f)| f),
        |w, f| {
            load(
                f,
                (w.spheres.position[1] - w.spheres.position[0]).normalize(),
            )
        },
    )
}

/// Runs a sphere bonded to `wall` (the floor z = 0 seen from above) leaving
/// it at `v`; returns as [`pull`], the load from the force on the body and
/// the floor's upward normal.
fn pull_from_wall(wall: Wall, v: DVec3, load: impl Fn(DVec3, DVec3) -> f64) -> (f64, f64, bool) {
    let (mut b, m) = bonded_world(STRENGTH);
    let r = 0.01;
    b.sphere(SphereSpec {
        velocity: v,
        ..SphereSpec::at_rest(r, m, DVec3::new(0.013, -0.004, r + 1e-9))
    });
    b.wall(wall);
    let w = b.build().unwrap();
    assert_eq!(
        w.wall_bonds().count(),
        1,
        "the sphere is bonded to the wall at build"
    );
    until_broken(
        w,
        v.length(),
        |w| w.wall_bonds().next().map(|(_, _, f)| f),
        |_, f| load(f, DVec3::Z),
    )
}

/// The floor as a closed box mesh [-0.2, 0.2]² × [-0.1, 0].
fn mesh_floor() -> Wall {
    let soup = box_soup(DVec3::new(-0.2, -0.2, -0.1), DVec3::new(0.2, 0.2, 0.0));
    Wall::new(
        WallShape::Mesh(TriMesh::from_soup(&soup, 1e-12).unwrap()),
        0,
    )
}

/// A sphere bonded to a plane and to a mesh floor, pulled off (tension: the
/// force on it points into the floor) or sheared along it, breaks as a
/// bonded pair does: at the strength, within one step's increment.
#[test]
fn sphere_wall_bond_breaks_at_its_strengths() {
    let tension = |f: DVec3, n: DVec3| -f.dot(n);
    let shear = |f: DVec3, n: DVec3| (f - n * f.dot(n)).length();
    for (name, wall) in [("plane", floor()), ("mesh", mesh_floor())] {
        for (how, v, load) in [
            (
                "tension",
                DVec3::Z,
                &tension as &dyn Fn(DVec3, DVec3) -> f64,
            ),
            // faster: a sheared sphere also spins up, taking energy from the bond
            ("shear", DVec3::X * 2.0, &shear),
        ] {
            let (most, increment, broke) = pull_from_wall(wall.clone(), v, load);
            eprintln!(
                "{name} {how}: largest {most} N, strength {STRENGTH} N, increment {increment} N"
            );
            assert!(broke, "{name} {how}: the bond must break");
            assert!(
                most <= STRENGTH,
                "{name} {how}: carried {most} N above its strength"
            );
            assert!(
                most >= STRENGTH - increment,
                "{name} {how}: broke early at {most} N"
            );
        }
    }
}

/// A slow pull carries tension without breaking the bond to a wall.
#[test]
fn weak_pull_leaves_a_wall_bond_intact() {
    let (most, _, broke) = pull_from_wall(floor(), DVec3::Z * 0.1, |f, n| -f.dot(n));
    assert!(
        !broke,
        "a slow pull must not break a 50 N bond (carried {most} N)"
    );
    assert!(most > 5.0, "the bond carried tension: {most} N");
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

/// A bond too strong to break holds a sphere thrown off the floor at
/// 100 m/s even when it stretches past the neighbour skin (the list
/// rebuilds and keeps it): the sphere turns back within the spring's reach
/// v √(m/k) (10 % margin for the discrete steps) and is still bonded.
#[test]
fn unbreakable_wall_bond_survives_stretching_past_the_skin() {
    let (mut b, m) = bonded_world(1e12);
    let (r, speed) = (0.01, 100.0);
    b.sphere(SphereSpec {
        velocity: DVec3::Z * speed,
        ..SphereSpec::at_rest(r, m, DVec3::new(0.0, 0.0, r))
    });
    b.wall(floor());
    let mut w = b.build().unwrap();
    let reach = speed * (w.spheres.mass[0] / KN).sqrt();
    let skin = ballast::dem::WorldConfig::default().skin;
    assert!(
        reach > 2.0 * skin,
        "the test stretches past the skin ({reach} vs {skin})"
    );
    let mut highest: f64 = 0.0;
    for _ in 0..2_000 {
        w.step().unwrap();
        highest = highest.max(w.spheres.position[0].z - r);
    }
    eprintln!("highest stretch {highest} m, spring reach {reach} m, skin {skin} m");
    assert_eq!(w.wall_bonds().count(), 1, "still bonded");
    assert!(highest > skin, "stretched past the skin");
    assert!(highest < 1.1 * reach, "held: {highest} m against {reach} m");
}

/// Withdrawing a wall ends the bonds to it, even one too strong to break
/// and stretched past the skin (which a rebuild would otherwise keep): the
/// sphere thrown off the floor then flies on at the speed it had after the
/// step that withdrew it (within 1e-9; the world has no gravity).
#[test]
fn withdrawing_a_wall_ends_its_bonds() {
    let (mut b, m) = bonded_world(1e12);
    let r = 0.01;
    b.sphere(SphereSpec {
        velocity: DVec3::Z * 100.0,
        ..SphereSpec::at_rest(r, m, DVec3::new(0.0, 0.0, r))
    });
    b.wall(floor());
    let mut w = b.build().unwrap();
    let skin = ballast::dem::WorldConfig::default().skin;
    while w.spheres.position[0].z - r < skin {
        w.step().unwrap();
    }
    assert_eq!(w.wall_bonds().count(), 1, "bonded past the skin");
    w.withdraw_wall(0);
    w.step().unwrap();
    assert_eq!(w.wall_bonds().count(), 0, "the bond ended with its wall");
    let v = w.spheres.velocity[0].z;
    for _ in 0..1_000 {
        w.step().unwrap();
    }
    let now = w.spheres.velocity[0].z;
    assert!((now - v).abs() < 1e-9 * v.abs(), "{now} vs {v}");
}
