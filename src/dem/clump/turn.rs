//! One exact free rotation about a principal axis, NO_SQUISH's building
//! block, in the few operations it needs: a turn about a coordinate axis
//! changes two components of the angular momentum and is a quaternion with
//! one non-zero vector component, and the angle of a step is so small that
//! its sine and cosine are short series.

use glam::{DQuat, DVec3};

/// Below this angle the series of [`small_sin_cos`] are exact to
/// within the last bit: their first left-out terms, x⁹/9! and x¹⁰/10!, are
/// below 10⁻²⁰ of the sum. A step turns a stone by far less (a stone at
/// 100 rad/s turns 10⁻³ rad in a 10 µs step); a larger angle goes to the
/// library.
const SERIES_BELOW: f64 = 1.0 / 32.0;

/// sin x and cos x: the series for the small angles of a step, the
/// library beyond them.
#[inline(always)]
pub fn small_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() >= SERIES_BELOW {
        return x.sin_cos();
    }
    let x2 = x * x;
    let sin = x + x * x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 / 362880.0)));
    let cos = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 / 40320.0)));
    (sin, cos)
}

/// Turns orientation `q` (body → world) by `angle` about the body's
/// principal axis `axis` (0, 1 or 2), and the principal-frame angular
/// momentum `l` with it: `q * turn` and `turn⁻¹ * l` for the turn's unit
/// quaternion. `q` is left as long as it was, to within rounding; the
/// caller normalises once after all its turns.
#[inline(always)]
pub fn turn_about(axis: usize, angle: f64, q: DQuat, l: DVec3) -> (DQuat, DVec3) {
    let (s, c) = small_sin_cos(0.5 * angle);
    // the other two axes, in cyclic order
    let (b, d) = ((axis + 1) % 3, (axis + 2) % 3);
    let mut v = DVec3::new(q.x, q.y, q.z);
    let w = q.w * c - v[axis] * s;
    let (va, vb, vd) = (v[axis], v[b], v[d]);
    v[axis] = va * c + q.w * s;
    v[b] = vb * c + vd * s;
    v[d] = vd * c - vb * s;
    // the whole angle's cosine and sine from the half angle's
    let (cos, sin) = (1.0 - 2.0 * s * s, 2.0 * s * c);
    let mut turned = l;
    turned[b] = cos * l[b] + sin * l[d];
    turned[d] = cos * l[d] - sin * l[b];
    (DQuat::from_xyzw(v.x, v.y, v.z, w), turned)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place.
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn the_series_agree_with_the_library_within_one_ulp() {
        let mut worst = (0, 0);
        for k in 1..=20_000 {
            // every scale from 1e-12 to the series' end, both signs
            let x = SERIES_BELOW * (k as f64 / 20_000.0).powi(6);
            for x in [x, -x] {
                let ((s, c), (ls, lc)) = (small_sin_cos(x), x.sin_cos());
                worst = (worst.0.max(ulps(s, ls)), worst.1.max(ulps(c, lc)));
            }
        }
        assert!(
            worst.0 <= 1 && worst.1 <= 1,
            "sine, cosine off by {worst:?} ulp"
        );
        assert_eq!(small_sin_cos(0.0), (0.0, 1.0));
        assert_eq!(small_sin_cos(0.5), 0.5f64.sin_cos());
    }

    #[test]
    fn a_turn_is_the_axis_angle_quaternion_applied_to_orientation_and_momentum() {
        let q = DQuat::from_xyzw(0.3, -0.5, 0.7, 0.4).normalize();
        let l = DVec3::new(1.5, -2.0, 0.25);
        for axis in 0..3 {
            for angle in [1e-6, -3e-4, 0.02, 1.3] {
                let turn = DQuat::from_axis_angle(DVec3::AXES[axis], angle);
                let (q_new, l_new) = turn_about(axis, angle, q, l);
                let (q_ref, l_ref) = (q * turn, turn.inverse() * l);
                assert!(
                    (q_new - q_ref).length() < 1e-15 && (l_new - l_ref).length() < 1e-14,
                    "axis {axis}, angle {angle}: {q_new:?} against {q_ref:?}, {l_new:?} against {l_ref:?}"
                );
                assert!((l_new.length() - l.length()).abs() < 1e-14);
            }
        }
    }
}
