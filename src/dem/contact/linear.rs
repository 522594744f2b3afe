//! Linear spring–dashpot (thesis eq. 3.1–3.8): constant normal and shear stiffness.

use fearless_simd::{f64x4, Simd, SimdBase};

use super::law::{NormalLaw, Stiffness};
use super::params::PairParams;

/// F_n = k_n δ with constant k_n; shear stiffness k_s.
pub struct LinearLaw;

impl NormalLaw for LinearLaw {
    #[inline(always)]
    fn stiffness(p: &PairParams, overlap: f64, _r_star: f64) -> Stiffness {
        Stiffness {
            elastic_force: p.normal * overlap,
            normal: p.normal,
            tangential: p.tangential,
        }
    }

    #[inline(always)]
    fn stiffness_lanes<S: Simd>(
        simd: S,
        p: &PairParams,
        overlap: f64x4<S>,
        _r_star: f64x4<S>,
    ) -> (f64x4<S>, f64x4<S>, f64x4<S>) {
        let k_n = f64x4::splat(simd, p.normal);
        (k_n * overlap, k_n, f64x4::splat(simd, p.tangential))
    }

    #[inline(always)]
    fn elastic_energy(p: &PairParams, overlap: f64, _r_star: f64) -> f64 {
        0.5 * p.normal * overlap * overlap
    }

    /// Constant c = 2β √(m* k_n), so ∫ c = c δ.
    #[inline(always)]
    fn dashpot_integral(p: &PairParams, overlap: f64, _r_star: f64, m_star: f64) -> f64 {
        2.0 * p.beta_normal * (m_star * p.normal).sqrt() * overlap
    }
}
