//! The files a run writes as it goes: `history.csv`, `trajectory.csv`, VTK.

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};

use super::history::{History, Marks};
use crate::dem::clump::rigid::FREE;
use crate::dem::World;
use crate::io::csv::{number, CsvTable};
use crate::io::vtk;
use crate::measure::chains;
use crate::scene::model::OutputSpec;

/// Columns of `trajectory.csv` (`DESIGN.md`).
pub const TRAJECTORY_COLUMNS: [&str; 22] = [
    "step", "time", "id", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "fx", "fy", "fz",
    "tx", "ty", "tz", "qw", "qx", "qy", "qz",
];

/// An output file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {source}")]
pub struct OutputError {
    /// File or folder.
    pub path: PathBuf,
    /// Cause.
    pub source: std::io::Error,
}

fn at(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError {
        path: path.to_path_buf(),
        source,
    }
}

/// Open outputs and how often each is written.
#[derive(Debug)]
pub struct Outputs {
    spec: OutputSpec,
    history: Option<(CsvTable, History)>,
    trajectory: Option<CsvTable>,
    vtk: Option<PathBuf>,
}

impl Outputs {
    /// Opens the outputs in `dir`: fresh, or continuing after `resume_step`.
    pub fn open(
        dir: &Path,
        spec: &OutputSpec,
        history: History,
        resume_step: Option<u64>,
    ) -> Result<Self, OutputError> {
        std::fs::create_dir_all(dir).map_err(at(dir))?;
        let table = |name: &str, columns: &[String]| {
            let path = dir.join(name);
            match resume_step {
                Some(step) => CsvTable::resume(&path, columns, step),
                None => CsvTable::create(&path, columns),
            }
            .map_err(|source| OutputError { path, source })
        };
        let history = match spec.history_every {
            0 => None,
            _ => Some((table("history.csv", &history.columns())?, history)),
        };
        let columns: Vec<String> = TRAJECTORY_COLUMNS.map(String::from).to_vec();
        let trajectory = match spec.trajectory_every {
            0 => None,
            _ => Some(table("trajectory.csv", &columns)?),
        };
        let vtk_dir = dir.join("vtk");
        remove_stale_vtk(&vtk_dir, resume_step.unwrap_or(0), resume_step.is_some())
            .map_err(at(&vtk_dir))?;
        let vtk = match spec.vtk_every {
            0 => None,
            _ => {
                std::fs::create_dir_all(&vtk_dir).map_err(at(&vtk_dir))?;
                Some(vtk_dir)
            }
        };
        Ok(Outputs {
            spec: spec.clone(),
            history,
            trajectory,
            vtk,
        })
    }

    /// Steps until the next step at which something is written, from `step`.
    pub fn steps_to_next(&self, step: u64) -> u64 {
        [
            self.spec.history_every,
            self.spec.trajectory_every,
            self.spec.vtk_every,
        ]
        .into_iter()
        .filter(|&e| e > 0)
        .map(|e| e - step % e)
        .min()
        .unwrap_or(u64::MAX)
    }

    /// Writes whatever is due at the world's current step (`marks`: where the
    /// run is, for the history).
    pub fn record(&mut self, world: &World, marks: &Marks) -> Result<(), OutputError> {
        let step = world.steps();
        let due = |every: u64| every > 0 && step.is_multiple_of(every);
        if let Some((table, history)) = self
            .history
            .as_mut()
            .filter(|_| due(self.spec.history_every))
        {
            table
                .row(&history.row(world, marks))
                .map_err(at(table.path()))?;
        }
        if let Some(table) = self
            .trajectory
            .as_mut()
            .filter(|_| due(self.spec.trajectory_every))
        {
            for row in trajectory_rows(world) {
                table.row(&row).map_err(at(table.path()))?;
            }
        }
        if let Some(dir) = self.vtk.as_ref().filter(|_| due(self.spec.vtk_every)) {
            write_vtk_step(dir, world).map_err(at(dir))?;
        }
        Ok(())
    }

    /// Pushes everything buffered to disk.
    pub fn flush(&mut self) -> Result<(), OutputError> {
        for table in self
            .history
            .as_mut()
            .map(|h| &mut h.0)
            .into_iter()
            .chain(self.trajectory.as_mut())
        {
            table.flush().map_err(at(table.path()))?;
        }
        Ok(())
    }
}

/// Removes VTK files an earlier run left that this run would not rewrite: all
/// of them for a fresh run, those after the checkpoint's step for a resume.
fn remove_stale_vtk(dir: &Path, step: u64, resuming: bool) -> std::io::Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for entry in entries {
        let path = entry?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let Some(written) = ["particles_", "contacts_", "walls_", "clumps_"]
            .iter()
            .find_map(|p| name.strip_prefix(p))
            .and_then(|rest| rest.strip_suffix(".vtk"))
            .and_then(|s| s.parse::<u64>().ok())
        else {
            continue;
        };
        if !resuming || written > step {
            std::fs::remove_file(&path)?;
        }
    }
    Ok(())
}

/// `trajectory.csv` rows of the current step, one per body: free spheres in
/// world order, then clumps (centre of mass, world angular velocity, total
/// contact force and torque, orientation of the principal frame). Spheres
/// carry no orientation, so theirs is the identity.
pub fn trajectory_rows(world: &World) -> impl Iterator<Item = String> + '_ {
    let (b, c) = (&world.spheres, &world.clumps);
    let (step, time) = (world.steps(), number(world.time()));
    let spheres = (0..b.len())
        .filter(move |&i| c.owner.get(i).is_none_or(|&o| o == FREE))
        .map(move |i| {
            let state = [
                b.position[i],
                b.velocity[i],
                b.angular_velocity[i],
                b.force[i],
                b.torque[i],
            ];
            (state, DQuat::IDENTITY)
        });
    let clumps = (0..c.len()).map(move |k| {
        let state = [
            c.motion.position[k],
            c.motion.velocity[k],
            c.angular_velocity(k),
            c.motion.force[k],
            c.motion.torque[k],
        ];
        (state, c.motion.orientation[k])
    });
    spheres
        .chain(clumps)
        .enumerate()
        .map(move |(id, (state, q))| {
            let mut row = format!("{step},{time},{id}");
            let numbers = state
                .iter()
                .flat_map(|v| v.to_array())
                .chain([q.w, q.x, q.y, q.z]);
            for x in numbers {
                row.push(',');
                row.push_str(&number(x));
            }
            row
        })
}

/// Writes the VTK files of step `world.steps()` into `dir` (clumps only when
/// there are some).
fn write_vtk_step(dir: &Path, world: &World) -> std::io::Result<()> {
    let step = world.steps();
    let segments = chains::segments(world);
    let ends: Vec<DVec3> = segments.iter().flat_map(|s| [s.from, s.to]).collect();
    let force: Vec<DVec3> = segments.iter().map(|s| s.force).collect();
    let mut files = vec![
        ("particles", vtk::particles(world)),
        ("contacts", vtk::contacts(step, &ends, &force)),
        ("walls", vtk::walls(world)),
    ];
    if !world.clumps.is_empty() {
        files.push(("clumps", vtk::clumps(world)));
    }
    for (name, text) in files {
        std::fs::write(dir.join(format!("{name}_{step:010}.vtk")), text)?;
    }
    Ok(())
}
