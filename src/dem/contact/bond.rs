//! Linear contact bond (thesis eq. 3.9): while intact, a bonded pair acts as
//! linear normal and shear springs that also carry tension and have no Coulomb
//! limit; once the tension exceeds the tensile strength or the shear force the
//! shear strength, the bond breaks for good and plain contact takes over.

use glam::DVec3;

use super::law::{
    half_kick_per_newton, rate_memory, rotate_into_plane, ContactForce, ContactGeom, Effects,
};
use super::params::PairParams;
use crate::dem::material::BondStrength;

/// Outcome of one step of a bond.
#[derive(Debug, Clone, Copy)]
pub enum BondStep {
    /// Still intact, with the force it carries.
    Intact(ContactForce),
    /// Broke this step; the pair continues as an ordinary contact.
    Broken,
}

/// Advances an intact bond. `g.overlap` is negative when the bond is stretched.
/// `xi` is the shear displacement history, shared with the contact law so a
/// broken bond hands its shear over to friction.
#[inline(always)]
pub fn bond_step<E: Effects>(
    p: &PairParams,
    bond: &BondStrength,
    g: &ContactGeom,
    xi: &mut DVec3,
    dt: f64,
) -> BondStep {
    let (k_n, k_s) = (p.normal, p.tangential);
    let v_n = g.rel_vel.dot(g.normal);
    let v_t = g.rel_vel - g.normal * v_n;
    let root = (g.m_star * k_n).sqrt();
    // repulsive positive, tensile negative
    let mut f_n = k_n * g.overlap;
    let next_xi = rotate_into_plane(*xi, g.normal) + v_t * dt;
    let mut shear = next_xi * k_s;
    if E::DAMPING {
        f_n -= p.normal_dashpot * root * v_n;
        shear += v_t * (p.shear_dashpot * root);
    }
    if -f_n > bond.tensile || shear.length() > bond.shear {
        return BondStep::Broken;
    }
    *xi = next_xi;
    BondStep::Intact(ContactForce {
        force: g.normal * -f_n + shear,
        rolling: DVec3::ZERO,
        normal_force: f_n,
        normal_stiffness: k_n,
        // the contact that takes over when the bond breaks starts from it
        rate_memory: rate_memory(half_kick_per_newton(g, dt), f_n, -v_n),
    })
}
