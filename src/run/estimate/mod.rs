//! What a run will cost, said before it runs (`--estimate`, and at the
//! start of every run): the steps of each stage from its time step and its
//! end (criteria give a range from `min_time` to `max_time`), what each step
//! works on (the bodies each stage brings in, counted without placing them,
//! and the contacts a bed of them holds), and the seconds a step of that
//! costs on this machine (`model.rs`, rescaled by `probe.rs`).

pub mod model;
pub mod probe;

use std::fmt;

pub use model::{CostModel, Load, FITTED, TERM_NAMES};
pub use probe::Machine;

use crate::dem::clump::rigid::FREE;
use crate::dem::World;
use std::f64::consts::PI;

use glam::DVec3;

use crate::scene::build::{MeshBox, StageLoad};
use crate::scene::{LoadedScene, SceneError};
use crate::stages::{Stage, StageKind, StageState};
use crate::tamping::span::Span;
use crate::tamping::Tamping;

/// Touching contacts per free sphere of a bed at rest (pairs count half to
/// each sphere, wall contacts whole): `half_track_small`'s bed holds 845
/// for its 470 settled and 1265 for 670 loaded, `settle_box`'s box 873 for
/// 400; a tamped bed fewer (963 for 670 on average over the cycle).
pub const BED_CONTACTS_PER_SPHERE: f64 = 1.8;
/// Touching contacts (of members) per clump of a bed of clumps at rest: the
/// shape study's assorted stones at scale 0.03 hold 349 for 129 clumps
/// settled and 433 compacted. Irregular stones touch their neighbours at
/// few points, so a clump's contacts do not grow with its members.
pub const BED_CONTACTS_PER_CLUMP: f64 = 3.0;
/// Share of a bed's contacts that bodies falling into place in a stage hold
/// on average over it (0.51 in `settle_box`, 0.56 in the shape study's
/// settling of stones).
pub const SETTLING_CONTACT_SHARE: f64 = 0.5;
/// Solid fraction of the bed the estimate lays out to find the spheres near
/// each mesh wall: a poured and settled bed of stones or spheres.
pub const BED_SOLID_FRACTION: f64 = 0.6;

/// How far from its `min_time` towards its `max_time` a stage that ends by
/// its criteria likely ends: `half_track_small`'s stages ended at 0.70,
/// 0.66, 1 (its `max_time`) and 0.03 of the way, the shape study's settling
/// of stones at 0.08.
pub const LIKELY_CRITERIA_SHARE: f64 = 0.5;

/// One stage (or the whole of a scene without stages) as the estimate sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct StageEstimate {
    /// The stage's name (`run` without stages).
    pub name: String,
    /// Simulated seconds left in it.
    pub time: Span,
    /// Steps left in it.
    pub steps: Span,
    /// Its time step, s: the run's, or shorter where a wall it brings in
    /// moves fast enough to set it (tines).
    pub dt: f64,
    /// What a step works on, on average over it.
    pub load: Load,
    /// Wall-clock seconds.
    pub seconds: Span,
    /// The term of the cost model that costs most, and its share of a step.
    pub dominant: (&'static str, f64),
}

/// The estimate of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Stages still to run.
    pub stages: Vec<StageEstimate>,
    /// Wall-clock seconds building or reading the world took (part of the total).
    pub setup_seconds: f64,
    /// Wall-clock seconds of the whole run.
    pub total: Span,
    /// Time step, s.
    pub dt: f64,
    /// What limits the critical time step, in words.
    pub limit: String,
    /// This machine and build, as the probe timed them.
    pub machine: Machine,
}

/// Where a run starts from, as the estimate needs it.
pub struct Planned<'a> {
    /// The scene.
    pub loaded: &'a LoadedScene,
    /// Its stages.
    pub stages: &'a [Stage],
    /// The world the run starts from.
    pub world: &'a World,
    /// Where a staged run is.
    pub stage: Option<&'a StageState>,
    /// The tamping cycle of a scene without stages.
    pub cycle: Option<&'a Tamping>,
    /// The stage the run stops after.
    pub last_stage: usize,
    /// The step the run ends at, when it is known.
    pub end_step: Option<u64>,
    /// Wall-clock seconds the world took to build or read.
    pub setup_seconds: f64,
}

