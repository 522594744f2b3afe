//! Hertz normal force with Mindlin no-slip tangential stiffness (thesis eq. 3.16–3.26).

use fearless_simd::{f64x4, Simd, SimdBase, SimdFloat};

use super::law::{NormalLaw, Stiffness};
use super::params::PairParams;

/// F_n = 4/3 E* √R* δ^{3/2}, k_n = 2 E* √(R* δ), k_t = (k_t/k_n) k_n.
pub struct HertzLaw;

impl NormalLaw for HertzLaw {
    #[inline(always)]
    fn stiffness(p: &PairParams, overlap: f64, r_star: f64) -> Stiffness {
        let k_n = 2.0 * p.normal * (r_star * overlap).sqrt();
        Stiffness {
            elastic_force: 2.0 / 3.0 * k_n * overlap,
            normal: k_n,
            tangential: p.tangential * k_n,
        }
    }

    #[inline(always)]
    fn stiffness_lanes<S: Simd>(
        simd: S,
        p: &PairParams,
        overlap: f64x4<S>,
        r_star: f64x4<S>,
    ) -> (f64x4<S>, f64x4<S>, f64x4<S>) {
        let k_n = f64x4::splat(simd, 2.0 * p.normal) * (r_star * overlap).sqrt();
        (
            f64x4::splat(simd, 2.0 / 3.0) * k_n * overlap,
            k_n,
            f64x4::splat(simd, p.tangential) * k_n,
        )
    }

    #[inline(always)]
    fn elastic_energy(p: &PairParams, overlap: f64, r_star: f64) -> f64 {
        8.0 / 15.0 * p.normal * r_star.sqrt() * overlap.powf(2.5)
    }

    /// c(δ) = 2β √(m* · 2E*√R*) δ^{1/4}, so ∫ c = 4/5 · 2β √(2 m* E* √R*) δ^{5/4}.
    #[inline(always)]
    fn dashpot_integral(p: &PairParams, overlap: f64, r_star: f64, m_star: f64) -> f64 {
        let quarter = overlap.sqrt().sqrt();
        0.8 * 2.0
            * p.beta_normal
            * (2.0 * m_star * p.normal * r_star.sqrt()).sqrt()
            * overlap
            * quarter
    }
}
