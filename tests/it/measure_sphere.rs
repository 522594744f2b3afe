//! Measurement spheres against closed forms: the solid fraction of spheres
//! wholly inside and cut in half, and the stress of one sphere pressed into a
//! floor (σ_zz = F·l / V with the Hertz force). Tolerance 1e-12 relative.
//! On simple cubic and FCC lattices: the lattice's solid fraction within
//! 0.5 % and its coordination number (6, 12) exactly.

use std::f64::consts::PI;

use crate::common::{basalt, config, floor};
use ballast::dem::{Interaction, SphereSpec, TimeStep, WorldBuilder};
use ballast::measure::MeasureSphere;
use glam::DVec3;

#[test]
fn solid_fraction_of_whole_and_halved_spheres() {
    let mut b = WorldBuilder::new(config(TimeStep::Fixed(1e-7)));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    let r: f64 = 0.01;
    b.sphere(SphereSpec::at_rest(r, m, DVec3::ZERO));
    // centre on the measurement sphere's surface: with R ≫ r nearly half inside
    b.sphere(SphereSpec::at_rest(r, m, DVec3::new(0.1, 0.0, 0.0)));
    let world = b.build().unwrap();
    let big: f64 = 0.1;
    let s = MeasureSphere {
        center: DVec3::ZERO,
        radius: big,
    }
    .sample(&world);
    // exact lens volume of the cut sphere: d = R
    let h = r; // R + r − d
    let lens =
        PI * h * h * (big * big + 2.0 * big * (big + r) - 3.0 * (big - r).powi(2)) / (12.0 * big);
    let expected = (4.0 / 3.0 * PI * r.powi(3) + lens) / (4.0 / 3.0 * PI * big.powi(3));
    assert!(
        (s.solid_fraction - expected).abs() < 1e-12 * expected,
        "{} vs {expected}",
        s.solid_fraction
    );
    assert!(lens < 0.5 * 4.0 / 3.0 * PI * r.powi(3));
    assert_eq!(s.coordination, 0.0);
    // without clumps, the three ways of counting them agree exactly
    let f = MeasureSphere {
        center: DVec3::ZERO,
        radius: big,
    }
    .clump_fractions(&world);
    assert_eq!([f.stone, f.union, f.pebbles], [s.solid_fraction; 3]);
}

#[test]
fn stress_of_a_sphere_pressed_into_the_floor() {
    let mut b = WorldBuilder::new(config(TimeStep::Fixed(1e-7)));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    let (r, delta): (f64, f64) = (0.02, 1e-5);
    b.sphere(SphereSpec::at_rest(r, m, DVec3::new(0.0, 0.0, r - delta)));
    b.wall(floor());
    let world = b.build().unwrap();
    let e = basalt().youngs_modulus;
    let nu = basalt().poisson;
    let e_star = 1.0 / (2.0 * (1.0 - nu * nu) / e);
    let force = 4.0 / 3.0 * e_star * r.sqrt() * delta.powf(1.5);
    let big: f64 = 0.05;
    let volume = 4.0 / 3.0 * PI * big.powi(3);
    let s = MeasureSphere {
        center: DVec3::new(0.0, 0.0, 0.01),
        radius: big,
    }
    .sample(&world);
    // force on the body +z, arm from its centre to the contact point −(r − δ) z
    let expected = -force * (r - delta) / volume;
    let szz = s.stress.z_axis.z;
    assert!(
        (szz - expected).abs() < 1e-9 * expected.abs(),
        "{szz} vs {expected}"
    );
    assert!(s.stress.x_axis.x.abs() < 1e-12 * expected.abs());
    assert_eq!(s.coordination, 1.0, "one body inside, one contact");
}

/// A two-member dumbbell clump (members of radius `r` at ±`r` along x of
/// `at`), of the solid volume `volume` in basalt.
fn dumbbell(at: DVec3, r: f64, volume: f64, material: usize) -> ballast::dem::clump::ClumpSpec {
    ballast::dem::clump::ClumpSpec {
        members: vec![(DVec3::new(-r, 0.0, 0.0), r), (DVec3::new(r, 0.0, 0.0), r)],
        material,
        mass: 2750.0 * volume,
        inertia: DVec3::splat(1e-6),
        position: at,
        orientation: glam::DQuat::IDENTITY,
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::ZERO,
        surface: None,
    }
}

