//! Critical time step estimates (PHYSICS.md: Rayleigh for Hertz, √(m*/k) for
//! linear, and a wall speed limit).

use serde::{Deserialize, Serialize};

use crate::dem::clump::rigid::FREE;
use crate::dem::clump::Clumps;
use crate::dem::contact::params::{LawKind, PairParams, PairTable};
use crate::dem::material::Material;
use crate::dem::spheres::Spheres;
use crate::dem::wall::Wall;

/// Largest fraction of the smallest radius the fastest wall may move per step.
pub const WALL_TRAVEL_PER_STEP: f64 = 0.01;

/// The smallest critical estimate and what limits it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Critical {
    /// Critical time step (before the safety factor), s.
    pub dt: f64,
    /// Which estimate limits it, in words.
    pub limit: String,
}

/// How much a pair's dashpots shrink the stable step of an oscillator,
/// √(1+β²) − β for the larger of its damping ratios β.
pub fn damping_factor(p: &PairParams) -> f64 {
    let beta = p.beta_normal.max(p.beta_shear);
    (1.0 + beta * beta).sqrt() - beta
}

/// Rayleigh time of a sphere: π R √(ρ/G) / (0.1631 ν + 0.8766).
pub fn rayleigh_time(radius: f64, material: &Material) -> f64 {
    std::f64::consts::PI * radius * (material.density / material.shear_modulus()).sqrt()
        / (0.1631 * material.poisson + 0.8766)
}

/// Mass a contact on sphere `i` moves, kg, at least: the sphere's own, or for
/// a clump member the clump's effective mass at the member's surface,
/// 1 / (1/M + Σ_k ρ_k² / I_k) over the principal axes k, ρ_k the farthest the
/// member's surface gets from axis k (a contact's lever about that axis is at
/// most ρ_k, whatever its normal).
fn contact_mass(bodies: &Spheres, clumps: &Clumps, i: usize) -> f64 {
    match clumps.owner.get(i).copied().unwrap_or(FREE) {
        FREE => bodies.mass[i],
        c => {
            let c = c as usize;
            let (p, r) = (clumps.offset[i], bodies.radius[i]);
            let lever = |a: f64, b: f64| (a.hypot(b) + r).powi(2);
            let inertia = clumps.inertia[c];
            let turn = lever(p.y, p.z) / inertia.x
                + lever(p.x, p.z) / inertia.y
                + lever(p.x, p.y) / inertia.z;
            1.0 / (1.0 / clumps.mass[c] + turn)
        }
    }
}

/// Undamped Hertz critical time of sphere `i`: its Rayleigh time, and for a
/// clump member that time scaled by (m_eff / m_sphere)^(1/3), m_eff its
/// clump's [`contact_mass`] and m_sphere a free sphere of its radius. A
/// contact on a member is as stiff as on that sphere at the same overlap but
/// drives the heavier clump: at the overlap its weight makes, the period
/// grows as m^(1/3) (as m^(2/5) at the overlap of an impact), so the member's
/// step is longer; never shorter than the sphere's own.
fn hertz_time(bodies: &Spheres, clumps: &Clumps, materials: &[Material], i: usize) -> f64 {
    let material = &materials[bodies.material[i] as usize];
    let r = bodies.radius[i];
    let rayleigh = rayleigh_time(r, material);
    if clumps.owner.get(i).is_none_or(|&o| o == FREE) {
        return rayleigh;
    }
    let sphere = material.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    rayleigh * (contact_mass(bodies, clumps, i) / sphere).cbrt().max(1.0)
}

/// The critical time step of a world's bodies, interactions and walls.
///
/// Viscous damping ratio β reduces each estimate by √(1+β²) − β, the stability
/// limit of a damped oscillator under central differences.
///
/// A body uses Hertz if any Hertz pair
/// involves its material, and the linear estimate uses the lightest contact
/// mass of each material ([`contact_mass`]) with the stiffest linear pair it
/// can meet.
pub fn critical_time_step(
    bodies: &Spheres,
    clumps: &Clumps,
    materials: &[Material],
    table: &PairTable,
    walls: &[Wall],
) -> Critical {
    let n_mat = materials.len();
    let mut best = Critical {
        dt: f64::INFINITY,
        limit: "no contacts possible".into(),
    };
    let mut min_mass = vec![f64::INFINITY; n_mat];
    // shortest Hertz time of each material, and the sphere that has it
    let mut min_hertz = vec![(f64::INFINITY, 0usize); n_mat];
    for i in 0..bodies.len() {
        let m = bodies.material[i] as usize;
        min_mass[m] = min_mass[m].min(contact_mass(bodies, clumps, i));
        let t = hertz_time(bodies, clumps, materials, i);
        if t < min_hertz[m].0 {
            min_hertz[m] = (t, i);
        }
    }
    for a in 0..n_mat {
        if !min_mass[a].is_finite() {
            continue;
        }
        for b in 0..n_mat {
            let Some(p) = table.get(a, b) else {
                continue;
            };
            let undamped = match p.kind {
                LawKind::Hertz => min_hertz[a].0,
                // the stiffest case is a light body against a heavy one: m* → m/2 at most
                LawKind::Linear => (0.5 * min_mass[a] / p.normal).sqrt(),
            };
            let dt = undamped * damping_factor(p);
            if dt < best.dt {
                let i = min_hertz[a].1;
                let member = clumps.owner.get(i).is_some_and(|&o| o != FREE);
                best = Critical {
                    dt,
                    limit: match p.kind {
                        LawKind::Hertz if member => format!(
                            "Rayleigh time of a '{}' clump member, R = {} m, scaled by its clump's effective mass",
                            materials[a].name, bodies.radius[i]
                        ),
                        LawKind::Hertz => format!(
                            "Rayleigh time of the smallest '{}' sphere, R = {} m",
                            materials[a].name, bodies.radius[i]
                        ),
                        LawKind::Linear => format!(
                            "sqrt(m*/k_n) of the lightest '{}' body against '{}'",
                            materials[a].name, materials[b].name
                        ),
                    },
                };
            }
        }
    }
    let v_wall = walls.iter().map(Wall::speed_bound).fold(0.0, f64::max);
    match wall_travel_limit(bodies.min_radius(), v_wall) {
        Some(wall) if wall.dt < best.dt => wall,
        _ => best,
    }
}

/// The critical step a wall moving at `v_wall` sets: it may move at most
/// [`WALL_TRAVEL_PER_STEP`] of the smallest radius `r_min` per step; `None`
/// for a wall at rest or a world without bodies.
pub fn wall_travel_limit(r_min: f64, v_wall: f64) -> Option<Critical> {
    (v_wall > 0.0 && r_min.is_finite()).then(|| Critical {
        dt: WALL_TRAVEL_PER_STEP * r_min / v_wall,
        limit: format!(
            "fastest wall ({v_wall} m/s) may move at most {WALL_TRAVEL_PER_STEP} of the smallest radius per step"
        ),
    })
}
