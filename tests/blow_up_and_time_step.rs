//! A user time step above the critical estimate is refused with the estimate in
//! the message; a non-finite value stops the step with the body, the step and
//! the cause, leaving the world at its last good state.

mod common;
use ballast::dem::{DemError, Interaction, TimeStep};
use common::*;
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
    w.bodies.velocity[0].x = f64::NAN;
    let before = w.bodies.position[0];
    let e = w.step().unwrap_err();
    match &e {
        DemError::BlowUp {
            step,
            body,
            last_good,
            ..
        } => {
            assert_eq!((*step, *body, *last_good), (11, 0, 10));
        }
        other => panic!("expected a blow-up, got {other}"),
    }
    assert!(e.to_string().contains("body 0"), "{e}");
    assert_eq!(w.steps(), 10, "the failed step is not committed");
    assert_eq!(
        w.bodies.position[0], before,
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
    assert!(w.bodies.position[0].is_finite() && w.bodies.velocity[0].is_finite());
}