/// The estimate of the run that starts from `from`, on `machine`.
pub fn estimate(from: &Planned, machine: Machine) -> Result<Estimate, SceneError> {
    let world = from.world;
    let dt = world.dt();
    let now = Load::of(world);
    let bed = Bed::of(world);
    let rows = match from.stage {
        None => {
            // a scene without stages is taken as bodies falling into place
            let mut load = bed.load(&now, now, true);
            if world.steps() > 0 {
                load.contacts = now.contacts;
                load.mesh_pairs = now.mesh_pairs;
            }
            vec![("run".to_string(), run_span(from), load, dt)]
        }
        Some(state) => staged_rows(from, state, now, bed)?,
    };
    let mut left = from.end_step.map_or(f64::INFINITY, |end| {
        end.saturating_sub(world.steps()) as f64
    });
    let stages: Vec<StageEstimate> = rows
        .into_iter()
        .map(|(name, time, load, dt)| {
            let steps = Span {
                low: (time.low / dt).min(left),
                likely: (time.likely / dt).min(left),
                high: (time.high / dt).min(left),
            };
            left -= steps.high;
            left = left.max(0.0);
            let parts = FITTED.parts_on(&load, &machine);
            let one: f64 = parts.iter().sum();
            let per_step = machine.on_threads(one, load.spheres + load.members);
            let (i, most) =
                parts.iter().enumerate().fold(
                    (0, 0.0),
                    |best, (i, &p)| if p > best.1 { (i, p) } else { best },
                );
            StageEstimate {
                name,
                time,
                seconds: Span {
                    low: steps.low * per_step,
                    likely: steps.likely * per_step,
                    high: steps.high * per_step,
                },
                steps,
                dt,
                load,
                dominant: (TERM_NAMES[i], most / one),
            }
        })
        .collect();
    let total = stages
        .iter()
        .fold(Span::exactly(from.setup_seconds), |sum, s| sum + s.seconds);
    Ok(Estimate {
        stages,
        setup_seconds: from.setup_seconds,
        total,
        dt,
        limit: world.critical().limit.clone(),
        machine,
    })
}

/// Simulated time left in a scene without stages: to its end, or to the end
/// of its tamping cycle when that comes first.
fn run_span(from: &Planned) -> Span {
    let world = from.world;
    let to_end = from.end_step.map_or(0.0, |end| {
        end.saturating_sub(world.steps()) as f64 * world.dt()
    });
    let Some(cycle) = from.cycle.filter(|c| !c.done()) else {
        return Span::exactly(to_end);
    };
    // from now: the wait for the cycle, or less what of it has run
    let now = world.time() - cycle.start_time;
    let span = crate::tamping::span::cycle_span(&cycle.inputs, &cycle.tines);
    let left = |t: f64| (t - now).clamp(0.0, to_end);
    Span {
        low: left(span.low),
        likely: left(span.likely),
        high: left(span.high),
    }
}

/// One row per stage still to run: its name, simulated time left, load
/// and time step.
fn staged_rows(
    from: &Planned,
    state: &StageState,
    now: Load,
    mut bed: Bed,
) -> Result<Vec<(String, Span, Load, f64)>, SceneError> {
    let loads = from.loaded.stage_loads()?;
    let mut present = now;
    // the step never grows once a stage has cut it: it is chosen again only
    // when a stage brings walls or bodies in, and one that moved fast has not
    // left by then
    let mut dt = from.world.dt();
    let mut rows = Vec::new();
    let last = from.last_stage.min(from.stages.len() - 1);
    for (index, (stage, stage_load)) in from.stages.iter().zip(&loads).enumerate() {
        if index < state.index || index > last {
            continue;
        }
        let fresh = index == 0 && from.world.steps() == 0;
        let entered = index == state.index && state.entered;
        let nothing = StageLoad::default();
        let added = if entered || index == 0 {
            &nothing
        } else {
            stage_load
        };
        bed.add(added);
        for mesh in &added.meshes {
            dt = dt.min(from.world.time_step_with_wall_at(mesh.material, mesh.speed));
        }
        let before = present;
        present = with(present, added);
        let newcomers = if fresh {
            before
        } else {
            with(Load::default(), added)
        };
        let settling = matches!(stage.kind, StageKind::Settle(_));
        let mut load = bed.load(&present, newcomers, settling);
        if entered && from.world.steps() > state.start_step {
            // a stage under way has its contacts and its neighbours already
            load.contacts = now.contacts;
            load.mesh_pairs = now.mesh_pairs;
        }
        let mut time = stage_span(from, stage)?;
        if entered {
            let done = from.world.time() - state.start_time;
            time = Span {
                low: (time.low - done).max(0.0),
                likely: (time.likely - done).max(0.0),
                high: (time.high - done).max(0.0),
            };
        }
        rows.push((stage.name.clone(), time, load, dt));
    }
    Ok(rows)
}

