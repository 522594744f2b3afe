//! Running a scene's stages: what a stage takes out and adds when it
//! begins, how each step of it is driven (traffic on the sleeper, the
//! tamping cycle), where its steps are cut to read its criteria, when it
//! ends, and `stages.csv`.

use std::path::Path;

use glam::DVec3;

use super::outputs::OutputError;
use super::RunError;
use crate::dem::{Motion, World};
use crate::io::csv::number;
use crate::measure::MeasureSphere;
use crate::scene::LoadedScene;
use crate::stages::{Ending, Stage, StageKind, StageRecord, StageState, Until, UntilReading};
use crate::tamping::Tamping;

/// Name of the table of finished stages in the output folder.
pub const STAGES: &str = "stages.csv";

/// Takes out the walls that leave as stage `state.index` begins, puts in
/// what it adds (its walls, bodies and fills, the sleeper when it enters
/// then, the tines in the tamp stage) and starts its clock; returns the
/// tamping cycle when the stage is the tamp stage, and one line per clump
/// template.
pub fn enter(
    loaded: &LoadedScene,
    stage: &Stage,
    state: &mut StageState,
    world: &mut World,
) -> Result<(Option<Tamping>, Vec<String>), RunError> {
    // what leaves goes first, so that what comes in is placed without it
    for w in loaded.walls_leaving(state.index)? {
        world.withdraw_wall(w);
    }
    let (mut add, sleeper, templates) = loaded.stage_additions(state.index, world)?;
    let tamp = stage.kind == StageKind::Tamp;
    let own_walls = add.walls.len();
    // the tamping is built once: its tines go in now, its cycle drives them
    let tamping = match tamp {
        true => loaded.built_tamping()?,
        false => None,
    };
    if let Some(t) = &tamping {
        add.walls.extend(t.tines.iter().cloned());
    }
    let name = |w: usize| match w {
        w if w >= own_walls => format!("tine {}", w - own_walls),
        w if sleeper && w + 1 == own_walls => "the sleeper".to_string(),
        w => format!("its wall {} (engine wall {})", w + 1, world.walls.len() + w),
    };
    if let Some(problem) = first_overlap(world, &add.walls, name) {
        return Err(RunError::Stage {
            stage: stage.name.clone(),
            problem,
        });
    }
    let walls = world.extend(add).map_err(|error| RunError::Stage {
        stage: stage.name.clone(),
        problem: format!("what it adds does not fit the world: {error}"),
    })?;
    if sleeper {
        state.sleeper_wall = Some(walls.start + own_walls - 1);
    }
    if let Some(mu) = stage.friction {
        set_friction(loaded, stage, world, |_| mu)?;
        // a first stage's friction holds from the first step's forces on
        if world.steps() == 0 {
            world.restart_forces().map_err(|error| RunError::Stage {
                stage: stage.name.clone(),
                problem: format!("its friction: {error}"),
            })?;
        }
    }
    state.entered = true;
    state.start_step = world.steps();
    state.start_time = world.time();
    let Some(tamping) = tamping else {
        return Ok((None, templates));
    };
    let first_tine = walls.start + own_walls;
    state.first_tine = Some(first_tine);
    let sleeper = state.sleeper_wall.ok_or_else(|| RunError::Stage {
        stage: stage.name.clone(),
        problem: "the sleeper is not in the world".into(),
    })?;
    let cycle = tamping.placed_at(sleeper, first_tine, world.time());
    Ok((Some(cycle), templates))
}

/// Gives the scene's interactions back their own friction when `stage`
/// changed it.
pub fn restore_friction(
    loaded: &LoadedScene,
    stage: &Stage,
    world: &mut World,
) -> Result<(), RunError> {
    match stage.friction {
        Some(_) => set_friction(loaded, stage, world, |own| own),
        None => Ok(()),
    }
}

/// Sets each scene interaction's friction to `value(its own)`.
fn set_friction(
    loaded: &LoadedScene,
    stage: &Stage,
    world: &mut World,
    value: impl Fn(f64) -> f64,
) -> Result<(), RunError> {
    let names = loaded.scene.material_names();
    let index = |name: &String| names.iter().position(|n| n == name);
    for spec in &loaded.scene.interactions {
        if let (Some(a), Some(b)) = (index(&spec.between[0]), index(&spec.between[1])) {
            world
                .set_friction(a, b, value(spec.friction))
                .map_err(|error| RunError::Stage {
                    stage: stage.name.clone(),
                    problem: format!("its friction: {error}"),
                })?;
        }
    }
    Ok(())
}

