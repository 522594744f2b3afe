//! What the shape study reads off a saved state (settled, compacted) and off
//! the insertion's history.

use std::path::Path;

use glam::DVec3;

use super::shapes::{GradationRun, Setup, CLEARANCE, FREQUENCY, STAGES};
use crate::dem::World;
use crate::io::csv::ReadTable;
use crate::measure::contacts::census;
use crate::measure::{ClumpFractions, MeasureSphere};
use crate::run::checkpoint;
use crate::stages::Ending;

/// What a state of the bed reads.
#[derive(Debug, Clone, PartialEq)]
pub struct StateMetrics {
    /// Top of the highest sphere, m.
    pub bed_height: f64,
    /// The measurement sphere it was read in.
    pub sphere: MeasureSphere,
    /// Solid fraction in it, clumps counted by their stones' volume, by
    /// their members' union and by their members summed
    /// ([`MeasureSphere::clump_fractions`]; all three equal for spheres).
    pub solid: ClumpFractions,
    /// Coordination number in it (distinct neighbours and walls per body).
    pub coordination: f64,
    /// Sphere contacts per body in it (a clump's member contacts each
    /// counted, as PFC3D's pebble contacts are).
    pub contact_coordination: f64,
    /// Contacts between bodies, whole assembly.
    pub body_contacts: usize,
    /// Contacts of bodies with walls, whole assembly.
    pub wall_contacts: usize,
    /// Magnitude of every sphere–sphere contact force, N.
    pub forces: Vec<f64>,
}

/// Measurement spheres stay this many mean diameters clear of the walls,
/// the floor and the surface.
const CLEAR_DIAMETERS: f64 = 1.5;

/// Mean particle diameter of the study's gradations, m.
const MEAN_DIAMETER: f64 = 0.04;

impl StateMetrics {
    /// Contacts of bodies with bodies and with walls, whole assembly.
    pub fn contacts(&self) -> usize {
        self.body_contacts + self.wall_contacts
    }

    /// Reads `world` in a container of `setup`'s radius: one measurement
    /// sphere in the middle of the bed, as large as stays clear of its bounds.
    pub fn of(world: &World, setup: &Setup) -> StateMetrics {
        let bed_height = super::shapes::heap_top(world);
        let radius = (setup.radius.min(0.5 * bed_height) - CLEAR_DIAMETERS * MEAN_DIAMETER)
            .max(MEAN_DIAMETER);
        let sphere = MeasureSphere {
            center: DVec3::new(0.0, 0.0, 0.5 * bed_height),
            radius,
        };
        let sample = sphere.sample(world);
        let (body_contacts, wall_contacts) = census(world);
        StateMetrics {
            bed_height,
            sphere,
            solid: sphere.clump_fractions(world),
            coordination: sample.coordination,
            contact_coordination: sample.contact_coordination,
            body_contacts,
            wall_contacts,
            forces: world
                .pair_contacts()
                .map(|(_, _, f, _)| f.length())
                .collect(),
        }
    }
}

/// A stage of the study that finished: what it took, and how it ended (a
/// compacted figure read where the bed still creeps is not the one read
/// where it has come to rest).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinishedStage {
    /// Wall-clock seconds it took.
    pub wall_seconds: f64,
    /// Simulated seconds it ran.
    pub sim_seconds: f64,
    /// By its criteria, or at its `max_time` before they held.
    pub by: Ending,
    /// Mean unbalanced force over mean contact force at its end.
    pub unbalanced_force: f64,
}

/// Everything the report needs about one gradation, as far as its stages
/// finished (a full-scale clump gradation runs for days, so a report of the
/// stages done so far is worth having).
#[derive(Debug, Clone, PartialEq)]
pub struct GradationResult {
    /// Where it ran.
    pub run: GradationRun,
    /// Bodies (spheres or clumps).
    pub bodies: usize,
    /// Spheres in the engine (clump members included).
    pub spheres: usize,
    /// Time step, s.
    pub dt: f64,
    /// The insert stage's time step, s, once it finished: the engine's limit
    /// on how far a wall moves per step cuts it below `dt` for a fast tine.
    pub insert_dt: Option<f64>,
    /// After settling.
    pub settled: StateMetrics,
    /// After compaction, once it finished.
    pub compacted: Option<StateMetrics>,
    /// Insertion, once it finished: depth below the compacted surface (m),
    /// vertical force on the tine (N, upward positive), and that force
    /// averaged over one twist period.
    pub insertion: Option<Vec<(f64, f64, f64)>>,
    /// The stages that finished, in order.
    pub stages: Vec<FinishedStage>,
}