/// Clumps count their solid volume (mass / density), not their overlapping
/// members: whole inside, none outside, and a share of a clump the sphere cuts
/// (a dumbbell cut through its waist: half, to the 16³ grid's 1/16).
#[test]
fn clumps_count_their_solid_volume() {
    let mut b = WorldBuilder::new(config(TimeStep::Fixed(1e-7)));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    let (r, volume) = (0.01, 7e-6);
    b.clump(dumbbell(DVec3::ZERO, r, volume, m));
    b.clump(dumbbell(DVec3::new(0.5, 0.0, 0.0), r, volume, m));
    // waist on the sphere's surface (R ≫ r: the surface is nearly flat there)
    b.clump(dumbbell(DVec3::new(0.0, 0.2, 0.0), r, volume, m));
    let world = b.build().unwrap();
    let big: f64 = 0.2;
    let s = MeasureSphere {
        center: DVec3::ZERO,
        radius: big,
    }
    .sample(&world);
    let sphere = 4.0 / 3.0 * PI * big.powi(3);
    let solid = s.solid_fraction * sphere;
    assert!(
        (solid - 1.5 * volume).abs() < volume / 16.0,
        "{solid} vs {}",
        1.5 * volume
    );
}

/// The three counts of `clump_fractions` against closed forms, for clumps
/// whose two members (radius r, centres r apart) overlap by the lens
/// 5πr³/12: a stone volume V as given, a union of 2·(4/3)πr³ − 5πr³/12
/// (within the integration's 0.5 % bound) and pebbles that count the lens
/// twice (1e-12). One clump inside and one outside; a third cut through its
/// waist adds half of each, to the 16³ grid's 1/16 for the stone and the
/// union, exactly for the pebbles (computed from the spheres' partial volumes).
#[test]
fn clump_fractions_count_stones_unions_and_pebbles() {
    let r: f64 = 0.01;
    let ball = 4.0 / 3.0 * PI * r.powi(3);
    let (union, pebbles, stone) = (2.0 * ball - 5.0 * PI * r.powi(3) / 12.0, 2.0 * ball, 7e-6);
    let big: f64 = 0.2;
    let sphere = 4.0 / 3.0 * PI * big.powi(3);
    let measure = MeasureSphere {
        center: DVec3::ZERO,
        radius: big,
    };
    let overlapping = |at: DVec3, m: usize| ballast::dem::clump::ClumpSpec {
        members: vec![
            (DVec3::new(-0.5 * r, 0.0, 0.0), r),
            (DVec3::new(0.5 * r, 0.0, 0.0), r),
        ],
        ..dumbbell(at, r, stone, m)
    };
    let mut b = WorldBuilder::new(config(TimeStep::Fixed(1e-7)));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    b.clump(overlapping(DVec3::ZERO, m));
    b.clump(overlapping(DVec3::new(0.5, 0.0, 0.0), m));
    let mut cut = b.clone();
    let f = measure.clump_fractions(&b.build().unwrap());
    assert!((f.stone * sphere - stone).abs() < 1e-12 * stone, "{f:?}");
    assert!((f.union * sphere - union).abs() < 5e-3 * union, "{f:?}");
    assert!(
        (f.pebbles * sphere - pebbles).abs() < 1e-12 * pebbles,
        "{f:?}"
    );

    // waist on the sphere's surface (R ≫ r: the surface is nearly flat there)
    cut.clump(overlapping(DVec3::new(0.0, big, 0.0), m));
    let f = measure.clump_fractions(&cut.build().unwrap());
    assert!(
        (f.stone * sphere - 1.5 * stone).abs() < stone / 16.0,
        "{f:?}"
    );
    assert!(
        (f.union * sphere - 1.5 * union).abs() < union / 16.0,
        "{f:?}"
    );
    let member_inside = |x: f64| {
        let d = (x * x + big * big).sqrt();
        ballast::measure::sphere::intersection_volume(big, r, d)
    };
    let halves = member_inside(-0.5 * r) + member_inside(0.5 * r);
    assert!(
        (f.pebbles * sphere - pebbles - halves).abs() < 1e-12 * pebbles,
        "{f:?}"
    );
}