/// Bodies may touch a wall that comes in, but not sink into it by more than
/// this share of their radius (the contact would throw them out).
const ENTRY_OVERLAP: f64 = 0.05;

/// Says which new wall cuts into a body of the world, and how deep.
fn first_overlap(
    world: &World,
    walls: &[crate::dem::Wall],
    name: impl Fn(usize) -> String,
) -> Option<String> {
    let b = &world.spheres;
    walls.iter().enumerate().find_map(|(w, wall)| {
        // a body farther than its radius from a mesh's bounds cannot touch it
        let bounds = match &wall.shape {
            crate::dem::WallShape::Mesh(m) => Some(m.world_bounds()),
            crate::dem::WallShape::Plane { .. } => None,
        };
        let near = |i: usize| {
            let (x, r) = (b.position[i], b.radius[i]);
            bounds.is_none_or(|(lo, hi)| x.clamp(lo, hi).distance_squared(x) < r * r)
        };
        let (count, deepest) = (0..b.len())
            .filter(|&i| near(i))
            .map(|i| b.radius[i] - wall.distance_to(b.position[i]))
            .zip(&b.radius)
            .filter(|(overlap, r)| *overlap > ENTRY_OVERLAP * **r)
            .fold((0, 0.0f64), |(n, d), (overlap, _)| (n + 1, d.max(overlap)));
        (count > 0).then(|| {
            format!(
                "{} cuts into {count} bodies, up to {:.1} mm deep; \
                 place it clear of the ballast (bodies may touch it, not sink {:.0} % of their radius into it)",
                name(w),
                deepest * 1e3,
                ENTRY_OVERLAP * 100.0
            )
        })
    })
}

/// Steps to run before the stage must be looked at again (a reading of its
/// criteria, the end of its traffic or of its `max_time`).
pub fn steps_to_boundary(stage: &Stage, state: &StageState, world: &World) -> u64 {
    let done = world.steps() - state.start_step;
    let dt = world.dt();
    let until_bound = |until: &Until, offset: u64| {
        let since = done - offset;
        let max = steps(until.max_time, dt);
        let check = until.check_every - since % until.check_every;
        check.min(max.saturating_sub(since).max(1))
    };
    match &stage.kind {
        StageKind::Settle(until) => until_bound(until, 0),
        StageKind::Load(traffic, until) => {
            let cycles = steps(traffic.duration(), dt);
            match until {
                _ if done < cycles => cycles - done,
                Some(until) => until_bound(until, cycles),
                None => 1,
            }
        }
        StageKind::Tamp => u64::MAX,
    }
}

/// Last step of the stage, when it is known ahead.
pub fn end_step(stage: &Stage, state: &StageState, world: &World) -> Option<u64> {
    let dt = world.dt();
    let bound = match &stage.kind {
        StageKind::Settle(until) => steps(until.max_time, dt),
        StageKind::Load(traffic, until) => {
            steps(traffic.duration(), dt) + until.as_ref().map_or(0, |u| steps(u.max_time, dt))
        }
        StageKind::Tamp => return None,
    };
    Some(state.start_step + bound)
}

/// Sets the sleeper's load for the next step of a load stage (nothing for the
/// other kinds).
pub fn drive(stage: &Stage, state: &StageState, world: &mut World) {
    let (StageKind::Load(traffic, _), Some(s)) = (&stage.kind, state.sleeper_wall) else {
        return;
    };
    if let Motion::RigidBody(mut body) = world.walls[s].motion.clone() {
        let t = world.time() + world.dt() - state.start_time;
        body.applied_force = DVec3::Z * traffic.force(t);
        world.set_wall_motion(s, Motion::RigidBody(body));
    }
}

/// What a stage's check at the world's current step found.
#[derive(Debug, Default)]
pub struct Check {
    /// How the stage ends here, if it does.
    pub ending: Option<Ending>,
    /// The criteria read here and not met yet; `None` where none were read
    /// (before `min_time`, between `check_every` steps, or a stage without
    /// criteria). A long stage's progress shows them, so that whoever waits
    /// sees how far its criteria are.
    pub unmet: Option<Vec<String>>,
}

