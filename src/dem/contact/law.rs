//! The contact law every pair and wall contact goes through: a normal law
//! (Hertz or linear) plus the effects a scene switches on, chosen at compile
//! time so a disabled effect costs nothing per contact.

use fearless_simd::{f64x4, Simd};
use glam::DVec3;

use super::params::{LawKind, PairParams};
use super::rolling::rolling_torque;

/// Normal force and tangent stiffnesses at an overlap.
#[derive(Debug, Clone, Copy)]
pub struct Stiffness {
    /// Elastic normal force, N.
    pub elastic_force: f64,
    /// Tangent normal stiffness dF/dδ, N/m (sets the dashpot).
    pub normal: f64,
    /// Tangential stiffness, N/m.
    pub tangential: f64,
}

/// A normal force law.
pub trait NormalLaw {
    /// Force and stiffnesses at `overlap` (> 0) with effective radius `r_star`.
    fn stiffness(p: &PairParams, overlap: f64, r_star: f64) -> Stiffness;
    /// [`NormalLaw::stiffness`] of four contacts of one material pair, with the
    /// same operations in the same order: (elastic force, normal, tangential).
    fn stiffness_lanes<S: Simd>(
        simd: S,
        p: &PairParams,
        overlap: f64x4<S>,
        r_star: f64x4<S>,
    ) -> (f64x4<S>, f64x4<S>, f64x4<S>);
    /// Elastic energy stored at `overlap`, J.
    fn elastic_energy(p: &PairParams, overlap: f64, r_star: f64) -> f64;
    /// ∫₀^δ c(s) ds of the normal dashpot c = 2 β_n √(m* k_n(s)), N·s.
    fn dashpot_integral(p: &PairParams, overlap: f64, r_star: f64, m_star: f64) -> f64;
}

/// Per-pair choice, for scenes that mix laws.
pub struct MixedLaw;

impl NormalLaw for MixedLaw {
    #[inline(always)]
    fn stiffness(p: &PairParams, overlap: f64, r_star: f64) -> Stiffness {
        match p.kind {
            LawKind::Hertz => super::hertz::HertzLaw::stiffness(p, overlap, r_star),
            LawKind::Linear => super::linear::LinearLaw::stiffness(p, overlap, r_star),
        }
    }

    #[inline(always)]
    fn stiffness_lanes<S: Simd>(
        simd: S,
        p: &PairParams,
        overlap: f64x4<S>,
        r_star: f64x4<S>,
    ) -> (f64x4<S>, f64x4<S>, f64x4<S>) {
        match p.kind {
            LawKind::Hertz => super::hertz::HertzLaw::stiffness_lanes(simd, p, overlap, r_star),
            LawKind::Linear => super::linear::LinearLaw::stiffness_lanes(simd, p, overlap, r_star),
        }
    }

    #[inline(always)]
    fn elastic_energy(p: &PairParams, overlap: f64, r_star: f64) -> f64 {
        match p.kind {
            LawKind::Hertz => super::hertz::HertzLaw::elastic_energy(p, overlap, r_star),
            LawKind::Linear => super::linear::LinearLaw::elastic_energy(p, overlap, r_star),
        }
    }

    #[inline(always)]
    fn dashpot_integral(p: &PairParams, overlap: f64, r_star: f64, m_star: f64) -> f64 {
        match p.kind {
            LawKind::Hertz => super::hertz::HertzLaw::dashpot_integral(p, overlap, r_star, m_star),
            LawKind::Linear => {
                super::linear::LinearLaw::dashpot_integral(p, overlap, r_star, m_star)
            }
        }
    }
}

/// What the contact stages read of the bodies: positions and half-step
/// velocities of this step, and the per-body constants.
#[derive(Clone, Copy)]
pub struct BodyView<'a> {
    /// Centres, m.
    pub position: &'a [DVec3],
    /// Half-step velocities, m/s.
    pub velocity: &'a [DVec3],
    /// Half-step angular velocities, rad/s.
    pub angular_velocity: &'a [DVec3],
    /// Radii, m.
    pub radius: &'a [f64],
    /// 1 / mass, 1/kg.
    pub inv_mass: &'a [f64],
    /// Material indices.
    pub material: &'a [u16],
}

impl<'a> BodyView<'a> {
    /// The same view with every array cut to the length of `position`.
    ///
    /// Why: a hot loop that reads several arrays at one body index checks the
    /// index against each array's length, a compare and a branch per array
    /// and lane. Once the lengths are one value the compiler sees that the
    /// first check covers the others. Call it inside the loop's function,
    /// where the lengths stay in registers.
    #[inline(always)]
    pub fn same_length(self) -> Self {
        let n = self.position.len();
        BodyView {
            position: self.position,
            velocity: &self.velocity[..n],
            angular_velocity: &self.angular_velocity[..n],
            radius: &self.radius[..n],
            inv_mass: &self.inv_mass[..n],
            material: &self.material[..n],
        }
    }
}

