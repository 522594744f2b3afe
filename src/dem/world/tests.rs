//! The world's own tests: the near list, the frictionless kernel at zero
//! friction, and the finiteness search.

use glam::DVec3;

use super::guards::{first_non_finite, non_finite_unless};
use super::*;
use crate::dem::domain::Domain;
use crate::dem::grid::Periodicity;
use crate::dem::integrate::sum_is_finite;
use crate::dem::material::Interaction;
use crate::dem::spheres::SphereSpec;
use crate::dem::wall::WallShape;

/// A builder of `config` with basalt, its Hertz contacts of friction
/// `friction` and restitution 0.5.
fn basalt(config: WorldConfig, friction: f64) -> (WorldBuilder, usize) {
    let mut b = WorldBuilder::new(config);
    let m = b.material(Material {
        name: "basalt".into(),
        density: 2750.0,
        youngs_modulus: 50e9,
        poisson: 0.2,
    });
    b.interaction(m, m, Interaction::hertz(friction, 0.5));
    (b, m)
}

#[test]
fn the_near_list_holds_every_touching_pair_and_is_filtered_between_builds() {
    // a periodic gas of 216 spheres of 10 mm, 4 mm apart, at up to
    // 2 m/s: they collide all the time, and move a near half skin
    // (0.625 mm) every 60 steps or so
    let (mut b, m) = basalt(
        WorldConfig {
            gravity: DVec3::ZERO,
            domain: Domain::new(DVec3::ZERO, DVec3::splat(0.144)).with_periodic([true; 3]),
            ..WorldConfig::default()
        },
        0.6,
    );
    let mut k = 0u64;
    for i in 0..6 {
        for j in 0..6 {
            for l in 0..6 {
                k += 1;
                let u = |s: u64| ((k * s) % 1000) as f64 / 500.0 - 1.0;
                b.sphere(SphereSpec {
                    velocity: DVec3::new(u(7919), u(104729), u(1299709)) * 1.15,
                    ..SphereSpec::at_rest(
                        0.01,
                        m,
                        DVec3::new(i as f64, j as f64, l as f64) * 0.024 + 0.012,
                    )
                });
            }
        }
    }
    let mut w = b.build().expect("a valid world");
    assert_eq!(w.near_skin(), Some(0.00125));
    let (mut filters, mut shorter, mut touches) = (0, 0, 0);
    let period = Periodicity::of(&w.config.domain);
    for _ in 0..3000 {
        w.step().expect("a stable step");
        let (x, store) = (&w.spheres.position, &w.neighbours.store);
        filters += usize::from(w.neighbours.position_at_filter() == &x[..]);
        shorter += usize::from(store.pairs.len() < w.neighbours.verlet.pairs().count());
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                if period.min_image(x[j] - x[i]).length() >= 0.02 {
                    continue;
                }
                touches += 1;
                let listed = store.pairs.binary_search(&[i as u32, j as u32]);
                assert!(
                    listed.is_ok_and(|p| store.state.touching[p]),
                    "step {}: pair ({i}, {j}) touches unlisted",
                    w.steps()
                );
            }
        }
    }
    let rebuilds = w.timers.rebuilds as usize;
    eprintln!("{touches} touches, {rebuilds} builds, {filters} filterings, {shorter} steps with a shorter list");
    assert!(touches > 3000, "the gas collides: {touches} touches");
    assert!(rebuilds >= 3, "{rebuilds} builds");
    assert!(
        filters > 3 * rebuilds,
        "{filters} filterings, {rebuilds} builds"
    );
    assert_eq!(
        shorter, 3000,
        "the near list is shorter than the Verlet list"
    );
}

/// Four columns of two spheres of 10 mm on a floor, each sphere
/// spinning its own way, their surfaces at up to 0.2 m/s: after a few
/// hundred steps both the pairs' and the floor's tangential springs are
/// stretched.
fn spinning_columns(friction: f64) -> World {
    let (mut b, m) = basalt(
        WorldConfig {
            domain: Domain::new(DVec3::splat(-0.1), DVec3::splat(0.1)),
            ..WorldConfig::default()
        },
        friction,
    );
    for k in 0..8 {
        let (column, level) = ((k / 2) as f64, (k % 2) as f64);
        b.sphere(SphereSpec {
            angular_velocity: DVec3::new(10.0 - 3.0 * k as f64, 5.0 * k as f64 - 15.0, k as f64),
            ..SphereSpec::at_rest(
                0.01,
                m,
                DVec3::new(
                    column * 0.03,
                    0.0,
                    0.01 + level * 0.02 - (1.0 + level) * 1e-7,
                ),
            )
        });
    }
    b.wall(Wall::new(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        m,
    ));
    b.build().expect("a valid world")
}

fn floor_springs_stretched(w: &World) -> bool {
    w.wall_store
        .history
        .iter()
        .any(|h| h.shear.iter().any(|s| *s != DVec3::ZERO))
}

