//! The exact map between a coefficient of restitution and a viscous damping ratio.
//!
//! The closed forms in common use (β = −ln e / √(ln²e + π²), with a √(5/6) factor
//! for Hertz) assume a force that may turn attractive at the end of the impact and,
//! for Hertz, a linearised oscillator. Our normal force is clamped at zero, so those
//! forms miss the restitution a user asked for by several percent. Instead we
//! integrate the dimensionless impact once and invert it.
//!
//! In units where the impact speed and the stiffness scale are one, a normal impact
//! obeys `s'' = −max(0, s^p + c s^q s')` (Hertz: p = 3/2, q = 1/4,
//! c = 2√(3/2) β; linear: p = 1, q = 0, c = 2β). The restitution depends on β only,
//! not on the speed or the materials, which is what makes the map exact.

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// Which normal law the impact follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LawShape {
    /// F ∝ δ^{3/2}, dashpot ∝ √(k_n) with k_n ∝ δ^{1/2}.
    Hertz,
    /// F ∝ δ, constant dashpot.
    Linear,
}

/// Dimensionless repulsive force at overlap `s` and overlap rate `ds`, clamped at 0.
fn repulsion(shape: LawShape, beta: f64, s: f64, ds: f64) -> f64 {
    let s = s.max(0.0);
    let f = match shape {
        LawShape::Hertz => {
            let root = s.sqrt();
            s * root + 2.0 * 1.5_f64.sqrt() * beta * root.sqrt() * ds
        }
        LawShape::Linear => s + 2.0 * beta * ds,
    };
    f.max(0.0)
}

/// Restitution produced by damping ratio `beta` in a binary normal impact.
pub fn restitution_for_damping_ratio(shape: LawShape, beta: f64) -> f64 {
    if beta <= 0.0 {
        return 1.0;
    }
    // Elastic contact lasts about 3.2 (Hertz) or π (linear) time units; a fixed
    // RK4 step of 1e-4 resolves it to far better than the 0.1 % we need.
    let h = 1e-4;
    let (mut s, mut v) = (0.0_f64, 1.0_f64);
    let accel = |s: f64, v: f64| -repulsion(shape, beta, s, v);
    for _ in 0..2_000_000 {
        let (k1s, k1v) = (v, accel(s, v));
        let (k2s, k2v) = (
            v + 0.5 * h * k1v,
            accel(s + 0.5 * h * k1s, v + 0.5 * h * k1v),
        );
        let (k3s, k3v) = (
            v + 0.5 * h * k2v,
            accel(s + 0.5 * h * k2s, v + 0.5 * h * k2v),
        );
        let (k4s, k4v) = (v + h * k3v, accel(s + h * k3s, v + h * k3v));
        let s_next = s + h / 6.0 * (k1s + 2.0 * k2s + 2.0 * k3s + k4s);
        let v_next = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        let separating = v_next < 0.0;
        if separating && (s_next <= 0.0 || repulsion(shape, beta, s_next, v_next) == 0.0) {
            // Force has vanished (or bodies parted): from here on the speed is constant.
            return -v_next;
        }
        s = s_next;
        v = v_next;
    }
    0.0
}

/// Damping ratio β whose binary normal impact has restitution `e` (0 < e ≤ 1).
///
/// Results are cached per (law, e): scenes build the same pairs many times.
pub fn damping_ratio_for_restitution(shape: LawShape, e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    static CACHE: OnceLock<Mutex<HashMap<(LawShape, u64), f64>>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    let key = (shape, e.to_bits());
    if let Some(beta) = cache.lock().map(|c| c.get(&key).copied()).ok().flatten() {
        return beta;
    }
    let beta = invert(shape, e);
    if let Ok(mut c) = cache.lock() {
        c.insert(key, beta);
    }
    beta
}

/// Solves restitution(β) = e by bisection on ln β (restitution falls monotonically with β).
fn invert(shape: LawShape, e: f64) -> f64 {
    let ln_e = e.ln();
    let guess = -ln_e / (ln_e * ln_e + std::f64::consts::PI.powi(2)).sqrt();
    let (mut lo, mut hi) = ((guess * 0.25).max(1e-9).ln(), (guess * 4.0 + 1e-3).ln());
    while restitution_for_damping_ratio(shape, hi.exp()) > e {
        hi += 1.0;
    }
    while restitution_for_damping_ratio(shape, lo.exp()) < e {
        lo -= 1.0;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if restitution_for_damping_ratio(shape, mid.exp()) > e {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-9 {
            break;
        }
    }
    (0.5 * (lo + hi)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact_for_both_laws() {
        for shape in [LawShape::Hertz, LawShape::Linear] {
            for e in [0.05, 0.3, 0.5, 0.9, 0.99] {
                let beta = damping_ratio_for_restitution(shape, e);
                let back = restitution_for_damping_ratio(shape, beta);
                assert!(
                    (back - e).abs() < 1e-6,
                    "{shape:?} e={e} beta={beta} back={back}"
                );
            }
        }
    }

    #[test]
    fn undamped_is_elastic() {
        assert_eq!(damping_ratio_for_restitution(LawShape::Hertz, 1.0), 0.0);
        let e = restitution_for_damping_ratio(LawShape::Hertz, 0.0);
        assert_eq!(e, 1.0);
    }
}
