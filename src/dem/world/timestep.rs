//! Critical time step estimates (PHYSICS.md: Rayleigh for Hertz, √(m*/k) for
//! linear, and the stiffest moment of an impact at the fastest wall's speed).

use serde::{Deserialize, Serialize};

use crate::dem::clump::rigid::FREE;
use crate::dem::clump::Clumps;
use crate::dem::contact::params::{LawKind, PairParams, PairTable};
use crate::dem::material::Material;
use crate::dem::spheres::Spheres;
use crate::dem::wall::Wall;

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

/// What limits the step of each material's bodies: the lightest contact
/// mass, the shortest Hertz time and the body that has it, and the least
/// m²/R (the body whose impact on a wall is shortest).
struct MaterialScales {
    min_mass: Vec<f64>,
    min_hertz: Vec<(f64, usize)>,
    min_impact: Vec<f64>,
}

impl MaterialScales {
    fn of(bodies: &Spheres, clumps: &Clumps, materials: &[Material]) -> Self {
        let n_mat = materials.len();
        let mut scales = MaterialScales {
            min_mass: vec![f64::INFINITY; n_mat],
            min_hertz: vec![(f64::INFINITY, 0usize); n_mat],
            min_impact: vec![f64::INFINITY; n_mat],
        };
        for i in 0..bodies.len() {
            let m = bodies.material[i] as usize;
            let mass = contact_mass(bodies, clumps, i);
            scales.min_mass[m] = scales.min_mass[m].min(mass);
            scales.min_impact[m] = scales.min_impact[m].min(mass * mass / bodies.radius[i]);
            let t = hertz_time(bodies, clumps, materials, i);
            if t < scales.min_hertz[m].0 {
                scales.min_hertz[m] = (t, i);
            }
        }
        scales
    }
}

/// The critical time step of a world's bodies, interactions and walls.
///
/// Viscous damping ratio β reduces each contact estimate by √(1+β²) − β, the
/// stability limit of a damped oscillator under central differences.
///
/// A body uses Hertz if any Hertz pair
/// involves its material, and the linear estimate uses the lightest contact
/// mass of each material ([`contact_mass`]) with the stiffest linear pair it
/// can meet. A moving wall adds [`wall_impact_limit`].
pub fn critical_time_step(
    bodies: &Spheres,
    clumps: &Clumps,
    materials: &[Material],
    table: &PairTable,
    walls: &[Wall],
) -> Critical {
    let scales = MaterialScales::of(bodies, clumps, materials);
    let mut best = contact_limit(bodies, clumps, materials, table, &scales);
    for wall in walls {
        let speed = wall.speed_bound();
        if let Some(limit) =
            wall_impact_limit(&scales, materials, table, wall.material as usize, speed)
        {
            if limit.dt < best.dt {
                best = limit;
            }
        }
    }
    best
}

/// The smallest estimate of the contacts between bodies and walls at rest.
fn contact_limit(
    bodies: &Spheres,
    clumps: &Clumps,
    materials: &[Material],
    table: &PairTable,
    scales: &MaterialScales,
) -> Critical {
    let mut best = Critical {
        dt: f64::INFINITY,
        limit: "no contacts possible".into(),
    };
    for a in 0..materials.len() {
        if !scales.min_mass[a].is_finite() {
            continue;
        }
        for b in 0..materials.len() {
            let Some(p) = table.get(a, b) else {
                continue;
            };
            let undamped = match p.kind {
                LawKind::Hertz => scales.min_hertz[a].0,
                // the stiffest case is a light body against a heavy one: m* → m/2 at most
                LawKind::Linear => (0.5 * scales.min_mass[a] / p.normal).sqrt(),
            };
            let dt = undamped * damping_factor(p);
            if dt < best.dt {
                let i = scales.min_hertz[a].1;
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
    best
}

/// Peak overlap of an undamped Hertz impact at `speed` of a body of mass
/// `mass` and radius `radius` on a rigid wall, with the pair's effective
/// modulus `modulus` (F = 4/3 · modulus · √R δ^{3/2}):
/// δ_max = (15 m v² / (16 E* √R))^{2/5} (Johnson, Contact Mechanics §11.4).
pub fn hertz_peak_overlap(mass: f64, radius: f64, modulus: f64, speed: f64) -> f64 {
    peak_overlap(mass * mass / radius, modulus, speed)
}

/// [`hertz_peak_overlap`] of a body with m²/R = `mass_sq_over_radius`
/// (δ_max⁵ grows as m²/R).
fn peak_overlap(mass_sq_over_radius: f64, modulus: f64, speed: f64) -> f64 {
    (15.0 * speed * speed / (16.0 * modulus)).powf(0.4) * mass_sq_over_radius.powf(0.2)
}

/// The undamped critical step of a Hertz impact at `speed` with peak
/// overlap `delta`: 2/ω where the contact is stiffest, at δ_max, with
/// k = 2 E* √(R δ) and m v² = 16/15 E* √R δ^{5/2}, so ω = √(15/8) v/δ; the
/// impact lasts 2.94 δ/v (the Hertz time), just over two such steps.
pub fn impact_critical_step(delta: f64, speed: f64) -> f64 {
    2.0 * delta / ((15.0f64 / 8.0).sqrt() * speed)
}

/// The critical step a wall of material `wall_material` moving at up to
/// `speed` sets: [`impact_critical_step`] of the shortest impact at that
/// speed of a body of each material on it (the least m²/R, a clump member
/// with its clump's [`contact_mass`]), reduced for the pair's dashpots as
/// the other estimates are. At the default safety of 0.2 an impact at the
/// wall's top speed then lasts ten steps or more, the tenth of the Hertz
/// time LIGGGHTS' check/timestep/gran asks for, whatever the radii (the
/// bound it replaces let the wall move 1 % of the smallest radius a step,
/// and so cut the step of stones of small members for nothing). A linear
/// pair's impact lasts π√(m*/k) at any speed, which the linear estimate
/// already resolves, so it adds nothing. `None` for a wall at rest or one
/// no body can touch.
fn wall_impact_limit(
    scales: &MaterialScales,
    materials: &[Material],
    table: &PairTable,
    wall_material: usize,
    speed: f64,
) -> Option<Critical> {
    if speed.is_nan() || speed <= 0.0 {
        return None;
    }
    let mut best: Option<Critical> = None;
    for (a, &impact) in scales.min_impact.iter().enumerate() {
        let Some(p) = table.get(a, wall_material) else {
            continue;
        };
        if p.kind != LawKind::Hertz || !impact.is_finite() {
            continue;
        }
        let delta = peak_overlap(impact, p.normal, speed);
        let dt = impact_critical_step(delta, speed) * damping_factor(p);
        if best.as_ref().is_none_or(|b| dt < b.dt) {
            best = Some(Critical {
                dt,
                limit: format!(
                    "fastest wall ({speed} m/s): the stiffest moment of a '{}' body's impact on '{}' at that speed",
                    materials[a].name, materials[wall_material].name
                ),
            });
        }
    }
    best
}

/// The critical step of `bodies` with a wall of material `wall_material`
/// moving at up to `speed` added to the limit they have already
/// (`current`): what the step comes to once such a wall joins the world.
pub fn with_wall_at(
    current: &Critical,
    (bodies, clumps): (&Spheres, &Clumps),
    materials: &[Material],
    table: &PairTable,
    (wall_material, speed): (usize, f64),
) -> Critical {
    let scales = MaterialScales::of(bodies, clumps, materials);
    match wall_impact_limit(&scales, materials, table, wall_material, speed) {
        Some(wall) if wall.dt < current.dt => wall,
        _ => current.clone(),
    }
}
