//! A user time step above the critical estimate is refused with the estimate in
//! the message; a non-finite value stops the step with the body, the step and
//! the cause, leaving the world at its last good state.

use crate::common;
use crate::common::*;
use ballast::dem::{DemError, Interaction, TimeStep};
use glam::DVec3;

#[test]
fn time_step_above_critical_is_refused_unless_forced() {
    let auto = sphere_on_floor(
        Interaction::hertz(0.5, 0.5),
        0.02,
        DVec3::ZERO,
        DVec3::ZERO,
        TimeStep::Auto,
    );
    let critical = auto.critical().dt;
    assert!(
        (auto.dt() - 0.2 * critical).abs() < 1e-18,
        "auto = safety × critical"
    );
    let mut w = auto.clone();
    let e = w
        .set_time_step(TimeStep::Fixed(2.0 * critical))
        .unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, DemError::TimeStepTooLarge { .. }), "{msg}");
    assert!(
        msg.contains(&format!("{critical:e}")),
        "message must give the estimate: {msg}"
    );
    assert!(
        msg.contains("Rayleigh"),
        "message must say what limits it: {msg}"
    );
    w.set_time_step(TimeStep::Forced(2.0 * critical)).unwrap();
    assert_eq!(w.dt(), 2.0 * critical);
}

/// The failed step, the body and the last good step of a blow-up.
fn blow_up(e: &DemError) -> (u64, usize, u64) {
    match e {
        DemError::BlowUp {
            step,
            body,
            last_good,
            ..
        } => (*step, *body, *last_good),
        other => panic!("expected a blow-up, got {other}"),
    }
}

#[test]
fn non_finite_state_stops_with_body_and_step() {
    let mut w = sphere_on_floor(
        Interaction::hertz(0.5, 0.5),
        0.02,
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::ZERO,
        TimeStep::Auto,
    );
    w.run(10).unwrap();
    w.spheres.velocity[0].x = f64::NAN;
    let before = w.spheres.position[0];
    let e = w.step().unwrap_err();
    assert_eq!(blow_up(&e), (11, 0, 10), "{e}");
    assert!(e.to_string().contains("body 0"), "{e}");
    assert_eq!(w.steps(), 10, "the failed step is not committed");
    assert_eq!(
        w.spheres.position[0], before,
        "positions stay at the last good state"
    );
}

#[test]
fn forced_huge_time_step_blows_up_cleanly() {
    let mut w = sphere_on_floor(
        Interaction::hertz(0.5, 0.5),
        0.02,
        DVec3::new(0.0, 0.0, -5.0),
        DVec3::ZERO,
        TimeStep::Auto,
    );
    let critical = w.critical().dt;
    w.set_time_step(TimeStep::Forced(200.0 * critical)).unwrap();
    let mut failed = None;
    for _ in 0..100_000 {
        if let Err(e) = w.step() {
            failed = Some(e);
            break;
        }
    }
    // a wildly unstable step must never panic nor leave non-finite state behind:
    // either it reports a blow-up, or every value it kept is finite
    if let Some(e) = failed {
        assert!(matches!(e, DemError::BlowUp { .. }), "{e}");
    }
    assert!(w.spheres.position[0].is_finite() && w.spheres.velocity[0].is_finite());
}

/// A clump's automatic step follows the mass its contacts move: a lopsided
/// dumbbell of 5 mm members gets a step more than 1.5 × its members'
/// Rayleigh step, and even at the critical estimate itself (safety 1) its
/// elastic, frictionless bounces on a floor keep the total energy within 1 %
/// over 12 000 steps (0.14 s: a fall and impacts that trade fall for spin).
/// Member radius of [`dumbbell_on_floor`].
const DUMBBELL_MEMBER: f64 = 0.005;

/// A lopsided dumbbell clump above a floor (members 5 mm at −5 mm and +25 mm
/// of the centre of mass, the mass of a 40 mm stone), after a free sphere of
/// the same size resting on the floor beside it when `beside` is set.
fn dumbbell_on_floor(beside: bool) -> ballast::dem::World {
    use ballast::dem::clump::ClumpSpec;
    let mut cfg = common::config(TimeStep::Auto);
    cfg.gravity = glam::DVec3::new(0.0, 0.0, -9.81);
    let mut b = ballast::dem::WorldBuilder::new(cfg);
    let m = b.material(common::basalt());
    b.interaction(m, m, Interaction::hertz(0.0, 1.0));
    let r = DUMBBELL_MEMBER;
    if beside {
        b.sphere(ballast::dem::SphereSpec {
            position: glam::DVec3::new(0.2, 0.0, r),
            radius: r,
            material: m,
            velocity: glam::DVec3::ZERO,
            angular_velocity: glam::DVec3::ZERO,
        });
    }
    b.clump(ClumpSpec {
        members: vec![
            (glam::DVec3::new(-0.005, 0.0, 0.0), r),
            (glam::DVec3::new(0.025, 0.0, 0.0), r),
        ],
        material: m,
        mass: 0.09,
        inertia: glam::DVec3::new(2e-6, 2.5e-5, 2.5e-5),
        position: glam::DVec3::new(0.0, 0.0, 0.04),
        orientation: glam::DQuat::from_rotation_y(0.5),
        velocity: glam::DVec3::ZERO,
        angular_velocity: glam::DVec3::ZERO,
        surface: None,
    });
    b.wall(common::floor());
    b.build().unwrap()
}

#[test]
fn clump_step_follows_its_contact_mass_and_stays_stable() {
    let mut w = dumbbell_on_floor(false);
    let r = DUMBBELL_MEMBER;
    let member = 0.2 * ballast::dem::world::timestep::rayleigh_time(r, &common::basalt());
    assert!(
        w.dt() > 1.5 * member,
        "dt {} vs the member's {member}",
        w.dt()
    );
    assert!(
        w.critical().limit.contains("clump member"),
        "{}",
        w.critical().limit
    );
    // at the estimate itself, without the safety factor (at twice it, 4 % drift)
    let critical = w.critical().dt;
    w.set_time_step(TimeStep::Fixed(critical)).unwrap();
    let start = w.energy().total();
    let mut worst: f64 = 0.0;
    let mut touched = false;
    for _ in 0..6000 {
        w.run(2).unwrap();
        touched |= w.contact_count() > 0;
        worst = worst.max((w.energy().total() - start).abs());
    }
    assert!(touched, "it reached the floor");
    assert!(
        worst < 0.01 * start.abs(),
        "energy drift {worst} J of {start} J"
    );
}

/// A clump whose state is not finite stops the step at its first member
/// (sphere 1, after the free sphere), and the clump keeps its last good
/// motion: the members are placed by their clump inside the sphere passes,
/// whose finiteness sums must cover them.
#[test]
fn non_finite_clump_stops_with_its_member_and_step() {
    let mut w = dumbbell_on_floor(true);
    w.run(10).unwrap();
    w.clumps.motion.momentum[0].y = f64::NAN;
    let before = w.clumps.motion.clone();
    // one step at a time, and in a run, which leaves members' velocities
    // to the next step unless their clump's are not finite
    let mut in_run = w.clone();
    let e = w.step().unwrap_err();
    assert_eq!(blow_up(&e), (11, 1, 10), "{e}");
    let e = in_run.run(5).unwrap_err();
    assert_eq!(blow_up(&e), (11, 1, 10), "in a run: {e}");
    for w in [w, in_run] {
        assert_eq!(w.steps(), 10, "the failed step is not committed");
        assert!(
            w.clumps.motion.position == before.position
                && w.clumps.motion.velocity == before.velocity,
            "the clump stays at its last good state"
        );
    }
}