/// Two clumps touching at both their members are one contact each, as
/// neighbours; a clump on a wall at two members touches one wall. Counted
/// by member contacts, each of those is two.
#[test]
fn clump_coordination_counts_neighbours() {
    let mut b = WorldBuilder::new(config(TimeStep::Fixed(1e-7)));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    let r = 0.01;
    // a lying on the floor at both members, b on top of it, overlapping 0.1 mm at both
    b.clump(dumbbell(DVec3::new(0.0, 0.0, r - 1e-4), r, 7e-6, m));
    b.clump(dumbbell(DVec3::new(0.0, 0.0, 3.0 * r - 3e-4), r, 7e-6, m));
    b.wall(floor());
    let world = b.build().unwrap();
    assert_eq!(
        world.contact_count(),
        4,
        "two member pairs, two members on the floor"
    );
    let s = MeasureSphere {
        center: DVec3::ZERO,
        radius: 0.1,
    }
    .sample(&world);
    // a: b and the floor; b: a
    assert!((s.coordination - 1.5).abs() < 1e-12, "{}", s.coordination);
    // by member contacts, a has two with b and two on the floor, b two with a
    assert!(
        (s.contact_coordination - 3.0).abs() < 1e-12,
        "{}",
        s.contact_coordination
    );
    assert_eq!(ballast::measure::contacts::census(&world), (1, 1));
}

/// Load paths join body centroids: two clumps touching at two members are
/// one segment between their centres of mass carrying both contacts' force;
/// each clump member on the floor is a segment from the clump's centre to the
/// contact point. The threshold keeps only the strongest.
#[test]
fn load_paths_join_centroids() {
    let mut b = WorldBuilder::new(config(TimeStep::Fixed(1e-7)));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    let r = 0.01;
    let (low, high) = (
        DVec3::new(0.0, 0.0, r - 1e-4),
        DVec3::new(0.0, 0.0, 3.0 * r - 3e-4),
    );
    b.clump(dumbbell(low, r, 7e-6, m));
    b.clump(dumbbell(high, r, 7e-6, m));
    b.wall(floor());
    let world = b.build().unwrap();
    let segments = ballast::measure::chains::segments(&world);
    assert_eq!(
        segments.len(),
        3,
        "one between the clumps, two on the floor"
    );
    let between = segments[0];
    assert_eq!((between.from, between.to), (low, high));
    let pair_sum: DVec3 = world.pair_contacts().map(|c| c.2).sum();
    // the lower clump's members come first, so each pair's force is on it
    assert!((between.force - pair_sum).length() < 1e-9 * pair_sum.length());
    assert!(
        between.force.z < 0.0,
        "the upper clump pushes the lower one down"
    );
    for s in &segments[1..] {
        assert_eq!(s.from, low);
        assert!(s.to.z.abs() < 2e-4, "to the floor contact point: {}", s.to);
    }
    let strongest = ballast::measure::chains::strongest(&segments, 0.99);
    assert!(!strongest.is_empty() && strongest.len() < segments.len());
}

