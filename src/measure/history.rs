//! Rows of `history.csv`: `step,time,kinetic_energy,contacts,max_overlap`, then
//! one column group per measurement sphere.

use std::fmt::Write;

use super::sphere::MeasureSphere;
use crate::dem::World;
use crate::io::csv::number;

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

/// Builds the header and rows of a scene's history.
#[derive(Debug, Clone, Default)]
pub struct History {
    /// Measurement spheres, in scene order.
    pub spheres: Vec<MeasureSphere>,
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
        c
    }

    /// One row for the world's current step (no newline).
    pub fn row(&self, world: &World) -> String {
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
        row
    }
}
