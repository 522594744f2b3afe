//! What a world is built with: its settings, the range each one allows, and
//! the choice of time step from the critical estimate.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::timestep::Critical;
use crate::dem::allowed::Allowed;
use crate::dem::domain::Domain;
use crate::dem::effects::EffectSwitches;
use crate::dem::error::DemError;

/// The safety factor's range: a step above the critical estimate is not stable.
pub const DT_SAFETY: Allowed = Allowed {
    key: "dt_safety",
    holds: |v| v > 0.0 && v <= 1.0,
    text: "0 < dt_safety <= 1",
};

/// The Verlet skin's range.
pub const SKIN: Allowed = Allowed {
    key: "skin",
    holds: |v| v >= 0.0 && v.is_finite(),
    text: ">= 0 m",
};

/// How the time step is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TimeStep {
    /// Safety × critical estimate.
    Auto,
    /// A given step, refused when above the critical estimate.
    Fixed(f64),
    /// A given step, used even above the critical estimate.
    Forced(f64),
}

/// World-wide settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WorldConfig {
    /// Gravity, m/s² (default −9.81 ẑ).
    pub gravity: DVec3,
    /// Simulation box and periodic axes.
    pub domain: Domain,
    /// Verlet skin, m (default 5 mm).
    pub skin: f64,
    /// Time step choice (default automatic).
    pub time_step: TimeStep,
    /// Safety factor on the critical time step (default 0.2).
    pub dt_safety: f64,
    /// Effects switched on.
    pub effects: EffectSwitches,
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            gravity: DVec3::new(0.0, 0.0, -9.81),
            domain: Domain::new(DVec3::ZERO, DVec3::ONE),
            skin: 0.005,
            time_step: TimeStep::Auto,
            dt_safety: 0.2,
            effects: EffectSwitches::default(),
        }
    }
}

impl WorldConfig {
    /// Checks the settings' ranges, naming the first one out of range.
    pub fn validate(&self) -> Result<(), DemError> {
        SKIN.check(self.skin)?;
        DT_SAFETY.check(self.dt_safety)?;
        self.effects.validate()
    }
}

pub(super) fn choose_time_step(cfg: &WorldConfig, critical: &Critical) -> Result<f64, DemError> {
    let auto = cfg.dt_safety * critical.dt;
    match cfg.time_step {
        TimeStep::Auto if auto.is_finite() => Ok(auto),
        TimeStep::Auto => Err(DemError::InvalidParameter {
            what: "dt = \"auto\"".into(),
            key: "dt",
            value: f64::INFINITY,
            allowed: "a world with contacts to estimate from, or a fixed dt".into(),
        }),
        TimeStep::Fixed(dt) | TimeStep::Forced(dt) if !(dt > 0.0 && dt.is_finite()) => {
            Err(DemError::InvalidParameter {
                what: "dt".into(),
                key: "dt",
                value: dt,
                allowed: "> 0 s".into(),
            })
        }
        TimeStep::Fixed(dt) if dt > critical.dt => Err(DemError::TimeStepTooLarge {
            given: dt,
            critical: critical.dt,
            safety: cfg.dt_safety,
            limit: critical.limit.clone(),
        }),
        TimeStep::Fixed(dt) | TimeStep::Forced(dt) => Ok(dt),
    }
}