/// Geometry and kinematics of one touching contact.
#[derive(Debug, Clone, Copy)]
pub struct ContactGeom {
    /// Unit normal from the first body towards its partner.
    pub normal: DVec3,
    /// Overlap δ > 0, m.
    pub overlap: f64,
    /// Velocity of the partner minus that of the first body at the contact point,
    /// at mid-step (so v·dt is exactly the step's displacement), m/s.
    pub rel_vel: DVec3,
    /// ω_first − ω_partner, rad/s.
    pub rel_omega: DVec3,
    /// Effective radius R*, m.
    pub r_star: f64,
    /// Effective mass m*, kg.
    pub m_star: f64,
}

/// What a contact does to its first body.
#[derive(Debug, Clone, Copy, Default)]
pub struct ContactForce {
    /// Force on the first body, N.
    pub force: DVec3,
    /// Rolling-resistance torque on the first body, N·m.
    pub rolling: DVec3,
    /// Normal force magnitude, N.
    pub normal_force: f64,
    /// Tangent normal stiffness, N/m (servo gain).
    pub normal_stiffness: f64,
    /// What the contact keeps for the next step's dashpot ([`rate_memory`]).
    pub rate_memory: f64,
}

/// What a contact keeps of this step so that the next one can tell how much
/// forces other than its own changed its overlap rate: h F − δ̇/2, with
/// `h` = dt / (2 m*), F the normal force it applied and δ̇ the overlap rate
/// of this step. Next step, δ̇′/2 plus this is h times the overlap
/// acceleration (in force units: m* δ̈) that the other forces on the two
/// bodies gave it, since the change of the rate over a step is dt times the
/// whole acceleration and this contact's own share of it is −F / m*.
#[inline(always)]
pub fn rate_memory(h: f64, normal_force: f64, rate: f64) -> f64 {
    h * normal_force - 0.5 * rate
}

/// dt / (2 m*): the rate change per newton of a half kick.
#[inline(always)]
pub fn half_kick_per_newton(g: &ContactGeom, dt: f64) -> f64 {
    0.5 * dt / g.m_star
}

/// Rotates a stored tangential vector into the current tangent plane, keeping its length.
#[inline(always)]
pub fn rotate_into_plane(v: DVec3, normal: DVec3) -> DVec3 {
    let len2 = v.length_squared();
    if len2 == 0.0 {
        return v;
    }
    let projected = v - normal * v.dot(normal);
    let p2 = projected.length_squared();
    if p2 == 0.0 {
        DVec3::ZERO
    } else {
        projected * (len2 / p2).sqrt()
    }
}

/// What the dashpot's end-of-step overlap rate is predicted from.
#[derive(Clone, Copy)]
struct RateInputs {
    /// Overlap rate over the step, m/s.
    mid: f64,
    /// dt / (2 m*), m/(s·N).
    h: f64,
    /// The contact's [`rate_memory`] of last step (`None` if it did not touch).
    memory: Option<f64>,
}