/// How the stage ends at the world's current step, if it does, and what its
/// criteria read there.
pub fn ending(
    stage: &Stage,
    state: &StageState,
    world: &World,
    measures: &[MeasureSphere],
    cycle: Option<&Tamping>,
) -> Check {
    let done = world.steps() - state.start_step;
    let dt = world.dt();
    let settled = |until: &Until, since: u64| {
        let unmet = (since >= steps(until.min_time, dt) && since.is_multiple_of(until.check_every))
            .then(|| until.unmet(&UntilReading::of(world, measures, state.sleeper_wall)));
        let ending = if unmet.as_ref().is_some_and(Vec::is_empty) {
            Some(Ending::Criteria)
        } else if since >= steps(until.max_time, dt) {
            Some(Ending::MaxTime)
        } else {
            None
        };
        Check { ending, unmet }
    };
    match &stage.kind {
        StageKind::Settle(until) => settled(until, done),
        StageKind::Load(traffic, until) => {
            let cycles = steps(traffic.duration(), dt);
            match until {
                _ if done < cycles => Check::default(),
                Some(until) => settled(until, done - cycles),
                None => Check {
                    ending: Some(Ending::Cycle),
                    unmet: None,
                },
            }
        }
        StageKind::Tamp => Check {
            ending: cycle.is_some_and(Tamping::done).then_some(Ending::Cycle),
            unmet: None,
        },
    }
}

/// The record of a stage that ended as `ended` at the world's current step,
/// and a warning when it ended at its `max_time` with criteria unmet.
pub fn finish(
    stage: &Stage,
    state: &StageState,
    world: &World,
    measures: &[MeasureSphere],
    ended: Ending,
) -> (StageRecord, Option<String>) {
    let reading = UntilReading::of(world, measures, state.sleeper_wall);
    let until = match &stage.kind {
        StageKind::Settle(u) => Some(u),
        StageKind::Load(_, u) => u.as_ref(),
        StageKind::Tamp => None,
    };
    // a stage without criteria (a fixed duration) ends at its max_time as meant
    let unmet = until.map(|u| u.unmet(&reading)).unwrap_or_default();
    let warning = match (ended, until) {
        (Ending::MaxTime, Some(u)) if !unmet.is_empty() => Some(format!(
            "stage \"{}\" ended at its max_time ({} s) before its criteria held: {}",
            stage.name,
            u.max_time,
            unmet.join(", ")
        )),
        _ => None,
    };
    let record = StageRecord {
        name: stage.name.clone(),
        kind: stage.kind.name().into(),
        ended,
        start: (state.start_step, state.start_time),
        end: (world.steps(), world.time()),
        wall_seconds: state.wall_seconds,
        reading: reading.into(),
    };
    (record, warning)
}

/// Writes `stages.csv`: one row per finished stage.
pub fn write_stages(dir: &Path, records: &[StageRecord]) -> Result<(), RunError> {
    let mut text = String::from(
        "stage,name,kind,ended_by,start_step,start_time,end_step,end_time,wall_seconds,\
         kinetic_energy,max_speed,unbalanced_force,sleeper_unbalanced,solid_fraction\n",
    );
    for (i, r) in records.iter().enumerate() {
        let g = &r.reading;
        text += &format!(
            "{},{},{},{},{},{},{},{},{:.3},{},{},{},{},{}\n",
            i + 1,
            r.name,
            r.kind,
            r.ended.name(),
            r.start.0,
            number(r.start.1),
            r.end.0,
            number(r.end.1),
            r.wall_seconds,
            number(g.kinetic_energy),
            number(g.max_speed),
            number(g.unbalanced_force),
            number(g.sleeper_unbalanced),
            number(g.solid_fraction),
        );
    }
    let path = dir.join(STAGES);
    std::fs::write(&path, text).map_err(|source| OutputError { path, source }.into())
}

/// Steps that make up `seconds` at time step `dt`.
fn steps(seconds: f64, dt: f64) -> u64 {
    (seconds / dt).round().max(0.0) as u64
}
