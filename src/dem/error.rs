//! Errors the engine reports: bad parameters, an unsafe time step, a blow-up.

use thiserror::Error;

/// Everything that can go wrong building or stepping a [`super::World`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DemError {
    /// A parameter is outside its physical or allowed range.
    #[error("{what} = {value} is not allowed (allowed: {allowed})")]
    InvalidParameter {
        /// Which parameter, with what it belongs to.
        what: String,
        /// The parameter's own name, as a scene file spells it.
        key: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// Two materials meet but no interaction was given for them.
    #[error("no interaction is defined between materials '{a}' and '{b}'; add one for this pair")]
    MissingInteraction {
        /// First material.
        a: String,
        /// Second material.
        b: String,
    },
    /// A user time step above the critical estimate, without `force`.
    #[error(
        "time step {given:e} s is above the critical estimate {critical:e} s ({limit}); \
         use dt <= {critical:e} s (the automatic step is {safety} × it) or force it"
    )]
    TimeStepTooLarge {
        /// Time step asked for, s.
        given: f64,
        /// Critical estimate (before the safety factor), s.
        critical: f64,
        /// Safety factor used.
        safety: f64,
        /// Which estimate limits it.
        limit: String,
    },
    /// A non-finite or runaway value appeared; the world keeps its last good state.
    #[error("step {step} blew up at body {body}: {cause}; the world was left at its last good state (step {last_good})")]
    BlowUp {
        /// Step that failed.
        step: u64,
        /// Last completed step (the state the world holds).
        last_good: u64,
        /// Body index (scene order).
        body: usize,
        /// What went wrong, with the value.
        cause: String,
    },
    /// A rigid-body wall too light for the stiffness of the contacts holding
    /// it: at this time step its own oscillation would grow without bound.
    #[error(
        "step {step}: rigid-body wall {wall} ({mass} kg) is held by contacts of total stiffness \
         {stiffness:.3e} N/m; at that stiffness it oscillates too fast for the time step \
         ({dt:.3e} s; it needs below {limit:.3e} s). Give it more mass (and inertia), or a smaller \
         simulation.dt; the world was left at its last good state (step {last_good})"
    )]
    WallTooLight {
        /// Step that failed.
        step: u64,
        /// Last completed step (the state the world holds).
        last_good: u64,
        /// Wall index (engine order: a scene's walls in order, a box as one
        /// plane per closed side, then the tamping sleeper and tines).
        wall: usize,
        /// Its mass, kg.
        mass: f64,
        /// Summed normal stiffness of its contacts, N/m.
        stiffness: f64,
        /// The time step, s.
        dt: f64,
        /// The largest stable step at that stiffness, s.
        limit: f64,
    },
    /// A periodic cell is too short for the interaction range.
    #[error("periodic axis {axis} has length {length} m, which must be at least twice the interaction range {range} m")]
    PeriodTooShort {
        /// Axis 0, 1 or 2.
        axis: usize,
        /// Period length, m.
        length: f64,
        /// Largest contact diameter plus skin, m.
        range: f64,
    },
}