#[test]
fn at_zero_friction_the_frictionless_kernel_runs_as_the_frictional_one_capped_at_zero() {
    let mut w = spinning_columns(0.5);
    for _ in 0..300 {
        w.step().expect("a stable step");
    }
    assert!(w.active.friction);
    assert!(w
        .neighbours
        .store
        .state
        .shear
        .iter()
        .any(|s| *s != DVec3::ZERO));
    assert!(floor_springs_stretched(&w));
    // the frictional kernel with μ = 0, as set_friction left it before
    // it resolved the effects
    let mut capped = w.clone();
    capped.table.update(0, 0, |p| p.friction = 0.0);
    w.set_friction(0, 0, 0.0).expect("a valid friction");
    assert!(!w.active.friction, "the frictionless kernel runs");
    assert!(
        w.neighbours.store.state.shear.is_empty(),
        "no pair springs kept"
    );
    assert!(!floor_springs_stretched(&w), "the floor's springs let go");
    let same = |a: &World, b: &World| {
        a.spheres.position == b.spheres.position
            && a.spheres.velocity == b.spheres.velocity
            && a.spheres.angular_velocity == b.spheres.angular_velocity
    };
    for _ in 0..300 {
        w.step().expect("a stable step");
        capped.step().expect("a stable step");
        assert!(same(&w, &capped), "step {}", w.steps());
    }
    // friction back: the springs start from zero length in both, the
    // capped ones because a zero cap left them there
    w.set_friction(0, 0, 0.5).expect("a valid friction");
    capped.set_friction(0, 0, 0.5).expect("a valid friction");
    assert!(w.active.friction);
    for _ in 0..300 {
        w.step().expect("a stable step");
        capped.step().expect("a stable step");
        assert!(same(&w, &capped), "step {}", w.steps());
    }
    assert!(
        floor_springs_stretched(&w),
        "the floor's springs hold again"
    );
}

#[test]
fn a_saved_frictional_kernel_at_zero_friction_resolves_frictionless_when_read() {
    let mut w = spinning_columns(0.5);
    for _ in 0..300 {
        w.step().expect("a stable step");
    }
    w.table.update(0, 0, |p| p.friction = 0.0);
    // a checkpoint holds the world's serde encoding, and resolves the
    // effects of the world it reads
    let bytes = postcard::to_allocvec(&w).expect("an encodable world");
    let mut read: World = postcard::from_bytes(&bytes).expect("a decodable world");
    read.resolve_effects();
    assert!(!read.active.friction);
    assert!(read.neighbours.store.state.shear.is_empty());
    assert!(!floor_springs_stretched(&read));
}

#[test]
fn a_chunk_sum_flags_every_non_finite_value_and_the_search_clears_an_overflow() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let v = [DVec3::X, DVec3::new(0.0, bad, 0.0), -DVec3::X];
        assert!(!sum_is_finite(&v));
        assert_eq!(non_finite_unless(sum_is_finite(&v), &[&v]), Some(1));
    }
    // finite values whose sum overflows: flagged, then cleared by the search
    let big = [DVec3::splat(f64::MAX); 2];
    assert!(!sum_is_finite(&big));
    assert_eq!(non_finite_unless(sum_is_finite(&big), &[&big]), None);
    assert!(sum_is_finite(&[DVec3::X, -DVec3::X]));
    // at every place of a run longer than the eight partial sums, and
    // infinities of both signs in different partial sums
    for at in 0..40 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut v = vec![DVec3::new(1.0, -2.0, 3.0); 37];
            v[at % 37][at % 3] = bad;
            assert!(!sum_is_finite(&v), "{bad} at {at}");
        }
        let mut v = vec![DVec3::ONE; 37];
        v[at % 37].x = f64::INFINITY;
        v[(at + 5) % 37].y = f64::NEG_INFINITY;
        assert!(!sum_is_finite(&v), "opposite infinities at {at}");
    }
}

#[test]
fn the_first_non_finite_body_is_found_across_arrays_and_chunks() {
    let n = 10_000;
    let mut a = vec![DVec3::ONE; n];
    let mut b = vec![DVec3::ONE; n];
    assert_eq!(first_non_finite(&[&a, &b]), None);
    a[7000].y = f64::INFINITY;
    b[5000].z = f64::NAN;
    assert_eq!(first_non_finite(&[&a, &b]), Some(5000));
    assert_eq!(first_non_finite(&[&a]), Some(7000));
    // finite values whose chunk sum overflows only move the search on
    let mut c = vec![DVec3::splat(1e308); n];
    assert_eq!(first_non_finite(&[&c]), None);
    c[9000].x = f64::NEG_INFINITY;
    assert_eq!(first_non_finite(&[&c, &b[..0]]), Some(9000));
}
