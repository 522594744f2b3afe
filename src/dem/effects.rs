//! The effects a scene switches on, and what they resolve to for the kernels.
//!
//! Switches come from the scene; the active set also looks at the data (a
//! friction switch with every μ = 0 runs the frictionless kernel). The set is
//! resolved once when the world is built and picks one compiled kernel per step.

use serde::{Deserialize, Serialize};

use super::contact::store::Histories;
use super::material::PairParams;

/// What a scene asks for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EffectSwitches {
    /// Coulomb friction with tangential history.
    pub friction: bool,
    /// Rolling resistance.
    pub rolling_resistance: bool,
    /// Linear contact bonds, created at build between bodies closer than the
    /// bond's creation gap.
    pub bonds: bool,
    /// Viscous dashpots (restitution < 1 or damping ratios > 0).
    pub viscous_damping: bool,
    /// Local (Cundall) damping coefficient α per body, in [0, 1); 0 = off.
    pub local_damping: f64,
}

impl Default for EffectSwitches {
    fn default() -> Self {
        EffectSwitches {
            friction: true,
            rolling_resistance: false,
            bonds: false,
            viscous_damping: true,
            local_damping: 0.0,
        }
    }
}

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
    pub fn resolve(switches: &EffectSwitches, table: &[Option<PairParams>]) -> Self {
        let used = || table.iter().flatten();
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
