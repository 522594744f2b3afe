//! A damped contact at rest carries its load at the Hertz overlap. A vertical
//! stack of spheres on a floor under gravity comes to rest with the contact
//! under the k-th sphere from the top carrying k m g, so each overlap is known
//! in closed form. Each contact's dashpot must then hold back nothing: it
//! predicts its end-of-step overlap rate from its own force and from what the
//! other forces (its neighbours' contacts and gravity) did to it the step
//! before. Fed its own force alone (as it was before that prediction), it
//! is predicted to open, and the overlaps came out up to 1.7 % deep at
//! e = 0.1.

use crate::common::*;
use ballast::dem::{Interaction, SphereSpec, TimeStep, World, WorldBuilder, WorldConfig};
use glam::DVec3;

const RADIUS: f64 = 0.02;
const SPHERES: usize = 8;
const GRAVITY: f64 = 9.81;

/// Hertz overlap under force `f` for effective radius `r_star`, two basalt bodies.
fn hertz_overlap(f: f64, r_star: f64) -> f64 {
    let m = basalt();
    let e_star = m.youngs_modulus / (2.0 * (1.0 - m.poisson * m.poisson));
    (0.75 * f / (e_star * r_star.sqrt())).powf(2.0 / 3.0)
}

/// The stack, with e = 0.1, after 40 000 automatic steps.
fn stack_at_rest() -> World {
    let mut b = WorldBuilder::new(WorldConfig {
        gravity: DVec3::new(0.0, 0.0, -GRAVITY),
        ..config(TimeStep::Auto)
    });
    let m = b.material(basalt());
    b.interaction(m, m, Interaction::hertz(0.0, 0.1));
    for k in 0..SPHERES {
        let z = RADIUS * (1.0 + 2.0 * k as f64);
        b.sphere(SphereSpec::at_rest(RADIUS, m, DVec3::new(0.0, 0.0, z)));
    }
    b.wall(floor());
    let mut w = b.build().expect("valid world");
    w.run(40_000).expect("a stack at rest is stable");
    w
}

/// After 40 000 automatic steps (about 20 periods of the stack's slowest
/// mode, whose ringing e = 0.1 damps out well before), every sphere–sphere
/// overlap and the floor's are within 1e-4 of Hertz theory.
#[test]
fn a_damped_stack_at_rest_sits_on_its_hertz_overlaps() {
    let w = stack_at_rest();
    let weight = w.spheres.mass[0] * GRAVITY;

    let mut worst = 0.0f64;
    let mut pairs = 0;
    for (i, j, _, overlap) in w.pair_contacts() {
        // bodies are numbered from the floor up; the contact between i and i+1
        // carries the spheres from i+1 to the top
        assert_eq!(j, i + 1, "only neighbours in the stack touch");
        let carried = (SPHERES - j) as f64 * weight;
        let expected = hertz_overlap(carried, 0.5 * RADIUS);
        worst = worst.max((overlap / expected - 1.0).abs());
        pairs += 1;
    }
    assert_eq!(pairs, SPHERES - 1, "every neighbour pair touches");
    let floor_overlap = RADIUS - w.spheres.position[0].z;
    let floor_expected = hertz_overlap(SPHERES as f64 * weight, RADIUS);
    worst = worst.max((floor_overlap / floor_expected - 1.0).abs());
    println!("largest relative overlap error {worst:e}");
    assert!(worst < 1e-4, "an overlap is {worst:e} off Hertz theory");
}

/// A new time step must not kick a packing at rest. Each contact's dashpot
/// remembers h F − δ̇/2 with h = dt / (2 m*) of the step it was written in;
/// read with another step it predicts the contact to open or close at
/// (h_old − h_new) F, and its dashpot pushes by c times that: 1.0 % of the
/// load here for a halved step. Rescaled with the step, the floor's force
/// stays the stack's weight within 1e-6 on the step after each change
/// (halved, then back to the automatic step).
#[test]
fn a_change_of_time_step_does_not_kick_a_stack_at_rest() {
    let mut w = stack_at_rest();
    let load = SPHERES as f64 * w.spheres.mass[0] * GRAVITY;
    let auto = w.dt();
    for dt in [0.5 * auto, auto] {
        w.set_time_step(TimeStep::Fixed(dt))
            .expect("below critical");
        w.step().expect("a stack at rest is stable");
        let error = (-w.walls[0].force.z / load - 1.0).abs();
        println!("dt {dt:e}: floor force off the weight by {error:e}");
        assert!(
            error < 1e-6,
            "floor force {error:e} off the weight after dt = {dt:e}"
        );
    }
}
