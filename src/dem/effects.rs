//! The effects a scene switches on. What they resolve to for the kernels is
//! [`crate::dem::contact::active`].

use serde::{Deserialize, Serialize};

use super::allowed::Allowed;
use super::error::DemError;

/// The local damping coefficient's range: at 1 a body would lose all its
/// acceleration.
pub const LOCAL_DAMPING: Allowed = Allowed {
    key: "local_damping",
    holds: |v| (0.0..1.0).contains(&v),
    text: "0 <= local_damping < 1",
};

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

impl EffectSwitches {
    /// Checks the local damping coefficient's range.
    pub fn validate(&self) -> Result<(), DemError> {
        LOCAL_DAMPING.check(self.local_damping).map(|_| ())
    }
}
