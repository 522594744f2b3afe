//! Materials and the per-pair interaction laws chosen for them.
//!
//! A material is what a body is made of; an interaction says which contact law
//! acts between two materials and with which friction and damping. The engine
//! turns every used pair into the contact stage's parameters once
//! ([`crate::dem::contact::params`]), so the hot loop never looks anything up
//! by name.

use serde::{Deserialize, Serialize};

use super::error::DemError;

/// An elastic solid a body or wall is made of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Name used by scenes and error messages.
    pub name: String,
    /// Density, kg/m³ (walls may use any positive value: they have no mass from it).
    pub density: f64,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson ratio ν, in [0, 0.5).
    pub poisson: f64,
}

impl Material {
    /// The thesis' basalt (Table 4.1: 2750 kg/m³, E 50 GPa, ν 0.2): the
    /// ballast of the benchmark and of the cost model's probe.
    pub fn basalt() -> Material {
        Material {
            name: "basalt".into(),
            density: 2750.0,
            youngs_modulus: 50e9,
            poisson: 0.2,
        }
    }

    /// Shear modulus G = E / (2 (1 + ν)), Pa.
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson))
    }

    /// Checks every value is physical, naming the first one that is not.
    pub fn validate(&self) -> Result<(), DemError> {
        let bad = |key: &'static str, value: f64, allowed: &str| DemError::InvalidParameter {
            what: format!("material '{}': {key}", self.name),
            key,
            value,
            allowed: allowed.to_string(),
        };
        if !(self.density > 0.0 && self.density.is_finite()) {
            return Err(bad("density", self.density, "> 0 kg/m³"));
        }
        if !(self.youngs_modulus > 0.0 && self.youngs_modulus.is_finite()) {
            return Err(bad("youngs_modulus", self.youngs_modulus, "> 0 Pa"));
        }
        if !(0.0..0.5).contains(&self.poisson) {
            return Err(bad("poisson", self.poisson, "0 <= poisson < 0.5"));
        }
        Ok(())
    }
}

/// How the Hertz normal stiffness combines the two materials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum HertzStiffness {
    /// Textbook effective moduli E* and G* (the default).
    #[default]
    Textbook,
    /// PFC3D's averaging of G and ν of the two bodies (thesis eq. 3.17–3.19).
    Pfc,
}

/// The normal/tangential contact law of a material pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ContactModel {
    /// Hertz–Mindlin with incremental Mindlin no-slip tangential spring.
    Hertz {
        /// Stiffness averaging convention.
        stiffness: HertzStiffness,
    },
    /// Linear spring–dashpot with constant stiffnesses.
    Linear {
        /// Normal stiffness k_n, N/m.
        normal_stiffness: f64,
        /// Shear stiffness k_s, N/m.
        shear_stiffness: f64,
    },
}

/// Viscous damping of a contact, given directly or through a restitution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Damping {
    /// Coefficient of restitution e of a binary normal impact, in (0, 1].
    Restitution(f64),
    /// Critical damping ratios β (normal, shear), each in [0, ∞).
    Ratio {
        /// Normal damping ratio.
        normal: f64,
        /// Shear damping ratio.
        shear: f64,
    },
}

/// Linear contact bond strengths (thesis eq. 3.9), forces in N.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BondStrength {
    /// Tensile normal force at which the bond breaks, N.
    pub tensile: f64,
    /// Shear force at which the bond breaks, N.
    pub shear: f64,
    /// Bodies whose gap is below this distance when bonds are created get bonded, m.
    pub creation_gap: f64,
}

/// What acts between two materials.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interaction {
    /// Contact law.
    pub model: ContactModel,
    /// Coulomb friction coefficient μ, ≥ 0.
    pub friction: f64,
    /// Viscous damping.
    pub damping: Damping,
    /// Rolling friction coefficient μ_r (0 = no rolling resistance), ≥ 0.
    pub rolling_friction: f64,
    /// Contact bond, when this pair is bonded (linear model only).
    pub bond: Option<BondStrength>,
}

impl Interaction {
    /// Hertz–Mindlin with friction μ and restitution e, no rolling resistance.
    pub fn hertz(friction: f64, restitution: f64) -> Self {
        Interaction {
            model: ContactModel::Hertz {
                stiffness: HertzStiffness::Textbook,
            },
            friction,
            damping: Damping::Restitution(restitution),
            rolling_friction: 0.0,
            bond: None,
        }
    }

    /// Linear spring–dashpot with stiffnesses k_n, k_s, friction μ and restitution e.
    pub fn linear(
        normal_stiffness: f64,
        shear_stiffness: f64,
        friction: f64,
        restitution: f64,
    ) -> Self {
        Interaction {
            model: ContactModel::Linear {
                normal_stiffness,
                shear_stiffness,
            },
            friction,
            damping: Damping::Restitution(restitution),
            rolling_friction: 0.0,
            bond: None,
        }
    }

    /// Checks every value is in range, naming the first one that is not.
    pub fn validate(&self, between: &str) -> Result<(), DemError> {
        let bad = |key: &'static str, value: f64, allowed: &str| DemError::InvalidParameter {
            what: format!("interaction {between}: {key}"),
            key,
            value,
            allowed: allowed.to_string(),
        };
        if !(self.friction >= 0.0 && self.friction.is_finite()) {
            return Err(bad("friction", self.friction, ">= 0"));
        }
        if !(self.rolling_friction >= 0.0 && self.rolling_friction.is_finite()) {
            return Err(bad("rolling_friction", self.rolling_friction, ">= 0"));
        }
        match self.damping {
            Damping::Restitution(e) if !(e > 0.0 && e <= 1.0) => {
                return Err(bad("restitution", e, "0 < restitution <= 1"))
            }
            Damping::Ratio { normal, shear } => {
                if !(normal >= 0.0 && normal.is_finite()) {
                    return Err(bad("damping_normal", normal, ">= 0"));
                }
                if !(shear >= 0.0 && shear.is_finite()) {
                    return Err(bad("damping_shear", shear, ">= 0"));
                }
            }
            _ => {}
        }
        if let ContactModel::Linear {
            normal_stiffness,
            shear_stiffness,
        } = self.model
        {
            if !(normal_stiffness > 0.0 && normal_stiffness.is_finite()) {
                return Err(bad("normal_stiffness", normal_stiffness, "> 0 N/m"));
            }
            if !(shear_stiffness >= 0.0 && shear_stiffness.is_finite()) {
                return Err(bad("shear_stiffness", shear_stiffness, ">= 0 N/m"));
            }
        }
        if let Some(b) = self.bond {
            if !matches!(self.model, ContactModel::Linear { .. }) {
                return Err(DemError::InvalidParameter {
                    what: format!("interaction {between}: bond"),
                    key: "bond",
                    value: b.tensile,
                    allowed: "bonds only with model = \"linear\"".into(),
                });
            }
            if !(b.tensile >= 0.0 && b.shear >= 0.0 && b.creation_gap >= 0.0) {
                return Err(bad(
                    "bond",
                    b.tensile.min(b.shear),
                    "strengths and gap >= 0",
                ));
            }
        }
        Ok(())
    }
}
