//! What the effects a scene switches on resolve to for the kernels.
//!
//! The active set also looks at the data (a friction switch with every μ = 0
//! runs the frictionless kernel). It is resolved when the world is built and
//! whenever the switches or laws change, and picks one compiled kernel per
//! step.

use serde::{Deserialize, Serialize};

use super::params::PairTable;
use super::store::Histories;
use crate::dem::effects::EffectSwitches;

/// What the step actually runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActiveEffects {
    /// Tangential springs and Coulomb cap.
    pub friction: bool,
    /// Rolling resistance torque.
    pub rolling: bool,
    /// Contact bonds.
    pub bonds: bool,
    /// Dashpots.
    pub damping: bool,
    /// Local damping coefficient (0 = off).
    pub local_damping: f64,
}

impl ActiveEffects {
    /// The per-pair histories these effects need.
    pub fn histories(&self) -> Histories {
        Histories {
            shear: self.friction || self.bonds,
            rolling: self.rolling,
            bonds: self.bonds,
            damping: self.damping,
        }
    }

    /// Resolves switches against the pair parameters in use.
    pub fn resolve(switches: &EffectSwitches, table: &PairTable) -> Self {
        let used = || table.used();
        ActiveEffects {
            friction: switches.friction && used().any(|p| p.friction > 0.0),
            rolling: switches.rolling_resistance && used().any(|p| p.rolling_friction > 0.0),
            bonds: switches.bonds && used().any(|p| p.bond.is_some()),
            damping: switches.viscous_damping
                && used().any(|p| p.beta_normal > 0.0 || p.beta_shear > 0.0),
            local_damping: switches.local_damping,
        }
    }
}