/// `load` with what a stage adds.
fn with(load: Load, added: &StageLoad) -> Load {
    Load {
        spheres: load.spheres + added.spheres as f64,
        members: load.members + added.members as f64,
        clumps: load.clumps + added.clumps as f64,
        triangles: load.triangles + added.meshes.iter().map(|m| m.triangles).sum::<usize>() as f64,
        ..load
    }
}

/// The bed the bodies make once they are in, as the estimate lays it out
/// before they are placed: a slab of [`BED_SOLID_FRACTION`] on the floor of
/// the domain (gravity along −z), as deep as their solid volume makes it,
/// its spheres spread evenly through it.
struct Bed {
    /// Solid volume of the bodies, m³.
    volume: f64,
    /// The mesh walls present.
    meshes: Vec<MeshBox>,
    /// The domain's floor and horizontal extent, m.
    domain: (DVec3, DVec3),
    /// How far from a mesh's box a sphere's centre can be and still be
    /// tested against its triangles, m.
    reach: f64,
}

impl Bed {
    /// The bed of what `world` holds now.
    fn of(world: &World) -> Bed {
        let s = &world.spheres;
        let density = |i: usize| world.materials[usize::from(s.material[i])].density;
        let owner = &world.clumps.owner;
        let free = (0..s.len()).filter(|&i| owner.get(i).is_none_or(|&o| o == FREE));
        let spheres: f64 = free.map(|i| 4.0 / 3.0 * PI * s.radius[i].powi(3)).sum();
        let clumps: f64 = (0..world.clumps.len())
            .map(|c| world.clumps.mass[c] / density(world.clumps.members(c).start))
            .sum();
        let largest = s.radius.iter().copied().fold(0.0, f64::max);
        Bed {
            volume: spheres + clumps,
            meshes: world
                .walls
                .iter()
                .filter(|w| !w.is_withdrawn())
                .filter_map(MeshBox::of)
                .collect(),
            domain: (world.config.domain.min, world.config.domain.max),
            reach: largest + world.config.skin,
        }
    }

    /// The bed with what a stage adds.
    fn add(&mut self, added: &StageLoad) {
        self.volume += added.volume;
        self.meshes.extend(added.meshes.iter().copied());
    }

    /// `present` with the contacts of a bed of it (the `newcomers` among it
    /// holding only the share of theirs they hold while they settle) and
    /// the spheres near each mesh wall.
    fn load(&self, present: &Load, newcomers: Load, settling: bool) -> Load {
        let contacts =
            |l: &Load| l.spheres * BED_CONTACTS_PER_SPHERE + l.clumps * BED_CONTACTS_PER_CLUMP;
        let share = if settling {
            SETTLING_CONTACT_SHARE
        } else {
            1.0
        };
        let spheres = present.spheres + present.members;
        Load {
            contacts: contacts(present) - (1.0 - share) * contacts(&newcomers),
            mesh_pairs: self
                .meshes
                .iter()
                .map(|m| m.triangles as f64 * spheres * self.share_near(m))
                .sum(),
            ..*present
        }
    }

