//! Mass properties of sphere unions (clumps without an STL) against exact
//! values. The stated bounds must hold (they are rigorous), the volume bound
//! must meet the tolerance asked for, and the midpoint estimates must be far
//! closer than the bounds (relative 1e-4, well inside them in practice).

use ballast::dem::clump::{union_mass_properties, UnionMass};
use glam::DVec3;
use std::f64::consts::PI;

const TOLERANCE: f64 = 5e-3;
/// How close the estimates themselves come to the exact values, relative.
const ESTIMATE: f64 = 1e-4;

fn check(m: &UnionMass, volume: f64, centroid: DVec3, principal: [f64; 3]) {
    println!(
        "volume {:.6e} (exact {volume:.6e}, bound ±{:.2} %), moments {:?} (exact {principal:?}, bound ±{:.3e}), {} columns",
        m.properties.volume,
        100.0 * m.volume_bound / volume,
        m.properties.principal,
        m.moment_bound,
        m.columns
    );
    assert!(m.volume_bound <= TOLERANCE * volume);
    assert!((m.properties.volume - volume).abs() <= m.volume_bound);
    assert!((m.properties.volume - volume).abs() <= ESTIMATE * volume);
    let off = (m.properties.centroid - centroid).length();
    assert!(off <= m.centroid_bound, "centroid off by {off:.3e}");
    for (got, want) in m.properties.principal.to_array().iter().zip(principal) {
        assert!((got - want).abs() <= m.moment_bound, "{got} vs {want}");
        assert!((got - want).abs() <= ESTIMATE * want, "{got} vs {want}");
    }
}

#[test]
fn one_sphere_matches_the_exact_ball() {
    let (c, r) = (DVec3::new(0.3, -0.1, 0.2), 0.05f64);
    let volume = 4.0 / 3.0 * PI * r.powi(3);
    let moment = 0.4 * volume * r * r;
    check(
        &union_mass_properties(&[(c, r)], TOLERANCE),
        volume,
        c,
        [moment; 3],
    );
}

#[test]
fn a_sphere_inside_another_adds_nothing() {
    let (c, r) = (DVec3::new(0.0, 0.02, 0.0), 0.04f64);
    let spheres = [(c, r), (c + DVec3::new(0.01, 0.005, -0.01), 0.02)];
    let volume = 4.0 / 3.0 * PI * r.powi(3);
    let moment = 0.4 * volume * r * r;
    check(
        &union_mass_properties(&spheres, TOLERANCE),
        volume,
        c,
        [moment; 3],
    );
}

/// ∫ₐᵇ Σ cₖ uᵏ du.
fn integral(coefficients: &[f64], a: f64, b: f64) -> f64 {
    coefficients
        .iter()
        .enumerate()
        .map(|(k, c)| c * (b.powi(k as i32 + 1) - a.powi(k as i32 + 1)) / (k + 1) as f64)
        .sum()
}

fn product(p: &[f64], q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; p.len() + q.len() - 1];
    for (i, a) in p.iter().enumerate() {
        for (j, b) in q.iter().enumerate() {
            out[i + j] += a * b;
        }
    }
    out
}

/// Two equal overlapping spheres (not the sum of two balls: the lens counts
/// once). Exact values by slicing across the axis: each half is one sphere's
/// cap-less part, u = x − d/2 from −d/2 to r.
#[test]
fn two_overlapping_spheres_count_their_lens_once() {
    let (r, d) = (0.03, 0.035);
    let axis = DVec3::new(1.0, 2.0, -0.5).normalize();
    let centre = DVec3::new(0.1, 0.0, -0.2);
    let spheres = [
        (centre - axis * (0.5 * d), r),
        (centre + axis * (0.5 * d), r),
    ];
    let (a, b) = (-0.5 * d, r);
    let rho2 = [r * r, 0.0, -1.0];
    let rho4 = product(&rho2, &rho2);
    let x2 = [0.25 * d * d, d, 1.0];
    let volume = 2.0 * PI * integral(&rho2, a, b);
    let lens = PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0;
    assert!((volume - (2.0 * 4.0 / 3.0 * PI * r.powi(3) - lens)).abs() < 1e-15);
    let about_axis = 2.0 * PI / 2.0 * integral(&rho4, a, b);
    let across = 2.0 * PI * (integral(&product(&x2, &rho2), a, b) + 0.25 * integral(&rho4, a, b));
    check(
        &union_mass_properties(&spheres, TOLERANCE),
        volume,
        centre,
        [about_axis, across, across],
    );
}
