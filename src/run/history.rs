//! Rows of `history.csv`: `step,time,kinetic_energy,contacts,max_overlap`, then
//! one column group per measurement sphere, then, in a tamping scene, the
//! cycle's phase, the sleeper's position (and rotation, when it may turn) and
//! each tine's position and force, then each named wall's displacement and
//! the force on it.

use glam::DVec3;

use crate::dem::{Wall, World};
use crate::io::csv::number;
use crate::measure::MeasureSphere;
use crate::scene::layout::NamedWall;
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

/// Rotation of a sleeper free to turn, as a rotation vector (axis × angle), rad.
const SLEEPER_ROTATION_COLUMNS: [&str; 3] = ["sleeper_rx", "sleeper_ry", "sleeper_rz"];

/// Columns of a named wall, after its `NAME_` prefix: how far it has moved
/// since it was built, and the force the bodies put on it (all its engine
/// walls together: a box's six planes).
const WALL_COLUMNS: [&str; 6] = ["dx", "dy", "dz", "fx", "fy", "fz"];

/// Builds the header and rows of a scene's history.
#[derive(Debug, Clone, Default)]
pub struct History {
    /// Measurement spheres, in scene order.
    pub spheres: Vec<MeasureSphere>,
    /// Whether the scene has stages (a `stage` column).
    pub staged: bool,
    /// Number of tines, when the scene has a tamping cycle (the phase, the
    /// sleeper and the tine columns).
    pub tines: Option<usize>,
    /// Named walls; their columns are empty while they are not in the world
    /// (before their stage, and once withdrawn).
    pub walls: Vec<NamedWall>,
    /// Whether the sleeper may turn (its rotation columns).
    pub sleeper_turns: bool,
}

/// What the world alone does not say about a row: where the run is and which
/// walls are the sleeper and the tines. Columns of what is not there yet (a
/// sleeper or tines that enter in a later stage) are left empty.
#[derive(Debug, Clone, Default)]
pub struct Marks {
    /// Stage being run (0-based).
    pub stage: Option<usize>,
    /// Phase of the tamping cycle.
    pub phase: Option<Phase>,
    /// Engine wall of the sleeper.
    pub sleeper: Option<usize>,
    /// Engine walls of the tines.
    pub tines: Option<std::ops::Range<usize>>,
}

impl History {
    /// Column names.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = ["step", "time", "kinetic_energy", "contacts", "max_overlap"]
            .map(String::from)
            .to_vec();
        if self.staged {
            c.push("stage".into());
        }
        for i in 0..self.spheres.len() {
            c.extend(SPHERE_COLUMNS.iter().map(|name| format!("m{i}_{name}")));
        }
        if let Some(tines) = self.tines {
            c.extend(["phase", "sleeper_z"].map(String::from));
            if self.sleeper_turns {
                c.extend(SLEEPER_ROTATION_COLUMNS.map(String::from));
            }
            for i in 0..tines {
                c.extend(TINE_COLUMNS.iter().map(|name| format!("tine{i}_{name}")));
            }
        }
        for w in &self.walls {
            c.extend(WALL_COLUMNS.iter().map(|name| format!("{}_{name}", w.name)));
        }
        c
    }

    /// One row for the world's current step (no newline); the phase is the
    /// tamping cycle's index in `Phase` order (lift = 0).
    pub fn row(&self, world: &World, marks: &Marks) -> String {
        let mut row = format!(
            "{},{},{},{},{}",
            world.steps(),
            number(world.time()),
            number(world.kinetic_energy()),
            world.contact_count(),
            number(world.max_overlap())
        );
        let mut put = |v: Option<String>| {
            row.push(',');
            row.push_str(v.as_deref().unwrap_or(""));
        };
        if self.staged {
            put(marks.stage.map(|s| s.to_string()));
        }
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
                put(Some(number(v)));
            }
        }
        if let Some(tines) = self.tines {
            put(marks.phase.map(|p| (p as u8).to_string()));
            put(marks.sleeper.map(|w| number(world.walls[w].pose.offset.z)));
            if self.sleeper_turns {
                let turn = marks
                    .sleeper
                    .map(|w| world.walls[w].pose.rotation.to_scaled_axis());
                for a in 0..3 {
                    put(turn.map(|t| number(t[a])));
                }
            }
            let walls: Vec<Option<usize>> = match &marks.tines {
                Some(r) => r.clone().map(Some).collect(),
                None => vec![None; tines],
            };
            for w in walls {
                let values = w.map(|w| {
                    let wall = &world.walls[w];
                    let at = wall.pivot + wall.pose.offset;
                    let f = wall.force;
                    [at.x, at.y, at.z, f.x, f.y, f.z, f.length()]
                });
                for k in 0..TINE_COLUMNS.len() {
                    put(values.map(|v| number(v[k])));
                }
            }
        }
        for named in &self.walls {
            let walls = world.walls.get(named.walls.clone());
            let present = walls.filter(|w| !w.iter().any(Wall::is_withdrawn));
            let values = present.map(|walls| {
                let d = walls[0].pose.offset;
                let f: DVec3 = walls.iter().map(|w| w.force).sum();
                [d.x, d.y, d.z, f.x, f.y, f.z]
            });
            for k in 0..WALL_COLUMNS.len() {
                put(values.map(|v| number(v[k])));
            }
        }
        row
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sleeper that may turn adds its rotation right after `sleeper_z`;
    /// one that may not adds nothing (the columns of existing scenes stay).
    #[test]
    fn sleeper_rotation_columns_only_when_it_may_turn() {
        let fixed = History {
            tines: Some(2),
            ..History::default()
        };
        let turning = History {
            sleeper_turns: true,
            ..fixed.clone()
        };
        let (a, b) = (fixed.columns(), turning.columns());
        assert_eq!(b.len(), a.len() + 3);
        let z = b.iter().position(|c| c == "sleeper_z").unwrap();
        assert_eq!(b[z + 1..z + 4], ["sleeper_rx", "sleeper_ry", "sleeper_rz"]);
        assert!(!a.iter().any(|c| c.starts_with("sleeper_r")));
    }
}
