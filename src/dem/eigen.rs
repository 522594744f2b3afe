//! Eigen-decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations:
//! principal moments and axes of an inertia tensor.

use glam::{DMat3, DVec3};

/// Eigenvalues (ascending) and the orthonormal, right-handed eigenvectors as
/// the columns of a rotation matrix, of symmetric `m`.
pub fn symmetric_eigen(m: DMat3) -> (DVec3, DMat3) {
    let mut a = m.to_cols_array_2d(); // a[col][row]; symmetric, so a[i][j] = m_ij
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let scale = a.iter().flatten().fold(0.0f64, |s, x| s.max(x.abs()));
    for _sweep in 0..64 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        if off <= (1e-30 * scale).powi(2) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            // rotation that zeroes a[p][q] (Golub & Van Loan, Alg. 8.4.1)
            let tau = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
            let t = if tau == 0.0 { 1.0 } else { t };
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = t * c;
            for col in &mut a {
                let (kp, kq) = (col[p], col[q]);
                col[p] = c * kp - s * kq;
                col[q] = s * kp + c * kq;
            }
            let (cp, cq) = (a[p], a[q]);
            a[p] = std::array::from_fn(|k| c * cp[k] - s * cq[k]);
            a[q] = std::array::from_fn(|k| s * cp[k] + c * cq[k]);
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    // v[row][col]: columns are eigenvectors; sort ascending
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| a[i][i].total_cmp(&a[j][j]));
    let values = DVec3::from_array(order.map(|i| a[i][i]));
    let col = |i: usize| DVec3::new(v[0][i], v[1][i], v[2][i]);
    let (x, y) = (col(order[0]), col(order[1]));
    // right-handed: third axis from the first two
    (values, DMat3::from_cols(x, y, x.cross(y)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    #[test]
    fn recovers_a_rotated_diagonal() {
        let r = DMat3::from_quat(DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 0.7));
        let d = DMat3::from_diagonal(DVec3::new(3.0, 1.0, 2.0));
        let m = r * d * r.transpose();
        let (values, axes) = symmetric_eigen(m);
        assert!((values - DVec3::new(1.0, 2.0, 3.0)).abs().max_element() < 1e-12);
        let back = axes * DMat3::from_diagonal(values) * axes.transpose();
        for (a, b) in back.to_cols_array().iter().zip(m.to_cols_array()) {
            assert!((a - b).abs() < 1e-12);
        }
        assert!((axes.determinant() - 1.0).abs() < 1e-12);
    }
}
