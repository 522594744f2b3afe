//! The contact parameters of each material pair, computed once from the two
//! materials and their interaction, and the table the contact stages read
//! them from.

use serde::{Deserialize, Serialize};

use super::restitution::{damping_ratio_for_restitution, LawShape};
use crate::dem::material::{
    BondStrength, ContactModel, Damping, HertzStiffness, Interaction, Material,
};

/// Which normal law a pair uses, as the kernels see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LawKind {
    /// Hertz–Mindlin.
    Hertz,
    /// Linear spring–dashpot.
    Linear,
}

/// Everything the contact kernels need about a material pair, computed once.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairParams {
    /// Normal law.
    pub kind: LawKind,
    /// Hertz: effective modulus in F = 4/3 · e_eff · √R* δ^{3/2} (E* or PFC's Ḡ/(1−ν̄)), Pa.
    /// Linear: the normal stiffness k_n, N/m.
    pub normal: f64,
    /// Hertz: ratio k_t / k_n. Linear: the shear stiffness k_s, N/m.
    pub tangential: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Normal critical damping ratio β_n.
    pub beta_normal: f64,
    /// Shear critical damping ratio β_t.
    pub beta_shear: f64,
    /// Rolling friction coefficient μ_r.
    pub rolling_friction: f64,
    /// Bond strengths, when bonded.
    pub bond: Option<BondStrength>,
    /// c_n / √(m* k_n) = 2 β_n.
    pub normal_dashpot: f64,
    /// c_t / √(m* k_n) = 2 β_t √(k_t / k_n) (the ratio is constant for both laws).
    pub shear_dashpot: f64,
}

impl PairParams {
    /// Combines two materials under an interaction law.
    pub fn new(a: &Material, b: &Material, law: &Interaction) -> Self {
        let (kind, normal, tangential, shape, stiffness_ratio) = match law.model {
            ContactModel::Hertz { stiffness } => {
                let (e_eff, ratio) = match stiffness {
                    HertzStiffness::Textbook => {
                        let inv_e = (1.0 - a.poisson.powi(2)) / a.youngs_modulus
                            + (1.0 - b.poisson.powi(2)) / b.youngs_modulus;
                        let inv_g = 2.0 * (2.0 - a.poisson) * (1.0 + a.poisson) / a.youngs_modulus
                            + 2.0 * (2.0 - b.poisson) * (1.0 + b.poisson) / b.youngs_modulus;
                        // k_t / k_n = 8 G* / (2 E*)
                        (1.0 / inv_e, 4.0 * inv_e / inv_g)
                    }
                    HertzStiffness::Pfc => {
                        let g = 0.5 * (a.shear_modulus() + b.shear_modulus());
                        let nu = 0.5 * (a.poisson + b.poisson);
                        (g / (1.0 - nu), 2.0 * (1.0 - nu) / (2.0 - nu))
                    }
                };
                (LawKind::Hertz, e_eff, ratio, LawShape::Hertz, ratio)
            }
            ContactModel::Linear {
                normal_stiffness,
                shear_stiffness,
            } => (
                LawKind::Linear,
                normal_stiffness,
                shear_stiffness,
                LawShape::Linear,
                shear_stiffness / normal_stiffness,
            ),
        };
        let (beta_normal, beta_shear) = match law.damping {
            Damping::Restitution(e) => {
                let beta = damping_ratio_for_restitution(shape, e);
                (beta, beta)
            }
            Damping::Ratio { normal, shear } => (normal, shear),
        };
        PairParams {
            kind,
            normal,
            tangential,
            friction: law.friction,
            beta_normal,
            beta_shear,
            rolling_friction: law.rolling_friction,
            bond: law.bond,
            normal_dashpot: 2.0 * beta_normal,
            shear_dashpot: 2.0 * beta_shear * stiffness_ratio.sqrt(),
        }
    }
}

/// The parameters of every material pair, symmetric, row-major over the
/// materials; `None` where two materials have no interaction. It serialises
/// as its list of entries, so checkpoints keep the layout they always had.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<Option<PairParams>>", into = "Vec<Option<PairParams>>")]
pub struct PairTable {
    entries: Vec<Option<PairParams>>,
    n_materials: usize,
}

impl PairTable {
    /// A table of `n_materials` materials without interactions.
    pub fn new(n_materials: usize) -> Self {
        PairTable {
            entries: vec![None; n_materials * n_materials],
            n_materials,
        }
    }

    /// Number of materials.
    pub fn n_materials(&self) -> usize {
        self.n_materials
    }

    /// Sets the parameters between materials `a` and `b`, both ways round.
    pub fn set(&mut self, a: usize, b: usize, params: PairParams) {
        self.entries[a * self.n_materials + b] = Some(params);
        self.entries[b * self.n_materials + a] = Some(params);
    }

    /// Parameters between materials `a` and `b`; `None` without an
    /// interaction or for a material index out of range.
    pub fn get(&self, a: usize, b: usize) -> Option<&PairParams> {
        let n = self.n_materials;
        (a < n && b < n)
            .then(|| self.entries[a * n + b].as_ref())
            .flatten()
    }

    /// Changes the parameters between `a` and `b`, both ways round, where
    /// they have an interaction.
    pub fn update(&mut self, a: usize, b: usize, change: impl Fn(&mut PairParams)) {
        let n = self.n_materials;
        if a < n && b < n {
            for entry in [a * n + b, b * n + a] {
                if let Some(p) = self.entries[entry].as_mut() {
                    change(p);
                }
            }
        }
    }

    /// What the contact kernels read: the parameters of two materials that
    /// can touch (the world checks at build that each such pair has them).
    #[inline(always)]
    pub fn params(&self, a: u16, b: u16) -> &PairParams {
        self.entries[a as usize * self.n_materials + b as usize]
            .as_ref()
            .expect("pair table checked at build")
    }

    /// Every entry that has an interaction, each pair of distinct materials twice.
    pub fn used(&self) -> impl Iterator<Item = &PairParams> {
        self.entries.iter().flatten()
    }
}

impl From<PairTable> for Vec<Option<PairParams>> {
    fn from(table: PairTable) -> Self {
        table.entries
    }
}

impl TryFrom<Vec<Option<PairParams>>> for PairTable {
    type Error = String;

    fn try_from(entries: Vec<Option<PairParams>>) -> Result<Self, String> {
        let n_materials = entries.len().isqrt();
        if n_materials * n_materials != entries.len() {
            return Err(format!(
                "a pair table of {} entries: allowed, the square of the material count",
                entries.len()
            ));
        }
        Ok(PairTable {
            entries,
            n_materials,
        })
    }
}
