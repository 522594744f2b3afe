//! Linear rolling resistance (thesis eq. 3.10–3.15): an elastic–plastic torque
//! opposing relative rolling, M_r −= k_r Δθ_b with k_r = k_s R*², capped at
//! μ_r R* F_n. Acts on top of either normal law.

use glam::DVec3;

use super::law::{rotate_into_plane, ContactGeom};

/// Updates the rolling torque history `moment` (torque on the first body) and returns it.
///
/// Only the part of ω_first − ω_second in the tangent plane rolls.
#[inline(always)]
pub fn rolling_torque(
    moment: &mut DVec3,
    g: &ContactGeom,
    shear_stiffness: f64,
    rolling_friction: f64,
    normal_force: f64,
    dt: f64,
) -> DVec3 {
    let rolling = g.rel_omega - g.normal * g.rel_omega.dot(g.normal);
    let k_r = shear_stiffness * g.r_star * g.r_star;
    let mut m = rotate_into_plane(*moment, g.normal) - rolling * (k_r * dt);
    let cap = rolling_friction * g.r_star * normal_force;
    let len2 = m.length_squared();
    if len2 > cap * cap {
        m *= cap / len2.sqrt();
    }
    *moment = m;
    m
}