    /// Share of the bed's volume within reach of mesh `m`'s box.
    fn share_near(&self, m: &MeshBox) -> f64 {
        let (floor, top) = self.domain;
        let area = (top.x - floor.x) * (top.y - floor.y);
        let depth = self.volume / (BED_SOLID_FRACTION * area);
        if depth <= 0.0 || area <= 0.0 {
            return 0.0;
        }
        let (lo, hi) = m.bounds;
        let overlap = |a: f64, b: f64, c: f64, d: f64| (b.min(d) - a.max(c)).max(0.0);
        let r = self.reach;
        let x = overlap(lo.x - r, hi.x + r, floor.x, top.x);
        let y = overlap(lo.y - r, hi.y + r, floor.y, top.y);
        let z = overlap(lo.z - r, hi.z + r, floor.z, floor.z + depth);
        (x * y * z / (area * depth)).min(1.0)
    }
}

/// Simulated time stage `stage` runs, from its start.
fn stage_span(from: &Planned, stage: &Stage) -> Result<Span, SceneError> {
    let until = |u: &crate::stages::Until| Span {
        low: u.min_time,
        likely: u.min_time + LIKELY_CRITERIA_SHARE * (u.max_time - u.min_time),
        high: u.max_time,
    };
    Ok(match &stage.kind {
        StageKind::Settle(u) => until(u),
        StageKind::Load(traffic, u) => {
            Span::exactly(traffic.duration()) + u.as_ref().map_or(Span::exactly(0.0), until)
        }
        StageKind::Tamp => from
            .loaded
            .built_tamping()?
            .map_or(Span::exactly(0.0), |t| t.span()),
    })
}

/// Seconds as hours and minutes, minutes and seconds, or seconds.
pub fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0);
    if s >= 3600.0 {
        let m = (s / 60.0).round() as u64;
        format!("{} h {:02} min", m / 60, m % 60)
    } else if s >= 60.0 {
        let t = s.round() as u64;
        format!("{} min {:02} s", t / 60, t % 60)
    } else {
        format!("{s:.1} s")
    }
}

/// The line that gives the wall time of a whole run, sweep or study:
/// `estimated wall time: N s (…)`.
pub fn wall_time(total: Span) -> String {
    format!(
        "estimated wall time: {:.0} s ({})",
        total.likely,
        likely_and_range(total)
    )
}

/// The likely wall time of `span`, and its range when it has one.
fn likely_and_range(span: Span) -> String {
    let likely = duration(span.likely);
    if span.high - span.low <= 1e-9 * span.high.max(1.0) {
        return likely;
    }
    format!(
        "{likely} likely, {} to {}",
        duration(span.low),
        duration(span.high)
    )
}

impl fmt::Display for Estimate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let m = &self.machine;
        writeln!(
            f,
            "estimate: time step {:.3e} s (critical limited by {}); this machine steps the cost probe in {:.3} ms on 1 thread, {:.3} ms on {} ({:.2}x faster)",
            self.dt,
            self.limit,
            m.one_thread * 1e3,
            m.all_threads * 1e3,
            m.threads,
            m.speedup()
        )?;
        writeln!(f, "  building the world: {}", duration(self.setup_seconds))?;
        for s in &self.stages {
            let l = &s.load;
            let bodies = match (l.spheres, l.clumps) {
                (n, 0.0) => format!("{n:.0} spheres"),
                (0.0, c) => format!("{c:.0} clumps of {:.0} spheres", l.members),
                (n, c) => format!(
                    "{n:.0} spheres and {c:.0} clumps of {:.0} spheres",
                    l.members
                ),
            };
            let time = if s.time.high - s.time.low <= 1e-9 {
                format!("{:.3} s", s.time.likely)
            } else {
                format!(
                    "{:.3} s likely, {:.3} to {:.3} s",
                    s.time.likely, s.time.low, s.time.high
                )
            };
            let step = match s.dt < self.dt * (1.0 - 1e-9) {
                true => format!(
                    " at a time step of {:.3e} s (the fastest wall it brings in sets it)",
                    s.dt
                ),
                false => String::new(),
            };
            writeln!(
                f,
                "  {}: {:.0} steps{step} ({time} simulated): {}; {bodies}, about {:.0} contacts, {:.0} wall triangles; most of a step goes to {} ({:.0} %)",
                s.name,
                s.steps.likely,
                likely_and_range(s.seconds),
                l.contacts,
                l.triangles,
                s.dominant.0,
                100.0 * s.dominant.1
            )?;
        }
        write!(f, "{}", wall_time(self.total))
    }
}