impl GradationResult {
    /// Reads what `run` left: the stages that finished, in order; None
    /// before settling finished.
    pub fn read(run: &GradationRun, setup: &Setup) -> Result<Option<GradationResult>, String> {
        let mut stages = Vec::new();
        let mut worlds = Vec::new();
        for (k, name) in STAGES.iter().enumerate() {
            let path = run.checkpoint(k);
            if !path.exists() {
                break;
            }
            let c = checkpoint::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            let record = c
                .stage
                .as_ref()
                .and_then(|s| s.records.iter().rev().find(|r| r.name == *name))
                .ok_or_else(|| format!("{}: no record of stage {name}", path.display()))?;
            stages.push(FinishedStage {
                wall_seconds: record.wall_seconds,
                sim_seconds: record.end.1 - record.start.1,
                by: record.ended,
                unbalanced_force: record.reading.unbalanced_force,
            });
            worlds.push(c.world);
        }
        let Some(settled) = worlds.first() else {
            return Ok(None);
        };
        let insertion = match worlds.get(2) {
            Some(w) => Some(insertion(&run.stage_dir(2).join("history.csv"), w.dt())?),
            None => None,
        };
        Ok(Some(GradationResult {
            run: run.clone(),
            bodies: settled.body_count(),
            spheres: settled.spheres.len(),
            dt: settled.dt(),
            insert_dt: worlds.get(2).map(|w| w.dt()),
            settled: StateMetrics::of(settled, setup),
            compacted: worlds.get(1).map(|w| StateMetrics::of(w, setup)),
            insertion,
            stages,
        }))
    }

    /// Whether every stage finished.
    pub fn is_complete(&self) -> bool {
        self.stages.len() == STAGES.len()
    }
}

/// The insertion curve from a history with `tine_dz` and `tine_fz` columns:
/// depth below where the tip came in, less the clearance it came in with.
fn insertion(history: &Path, dt: f64) -> Result<Vec<(f64, f64, f64)>, String> {
    let table = ReadTable::read(history)?;
    let (step, dz, fz) = (
        table.column("step")?,
        table.column("tine_dz")?,
        table.column("tine_fz")?,
    );
    let rows: Vec<(f64, f64, f64)> = (0..table.len())
        .filter_map(|r| {
            let value = |c: usize| table.number(r, c);
            Some((value(step)?, -value(dz)?, value(fz)?))
        })
        .collect();
    let spacing = match rows.as_slice() {
        [a, b, ..] => (b.0 - a.0) * dt,
        _ => dt,
    };
    let half = ((0.5 / FREQUENCY) / spacing).round() as usize;
    let forces: Vec<f64> = rows.iter().map(|r| r.2).collect();
    let averaged = moving_average(&forces, half);
    Ok(rows
        .iter()
        .zip(averaged)
        .map(|(r, a)| (r.1 - CLEARANCE, r.2, a))
        .collect())
}

/// Work of the raw vertical tine force over the insertion depth, J: the
/// trapezoid rule over the history's samples of an `insertion` curve. It is
/// what the insertion drive spends against the bed (the twist's own work is
/// not in it), the thesis' reason to compare resistance: the machine's power.
pub fn work_over_depth(curve: &[(f64, f64, f64)]) -> f64 {
    curve
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum()
}

/// Centred moving average over `2 half + 1` values (fewer at the ends).
pub fn moving_average(values: &[f64], half: usize) -> Vec<f64> {
    (0..values.len())
        .map(|i| {
            let window = &values[i.saturating_sub(half)..(i + half + 1).min(values.len())];
            window.iter().sum::<f64>() / window.len() as f64
        })
        .collect()
}

/// Shares of contact forces by f / ⟨f⟩ in bins of `width` up to `max`
/// (the last bin takes the rest): (bin start, share).
pub fn force_distribution(forces: &[f64], width: f64, max: f64) -> Vec<(f64, f64)> {
    let bins = (max / width).round() as usize;
    let mut counts = vec![0usize; bins];
    let mean = forces.iter().sum::<f64>() / forces.len().max(1) as f64;
    for f in forces {
        let bin = ((f / mean.max(f64::MIN_POSITIVE)) / width) as usize;
        counts[bin.min(bins - 1)] += 1;
    }
    counts
        .iter()
        .enumerate()
        .map(|(i, &n)| (i as f64 * width, n as f64 / forces.len().max(1) as f64))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_is_centred_and_shrinks_at_the_ends() {
        let v = [0.0, 3.0, 6.0, 9.0];
        assert_eq!(moving_average(&v, 1), vec![1.5, 3.0, 6.0, 7.5]);
        assert_eq!(moving_average(&v, 0), v.to_vec());
    }

    #[test]
    fn work_of_a_force_growing_with_depth_is_its_triangle() {
        // F = 3 N/m · d from 0 to 2 m at uneven samples: k D² / 2 = 6 J,
        // exact for the trapezoid rule; rows above the surface add nothing
        let curve: Vec<(f64, f64, f64)> = [-0.1, 0.0, 0.3, 0.5, 1.2, 2.0]
            .iter()
            .map(|&d: &f64| (d, 3.0 * d.max(0.0), f64::NAN))
            .collect();
        assert!((work_over_depth(&curve) - 6.0).abs() < 1e-12);
        assert_eq!(work_over_depth(&curve[..1]), 0.0);
    }

    #[test]
    fn force_shares_sum_to_one_and_fall_in_their_bins() {
        let d = force_distribution(&[1.0, 1.0, 2.0, 8.0], 0.5, 3.0);
        // mean 3: 1/3, 1/3, 2/3 and 8/3 of the mean
        assert_eq!(d.len(), 6);
        assert_eq!(d[0], (0.0, 0.5));
        assert_eq!(d[1], (0.5, 0.25));
        assert_eq!(d[5], (2.5, 0.25));
        assert!((d.iter().map(|b| b.1).sum::<f64>() - 1.0).abs() < 1e-12);
    }
}
