//! The cell grid + Verlet list must list exactly the pairs brute force finds,
//! on random, non-cubic, periodic and non-periodic domains, including bodies
//! that wandered outside the domain on non-periodic axes.

use ballast::dem::grid::build_pairs;
use ballast::dem::Domain;
use glam::DVec3;

/// Small deterministic generator (splitmix64) so the test needs no RNG crate.
struct Mix(u64);
impl Mix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn brute_force(p: &[DVec3], r: &[f64], domain: &Domain, skin: f64) -> Vec<[u32; 2]> {
    let mut out = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = domain.min_image(p[j] - p[i]);
            if d.length() < r[i] + r[j] + skin {
                out.push([i as u32, j as u32]);
            }
        }
    }
    out
}

fn check(domain: Domain, n: usize, seed: u64, outside: f64) {
    let mut rng = Mix(seed);
    let size = domain.size();
    let mut p = Vec::new();
    let mut r = Vec::new();
    for _ in 0..n {
        let mut x = DVec3::new(rng.next(), rng.next(), rng.next()) * size + domain.min;
        for axis in 0..3 {
            if !domain.periodic[axis] {
                // spread beyond the box on open axes
                x[axis] += (rng.next() - 0.5) * outside;
            }
        }
        p.push(x);
        r.push(0.01 + 0.02 * rng.next());
    }
    let skin = 0.005;
    let grid = build_pairs(&p, &r, &domain, skin).unwrap();
    let brute = brute_force(&p, &r, &domain, skin);
    assert!(!brute.is_empty(), "test must have pairs");
    assert_eq!(grid, brute, "domain {domain:?}");
}

#[test]
fn grid_equals_brute_force_on_periodic_non_cubic_domains() {
    check(
        Domain::new(DVec3::ZERO, DVec3::new(1.0, 0.37, 0.23)).with_periodic([true, false, true]),
        1500,
        1,
        0.0,
    );
    check(
        Domain::new(DVec3::new(-0.2, 0.1, 0.0), DVec3::new(0.25, 0.9, 0.19))
            .with_periodic([true, true, true]),
        1500,
        2,
        0.0,
    );
    // a periodic axis of only a few cells (wrap-around must not visit a cell twice)
    check(
        Domain::new(DVec3::ZERO, DVec3::new(0.13, 2.0, 0.5)).with_periodic([true, false, false]),
        1200,
        3,
        0.0,
    );
}

#[test]
fn grid_equals_brute_force_with_bodies_outside_the_domain() {
    check(
        Domain::new(DVec3::ZERO, DVec3::new(0.5, 0.2, 0.05)),
        1000,
        4,
        0.6,
    );
    check(
        Domain::new(DVec3::ZERO, DVec3::new(0.4, 0.4, 0.4)).with_periodic([false, true, false]),
        1000,
        5,
        1.5,
    );
}

#[test]
fn too_short_period_is_refused() {
    let domain =
        Domain::new(DVec3::ZERO, DVec3::new(0.05, 1.0, 1.0)).with_periodic([true, false, false]);
    let p = vec![DVec3::splat(0.01), DVec3::splat(0.03)];
    let err = build_pairs(&p, &[0.02, 0.02], &domain, 0.005).unwrap_err();
    assert!(err.to_string().contains("periodic axis 0"), "{err}");
}