/// Stress of a uniformly compressed packing is the load on it: columns of a
/// simple cubic stack (periodic across, 16 × 16 columns 2.2 radii apart,
/// 20 layers) pressed between a floor and a lid with the same force in every
/// contact (the wall overlaps 2^(−1/3) of the sphere–sphere ones, R* being r
/// against r/2). A measurement sphere of 7 column spacings at an arbitrary
/// point reads σ_zz = −(lid force) / (cell area) within 1 %: counting the
/// lattice's contacts inside a sphere of that size is within 0.6 % of its
/// volume's share wherever it sits.
#[test]
fn stress_of_a_uniformly_compressed_lattice_is_the_applied_load() {
    use ballast::dem::{Domain, Wall, WallShape};
    let (r, delta): (f64, f64) = (0.01, 2e-5);
    let (a, s) = (2.2 * r, 2.0 * r - delta);
    let wall_delta = delta * 0.5f64.cbrt();
    let (columns, layers) = (16usize, 20usize);
    let side = columns as f64 * a;
    let top = 2.0 * (r - wall_delta) + (layers - 1) as f64 * s;
    let mut cfg = config(TimeStep::Fixed(1e-7));
    cfg.domain = Domain::new(
        DVec3::new(0.0, 0.0, -0.05),
        DVec3::new(side, side, top + 0.05),
    )
    .with_periodic([true, true, false]);
    let mut b = WorldBuilder::new(cfg);
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    for i in 0..columns {
        for j in 0..columns {
            for k in 0..layers {
                let x = DVec3::new(
                    (i as f64 + 0.5) * a,
                    (j as f64 + 0.5) * a,
                    r - wall_delta + k as f64 * s,
                );
                b.sphere(SphereSpec::at_rest(r, m, x));
            }
        }
    }
    b.wall(floor());
    b.wall(Wall::new(
        WallShape::Plane {
            point: DVec3::new(0.0, 0.0, top),
            normal: DVec3::NEG_Z,
        },
        m,
    ));
    let world = b.build().unwrap();
    let per_contact: Vec<f64> = world.pair_contacts().map(|c| c.2.length()).collect();
    let f = per_contact[0];
    assert_eq!(per_contact.len(), columns * columns * (layers - 1));
    assert!(
        per_contact.iter().all(|g| (g - f).abs() < 1e-9 * f),
        "one force in every contact"
    );
    let load = world.walls[1].force.z;
    assert!(
        (load - (columns * columns) as f64 * f).abs() < 1e-6 * load,
        "the lid carries every column"
    );
    let sample = MeasureSphere {
        center: DVec3::new(0.37 * side, 0.61 * side, 0.5 * top + 0.3 * s),
        radius: 7.0 * a,
    }
    .sample(&world);
    let pressure = load / (side * side);
    let szz = sample.stress.z_axis.z;
    assert!(
        (szz + pressure).abs() < 0.01 * pressure,
        "σ_zz {szz} Pa under {pressure} Pa"
    );
    assert!(
        sample.stress.x_axis.x.abs() < 1e-9 * pressure,
        "no lateral contacts"
    );
}

/// A lattice of spheres of radius `r` at the points of `basis` in every cubic
/// cell of side `cell` from −`n` to `n` cells on each axis.
fn lattice(r: f64, cell: f64, basis: &[DVec3], n: i32) -> ballast::dem::World {
    let mut b = WorldBuilder::new(config(TimeStep::Fixed(1e-7)));
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.5, 0.5));
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                for p in basis {
                    let at = (DVec3::new(i as f64, j as f64, k as f64) + *p) * cell;
                    b.sphere(SphereSpec::at_rest(r, m, at));
                }
            }
        }
    }
    b.build().unwrap()
}

/// A measurement sphere five cells across its radius, centred off every
/// symmetry point of the lattice, reads a simple cubic and an FCC lattice of
/// 40 mm spheres (overlapping 4 µm, so that neighbours touch): solid fraction
/// within 0.5 % of the lattice's own, (spheres − half a lens per contact) per
/// cell volume (π/6 and π/(3√2) less the lenses), and coordination 6 and 12
/// exactly, counted either way.
#[test]
fn lattices_give_their_solid_fraction_and_coordination() {
    let gap = 0.04; // centre-to-centre distance of neighbours, m
    let r = 0.5 * gap * (1.0 + 1e-4);
    // volume common to two spheres of radius r whose centres are d apart
    let lens = |d: f64| PI * (2.0 * r - d).powi(2) * (d + 4.0 * r) / 12.0;
    let half = 0.5;
    let fcc = [
        DVec3::ZERO,
        DVec3::new(half, half, 0.0),
        DVec3::new(half, 0.0, half),
        DVec3::new(0.0, half, half),
    ];
    for (name, cell, basis, neighbours) in [
        ("simple cubic", gap, &fcc[..1], 6.0),
        ("FCC", gap * 2f64.sqrt(), &fcc[..], 12.0),
    ] {
        let world = lattice(r, cell, basis, 7);
        let per_sphere = 4.0 / 3.0 * PI * r.powi(3) - 0.5 * neighbours * lens(gap);
        let expected = basis.len() as f64 * per_sphere / cell.powi(3);
        let s = MeasureSphere {
            center: DVec3::new(0.13, 0.27, 0.31) * cell,
            radius: 5.0 * cell,
        }
        .sample(&world);
        assert!(
            (s.solid_fraction - expected).abs() < 0.005 * expected,
            "{name}: {} vs {expected}",
            s.solid_fraction
        );
        assert_eq!(s.coordination, neighbours, "{name}");
        assert_eq!(s.contact_coordination, neighbours, "{name}");
    }
}