/// Normal force magnitude before the clamp (elastic + dashpot, positive = repulsive).
///
/// In velocity Verlet the force at an instant stands for the step window centred
/// on it, so the force here is that window's impulse divided by dt:
/// - the dashpot impulse is ∫ c(δ) dδ between the overlaps half a step before
///   and after, with the overlap rate at the end of the step predicted (half a
///   step of lag biases e by several percent): implicitly from this
///   contact's own force, plus, for a contact that touched last step, the
///   acceleration the other forces on its bodies gave it then (`memory`, see
///   [`rate_memory`]). Without that second part a contact at rest under a
///   load its neighbours balance would still be predicted to open, and its
///   dashpot would hold back F β ω dt / (1 + β ω dt) of the force: 2.7 % at
///   the automatic step with e = 0.1. A binary impact has no other forces,
///   so its restitution is as before;
/// - the windows of successive steps tile the contact; the first reaches back
///   to where the overlap was zero and the last ends there, and on those two
///   the elastic impulse is ∫ F dδ / δ̇ too, so a contact that starts or ends
///   part-way through a step acts for exactly the part it lasted.
///
/// With this the restitution of a binary impact converges at second order and
/// is within 1 % of the requested one at the automatic time step.
#[inline(always)]
fn normal_force<L: NormalLaw, E: Effects>(
    p: &PairParams,
    g: &ContactGeom,
    k: &Stiffness,
    c: f64,
    rates: RateInputs,
    dt: f64,
) -> f64 {
    let RateInputs {
        mid: rate_mid,
        h,
        memory,
    } = rates;
    if dt <= 0.0 {
        return k.elastic_force + c * rate_mid;
    }
    let others = memory.map_or(0.0, |m| 0.5 * rate_mid + m);
    let rate_end = (rate_mid + others - h * k.elastic_force) / (1.0 + c * h);
    let half = 0.5 * rate_end * dt;
    // δ − δ̇_mid·dt is exactly the overlap at the start of the step
    let starts = g.overlap - rate_mid * dt <= 0.0 && rate_end > 0.0;
    let ends = g.overlap + 2.0 * half <= 0.0 && rate_end < 0.0;
    let before = if starts { 0.0 } else { g.overlap - half };
    let after = if ends { 0.0 } else { g.overlap + half };
    let elastic = if starts || ends {
        let u = |x| L::elastic_energy(p, x, g.r_star);
        (u(after) - u(before)) / (rate_end * dt)
    } else {
        k.elastic_force
    };
    if !E::DAMPING {
        return elastic;
    }
    let d = |x| L::dashpot_integral(p, x, g.r_star, g.m_star);
    if starts || ends {
        elastic + (d(after) - d(before)) / dt
    } else {
        elastic + c * rate_end
    }
}

/// Which optional effects a kernel applies; fixed per step, so each
/// combination is its own compiled loop.
pub trait Effects {
    /// Coulomb friction with tangential spring history.
    const FRICTION: bool;
    /// Rolling resistance.
    const ROLLING: bool;
    /// Viscous dashpots.
    const DAMPING: bool;
    /// Linear contact bonds (between spheres, and between a sphere and a wall).
    const BONDS: bool;
}

/// Evaluates one touching contact, updating its shear and rolling histories;
/// `memory` is the [`ContactForce::rate_memory`] it returned last step, `None`
/// for a contact that did not touch then.
#[inline(always)]
pub fn evaluate<L: NormalLaw, E: Effects>(
    p: &PairParams,
    g: &ContactGeom,
    shear: &mut DVec3,
    rolling: &mut DVec3,
    memory: Option<f64>,
    dt: f64,
) -> ContactForce {
    let k = L::stiffness(p, g.overlap, g.r_star);
    // √(m* k_n) sets both dashpots: c_n = 2β_n √(m* k_n), c_t = 2β_t √(m* k_t)
    let root = if E::DAMPING {
        (g.m_star * k.normal).sqrt()
    } else {
        0.0
    };
    // overlap rate over the step, and dt / (2 m*)
    let rate = -g.rel_vel.dot(g.normal);
    let h = half_kick_per_newton(g, dt);
    let c = p.normal_dashpot * root;
    let rates = RateInputs {
        mid: rate,
        h,
        memory,
    };
    let f_n = normal_force::<L, E>(p, g, &k, c, rates, dt).max(0.0);
    let mut force = g.normal * -f_n;
    if E::FRICTION {
        let v_t = g.rel_vel - g.normal * g.rel_vel.dot(g.normal);
        // The history is the elastic tangential displacement ξ; F = k_t(δ) ξ, so the
        // spring force shrinks with the contact area on unloading (Mindlin–Deresiewicz)
        // instead of being left behind by a purely incremental force.
        let xi = rotate_into_plane(*shear, g.normal) + v_t * dt;
        let mut spring = xi * k.tangential;
        let cap = p.friction * f_n;
        let s2 = spring.length_squared();
        let sliding = s2 > cap * cap;
        if sliding {
            spring *= cap / s2.sqrt();
        }
        let tangential = if sliding {
            // gross sliding: spring at the Coulomb limit, no shear dashpot
            spring
        } else if E::DAMPING {
            let total = spring + v_t * (p.shear_dashpot * root);
            let t2 = total.length_squared();
            if t2 > cap * cap {
                total * (cap / t2.sqrt())
            } else {
                total
            }
        } else {
            spring
        };
        *shear = if sliding && k.tangential > 0.0 {
            spring / k.tangential
        } else {
            xi
        };
        force += tangential;
    }
    let rolling_moment = if E::ROLLING {
        rolling_torque(rolling, g, k.tangential, p.rolling_friction, f_n, dt)
    } else {
        DVec3::ZERO
    };
    ContactForce {
        force,
        rolling: rolling_moment,
        normal_force: f_n,
        normal_stiffness: k.normal,
        rate_memory: if E::DAMPING {
            rate_memory(h, f_n, rate)
        } else {
            0.0
        },
    }
}
