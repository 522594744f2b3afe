//! Critical time step estimates (PHYSICS.md: Rayleigh for Hertz, √(m*/k) for
//! linear, and a wall speed limit).

use serde::{Deserialize, Serialize};

use super::body::Bodies;
use super::material::{LawKind, Material, PairParams};
use super::wall::Wall;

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

/// Rayleigh time of a sphere: π R √(ρ/G) / (0.1631 ν + 0.8766).
pub fn rayleigh_time(radius: f64, material: &Material) -> f64 {
    std::f64::consts::PI * radius * (material.density / material.shear_modulus()).sqrt()
        / (0.1631 * material.poisson + 0.8766)
}

/// The critical time step of a world's bodies, interactions and walls.
///
/// Viscous damping ratio β reduces each estimate by √(1+β²) − β, the stability
/// limit of a damped oscillator under central differences.
///
/// `table` is row-major over materials; a body uses Hertz if any Hertz pair
/// involves its material, and the linear estimate uses the lightest body of
/// each material with the stiffest linear pair it can meet.
pub fn critical_time_step(
    bodies: &Bodies,
    materials: &[Material],
    table: &[Option<PairParams>],
    walls: &[Wall],
) -> Critical {
    let n_mat = materials.len();
    let mut best = Critical {
        dt: f64::INFINITY,
        limit: "no contacts possible".into(),
    };
    let mut min_mass = vec![f64::INFINITY; n_mat];
    let mut min_radius = vec![f64::INFINITY; n_mat];
    for i in 0..bodies.len() {
        let m = bodies.material[i] as usize;
        // a clump member has no mass of its own; its contacts move the clump's
        let mass = if bodies.mass[i] > 0.0 {
            bodies.mass[i]
        } else {
            1.0 / bodies.inv_mass[i]
        };
        min_mass[m] = min_mass[m].min(mass);
        min_radius[m] = min_radius[m].min(bodies.radius[i]);
    }
    for a in 0..n_mat {
        if !min_mass[a].is_finite() {
            continue;
        }
        for b in 0..n_mat {
            let Some(p) = &table[a * n_mat + b] else {
                continue;
            };
            let undamped = match p.kind {
                LawKind::Hertz => rayleigh_time(min_radius[a], &materials[a]),
                // the stiffest case is a light body against a heavy one: m* → m/2 at most
                LawKind::Linear => (0.5 * min_mass[a] / p.normal).sqrt(),
            };
            // A dashpot shrinks the stable step of an oscillator by √(1+β²) − β.
            let beta = p.beta_normal.max(p.beta_shear);
            let dt = undamped * ((1.0 + beta * beta).sqrt() - beta);
            if dt < best.dt {
                best = Critical {
                    dt,
                    limit: match p.kind {
                        LawKind::Hertz => format!(
                            "Rayleigh time of the smallest '{}' sphere, R = {} m",
                            materials[a].name, min_radius[a]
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
    let r_min = bodies.min_radius();
    let v_wall = walls.iter().map(Wall::speed_bound).fold(0.0, f64::max);
    if v_wall > 0.0 && r_min.is_finite() {
        let dt = WALL_TRAVEL_PER_STEP * r_min / v_wall;
        if dt < best.dt {
            best = Critical {
                dt,
                limit: format!(
                    "fastest wall ({v_wall} m/s) may move at most {WALL_TRAVEL_PER_STEP} of the smallest radius per step"
                ),
            };
        }
    }
    best
}
