//! Oblique sphere–plane impacts with Coulomb friction.
//!
//! Gross sliding (tangential speed above 7/2 μ (1+e) v_n): rigid-body theory gives
//! v_t' = v_t − μ(1+e)v_n and ω' = 5/2 μ(1+e) v_n / R. Tolerance 1 %.
//! Sticking impacts: rigid-body theory gives v_t'/v_t = 5/7 for every angle below
//! gross sliding. The Mindlin spring stores and returns tangential energy
//! (Maw, Barber & Fawcett 1976): at near-normal incidence the contact point keeps
//! part of its slip (χ = (1−ν)/(2−ν)·7/2 = 1.56 for ν = 0.2, more than one
//! tangential oscillation per contact), and at intermediate angles it reverses,
//! so the centre rebounds below 5/7.

use crate::common::*;
use ballast::dem::{Interaction, TimeStep};
use glam::DVec3;

const R: f64 = 0.02;

#[test]
fn gross_sliding_matches_rigid_body_coulomb() {
    let (mu, e, vn, vt) = (0.3, 0.5, 1.0, 5.0);
    let mut w = sphere_on_floor(
        Interaction::hertz(mu, e),
        R,
        DVec3::new(vt, 0.0, -vn),
        DVec3::ZERO,
        TimeStep::Auto,
    );
    run_impact(&mut w, 100_000, |w| (w.max_overlap(), 0.0));
    let v = w.spheres.velocity[0];
    let spin = w.spheres.angular_velocity[0];
    let expect_vt = vt - mu * (1.0 + e) * vn;
    let expect_spin = 2.5 * mu * (1.0 + e) * vn / R;
    eprintln!(
        "vt' {} (expect {expect_vt}), spin {} (expect {expect_spin})",
        v.x, spin.y
    );
    assert!(
        rel(v.x, expect_vt) < 0.01,
        "tangential {} vs {expect_vt}",
        v.x
    );
    assert!(
        rel(spin.y, expect_spin) < 0.01,
        "spin {} vs {expect_spin}",
        spin.y
    );
    assert!(rel(v.z, e * vn) < 0.01, "normal rebound {}", v.z);
}

fn tangential_ratio(vt_over_vn: f64) -> f64 {
    let mut w = sphere_on_floor(
        Interaction::hertz(0.5, 0.9),
        R,
        DVec3::new(vt_over_vn, 0.0, -1.0),
        DVec3::ZERO,
        TimeStep::Auto,
    );
    run_impact(&mut w, 100_000, |w| (w.max_overlap(), 0.0));
    w.spheres.velocity[0].x / vt_over_vn
}

#[test]
fn sticking_impacts_show_mindlin_compliance() {
    let rigid = 5.0 / 7.0;
    let near_normal = tangential_ratio(0.1);
    eprintln!("tan ψ = 0.1: v_t'/v_t = {near_normal} (rigid body {rigid})");
    assert!(
        near_normal > rigid + 0.1,
        "near-normal rebound must keep part of the slip, got {near_normal}"
    );
    for tan_psi in [1.5, 2.0, 2.5] {
        let ratio = tangential_ratio(tan_psi);
        eprintln!("tan ψ = {tan_psi}: v_t'/v_t = {ratio}");
        assert!(
            ratio < rigid - 0.03,
            "contact-point reversal must lower v_t'/v_t below 5/7, got {ratio}"
        );
    }
}
