//! When a settling stage is over: thresholds on what the world reads, checked
//! every `check_every` steps after `min_time`, with `max_time` as the bound
//! that always ends it.

use crate::dem::{Motion, World};
use crate::measure::MeasureSphere;

/// A stage's completion criteria; every one given must hold.
#[derive(Debug, Clone, PartialEq)]
pub struct Until {
    /// Longest the stage runs, s (ends it whatever the criteria read).
    pub max_time: f64,
    /// Shortest the stage runs, s.
    pub min_time: f64,
    /// Total kinetic energy at most, J.
    pub kinetic_energy: Option<f64>,
    /// Fastest body at most, m/s.
    pub max_speed: Option<f64>,
    /// Mean unbalanced force over mean contact force at most.
    pub unbalanced_force: Option<f64>,
    /// Net force on the sleeper over its weight at most.
    pub sleeper_unbalanced: Option<f64>,
    /// Solid fraction of every measurement sphere at least.
    pub solid_fraction: Option<f64>,
    /// Steps between two readings.
    pub check_every: u64,
}

/// What the criteria read at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UntilReading {
    /// Total kinetic energy, J.
    pub kinetic_energy: f64,
    /// Fastest free sphere or clump, m/s.
    pub max_speed: f64,
    /// Mean |gravity + contact force| over bodies / mean contact force
    /// magnitude (PFC's mean unbalanced force ratio); infinite without contacts.
    pub unbalanced_force: f64,
    /// |net force on the sleeper along its free axes| / its weight, once it is in.
    pub sleeper_unbalanced: Option<f64>,
    /// Lowest solid fraction over the measurement spheres (none without them).
    pub solid_fraction: Option<f64>,
}

impl UntilReading {
    /// Reads `world`; `sleeper` is the sleeper's engine wall, once it is in.
    pub fn of(world: &World, measures: &[MeasureSphere], sleeper: Option<usize>) -> Self {
        let (b, c) = (&world.spheres, &world.clumps);
        let g = world.config.gravity;
        let free = |i: usize| {
            c.owner
                .get(i)
                .is_none_or(|&o| o == crate::dem::clump::rigid::FREE)
        };
        let mut unbalanced = 0.0;
        let mut max_speed: f64 = 0.0;
        for i in (0..b.len()).filter(|&i| free(i)) {
            unbalanced += (b.force[i] + g * b.mass[i]).length();
            max_speed = max_speed.max(b.velocity[i].length());
        }
        for k in 0..c.len() {
            unbalanced += (c.motion.force[k] + g * c.mass[k]).length();
            max_speed = max_speed.max(c.motion.velocity[k].length());
        }
        let (mut contact, mut contacts) = (0.0, 0usize);
        for (_, _, f, _) in world.pair_contacts() {
            contact += f.length();
            contacts += 1;
        }
        for (_, _, f, _) in world.wall_contacts() {
            contact += f.length();
            contacts += 1;
        }
        let bodies = world.body_count().max(1) as f64;
        let unbalanced_force = if contacts == 0 {
            f64::INFINITY
        } else {
            (unbalanced / bodies) / (contact / contacts as f64)
        };
        let sleeper_unbalanced = sleeper.map(|s| {
            let wall = &world.walls[s];
            match &wall.motion {
                Motion::RigidBody(rw) => {
                    let net = (wall.force + rw.applied_force + g * rw.mass) * rw.free_axes;
                    net.length() / (rw.mass * g.length()).max(f64::MIN_POSITIVE)
                }
                _ => f64::INFINITY,
            }
        });
        let solid_fraction = measures
            .iter()
            .map(|m| m.sample(world).solid_fraction)
            .reduce(f64::min);
        UntilReading {
            kinetic_energy: world.kinetic_energy(),
            max_speed,
            unbalanced_force,
            sleeper_unbalanced,
            solid_fraction,
        }
    }
}

impl Until {
    /// The criteria `reading` does not meet yet, each as `name value vs limit`
    /// (empty when they all hold).
    pub fn unmet(&self, r: &UntilReading) -> Vec<String> {
        let mut unmet = Vec::new();
        let mut at_most = |name: &str, value: f64, limit: Option<f64>, unit: &str| {
            if let Some(l) = limit {
                if value.is_nan() || value > l {
                    unmet.push(format!("{name} {value:.4e}{unit} above {l:.4e}{unit}"));
                }
            }
        };
        at_most(
            "kinetic_energy",
            r.kinetic_energy,
            self.kinetic_energy,
            " J",
        );
        at_most("max_speed", r.max_speed, self.max_speed, " m/s");
        at_most(
            "unbalanced_force",
            r.unbalanced_force,
            self.unbalanced_force,
            "",
        );
        at_most(
            "sleeper_unbalanced",
            r.sleeper_unbalanced.unwrap_or(f64::INFINITY),
            self.sleeper_unbalanced,
            "",
        );
        if let Some(l) = self.solid_fraction {
            let value = r.solid_fraction.unwrap_or(f64::NAN);
            if value.is_nan() || value < l {
                unmet.push(format!("solid_fraction {value:.4} below {l:.4}"));
            }
        }
        unmet
    }
}
