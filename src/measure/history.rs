//! Rows of `history.csv`: `step,time,kinetic_energy,contacts,max_overlap`, then
//! one column group per measurement sphere, then, in a tamping scene, the
//! cycle's phase, the sleeper's position and each tine's position and force.

use std::fmt::Write;

use super::sphere::MeasureSphere;
use crate::dem::World;
use crate::io::csv::number;
use crate::tamping::Phase;

/// Columns of one measurement sphere, after its `m{i}_` prefix.
const SPHERE_COLUMNS: [&str; 8] = [
    "solid_fraction",
    "coordination",
    "sxx",
    "syy",
    "szz",
    "sxy",
    "sxz",
    "syz",
];

/// Columns of one tine, after its `tine{i}_` prefix: where its origin (tip
/// height, on the shaft axis) is, and the force the ballast puts on it.
const TINE_COLUMNS: [&str; 7] = ["x", "y", "z", "fx", "fy", "fz", "f"];

/// Builds the header and rows of a scene's history.
#[derive(Debug, Clone, Default)]
pub struct History {
    /// Measurement spheres, in scene order.
    pub spheres: Vec<MeasureSphere>,
    /// Walls of a tamping cycle, when the scene has one.
    pub tamping: Option<TampingWalls>,
}

/// The walls a tamping cycle drives.
#[derive(Debug, Clone)]
pub struct TampingWalls {
    /// The sleeper's wall.
    pub sleeper: usize,
    /// Each tine's wall.
    pub tines: Vec<usize>,
}

impl History {
    /// Column names.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = ["step", "time", "kinetic_energy", "contacts", "max_overlap"]
            .map(String::from)
            .to_vec();
        for i in 0..self.spheres.len() {
            c.extend(SPHERE_COLUMNS.iter().map(|name| format!("m{i}_{name}")));
        }
        if let Some(t) = &self.tamping {
            c.extend(["phase", "sleeper_z"].map(String::from));
            for i in 0..t.tines.len() {
                c.extend(TINE_COLUMNS.iter().map(|name| format!("tine{i}_{name}")));
            }
        }
        c
    }

    /// One row for the world's current step (no newline); `phase` is the
    /// tamping cycle's (its index in `Phase` order, lift = 0).
    pub fn row(&self, world: &World, phase: Option<Phase>) -> String {
        let mut row = format!(
            "{},{},{},{},{}",
            world.steps(),
            number(world.time()),
            number(world.kinetic_energy()),
            world.contact_count(),
            number(world.max_overlap())
        );
        for s in &self.spheres {
            let m = s.sample(world);
            let t = m.stress;
            for v in [
                m.solid_fraction,
                m.coordination,
                t.x_axis.x,
                t.y_axis.y,
                t.z_axis.z,
                t.y_axis.x,
                t.z_axis.x,
                t.z_axis.y,
            ] {
                write!(row, ",{}", number(v)).expect("writing to a String");
            }
        }
        if let Some(t) = &self.tamping {
            let sleeper = &world.walls[t.sleeper];
            let phase = phase.map_or(0, |p| p as u8);
            write!(row, ",{phase},{}", number(sleeper.pose.offset.z)).expect("writing to a String");
            for &w in &t.tines {
                let wall = &world.walls[w];
                let at = wall.pivot + wall.pose.offset;
                let f = wall.force;
                for v in [at.x, at.y, at.z, f.x, f.y, f.z, f.length()] {
                    write!(row, ",{}", number(v)).expect("writing to a String");
                }
            }
        }
        row
    }
}
