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
/// settling of stones); of its neighbour pairs and spheres near walls too.
pub const SETTLING_CONTACT_SHARE: f64 = 0.5;
/// Pairs of the neighbour lists per free sphere of a bed at rest (each
/// pair counted once): `half_track_stones` with its stones as 670 spheres
/// of their volume holds 1 472 loaded, 2.2 a sphere.
pub const BED_PAIRS_PER_SPHERE: f64 = 2.2;
/// Pairs of the neighbour lists (of members) per clump of a bed of clumps
/// at rest: `half_track_stones`' 670 stones hold 10 100 loaded, where they
/// touch at 1 704 contacts; most pairs of members of two stones that
/// touch are within the skin without touching.
pub const BED_PAIRS_PER_CLUMP: f64 = 15.0;
/// Triangles listed for a sphere near a mesh wall, on average: a sphere
/// near a face lists the two triangles of its quad, one near an edge or a
/// corner those that meet there.
pub const TRIANGLES_NEAR_A_SPHERE: f64 = 2.0;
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
                load.lists_of(&now);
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
            load.lists_of(&now);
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
    /// The plane walls present: a point of each and its normal.
    planes: Vec<(DVec3, DVec3)>,
    /// The domain's floor and horizontal extent, m.
    domain: (DVec3, DVec3),
    /// How far from a wall a sphere's centre can be and still be listed
    /// near it, on average (the mean radius and the skin), m.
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
        // a sphere is listed near a wall within its own radius and the skin
        let mean_radius = s.radius.iter().sum::<f64>() / s.len().max(1) as f64;
        Bed {
            volume: spheres + clumps,
            meshes: world
                .walls
                .iter()
                .filter(|w| !w.is_withdrawn())
                .filter_map(MeshBox::of)
                .collect(),
            planes: world
                .walls
                .iter()
                .filter(|w| !w.is_withdrawn())
                .filter_map(|w| w.plane())
                .collect(),
            domain: (world.config.domain.min, world.config.domain.max),
            reach: mean_radius + world.config.skin,
        }
    }

    /// The bed with what a stage adds.
    fn add(&mut self, added: &StageLoad) {
        self.volume += added.volume;
        self.meshes.extend(added.meshes.iter().copied());
    }

    /// `present` with the contacts, neighbour pairs and spheres near walls
    /// of a bed of it (the `newcomers` among it holding only the share of
    /// theirs they hold while they settle).
    fn load(&self, present: &Load, newcomers: Load, settling: bool) -> Load {
        let share = if settling {
            SETTLING_CONTACT_SHARE
        } else {
            1.0
        };
        let at_rest = |per_sphere: f64, per_clump: f64| {
            let of = |l: &Load| l.spheres * per_sphere + l.clumps * per_clump;
            of(present) - (1.0 - share) * of(&newcomers)
        };
        let near_meshes: f64 = self.meshes.iter().map(|m| self.share_near_mesh(m)).sum();
        let near_planes: f64 = self.planes.iter().map(|&p| self.share_near_plane(p)).sum();
        // spheres and members in place: those falling into place spend part
        // of the stage away from the walls they come to rest against
        let placed = at_rest(1.0, 0.0) + present.members - (1.0 - share) * newcomers.members;
        Load {
            contacts: at_rest(BED_CONTACTS_PER_SPHERE, BED_CONTACTS_PER_CLUMP),
            pairs: at_rest(BED_PAIRS_PER_SPHERE, BED_PAIRS_PER_CLUMP),
            mesh_pairs: placed * near_meshes * TRIANGLES_NEAR_A_SPHERE,
            near_walls: placed * (near_meshes + near_planes),
            ..*present
        }
    }

    /// The slab the bed makes, from its floor to its depth, when it has one.
    fn slab(&self) -> Option<(DVec3, DVec3)> {
        let (floor, top) = self.domain;
        let area = (top.x - floor.x) * (top.y - floor.y);
        let depth = self.volume / (BED_SOLID_FRACTION * area);
        (depth > 0.0 && area > 0.0).then(|| (floor, DVec3::new(top.x, top.y, floor.z + depth)))
    }

    /// Share of the bed's volume within reach of the plane through `point`
    /// with normal `normal`: the slab's extent along the normal against
    /// the band the reach makes about the plane (exact for a plane square
    /// to an axis, a box's faces and the floor).
    fn share_near_plane(&self, (point, normal): (DVec3, DVec3)) -> f64 {
        let Some((lo, hi)) = self.slab() else {
            return 0.0;
        };
        let (centre, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let (along, extent) = ((centre - point).dot(normal), half.dot(normal.abs()));
        if extent <= 0.0 {
            return 0.0;
        }
        let band = (along + extent).min(self.reach) - (along - extent).max(-self.reach);
        (band.max(0.0) / (2.0 * extent)).min(1.0)
    }

    /// Share of the bed's volume within reach of the faces of mesh `m`'s
    /// box: within reach of the box and not deeper inside it than the
    /// reach. A tine's box is about its surface; a container's holds the
    /// bed, of which only the layer along its faces is near a triangle.
    fn share_near_mesh(&self, m: &MeshBox) -> f64 {
        let (lo, hi) = m.bounds;
        let r = DVec3::splat(self.reach);
        let inner = (lo + r, hi - r);
        let deep = match inner.0.cmplt(inner.1).all() {
            true => self.share_in_box(inner),
            false => 0.0,
        };
        (self.share_in_box((lo - r, hi + r)) - deep).max(0.0)
    }

    /// Share of the bed's volume inside the box from `lo` to `hi`.
    fn share_in_box(&self, (lo, hi): (DVec3, DVec3)) -> f64 {
        let Some((floor, top)) = self.slab() else {
            return 0.0;
        };
        let overlap = |a: usize| {
            let inside = hi[a].min(top[a]) - lo[a].max(floor[a]);
            inside.max(0.0) / (top[a] - floor[a])
        };
        (overlap(0) * overlap(1) * overlap(2)).min(1.0)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A bed 0.5 m deep on the floor of a 1 m cube, reach 0.05 m.
    fn bed() -> Bed {
        Bed {
            volume: BED_SOLID_FRACTION * 0.5,
            meshes: Vec::new(),
            planes: Vec::new(),
            domain: (DVec3::ZERO, DVec3::ONE),
            reach: 0.05,
        }
    }

    fn mesh(lo: DVec3, hi: DVec3) -> MeshBox {
        MeshBox {
            triangles: 12,
            bounds: (lo, hi),
            speed: 0.0,
            material: 0,
        }
    }

    #[test]
    fn the_share_near_a_plane_is_the_band_its_reach_cuts_from_the_bed() {
        let bed = bed();
        let near = |point: DVec3, normal: DVec3| bed.share_near_plane((point, normal));
        // the floor: 0.05 of the bed's 0.5 m depth; a side: 0.05 of its 1 m
        assert!((near(DVec3::ZERO, DVec3::Z) - 0.1).abs() < 1e-12);
        assert!((near(DVec3::ZERO, DVec3::X) - 0.05).abs() < 1e-12);
        assert!((near(DVec3::ONE, -DVec3::Y) - 0.05).abs() < 1e-12);
        // a lid above the bed is near none of it
        assert_eq!(near(DVec3::new(0.0, 0.0, 0.9), -DVec3::Z), 0.0);
    }

    #[test]
    fn a_container_is_near_only_the_layer_of_the_bed_along_its_faces() {
        let bed = bed();
        // the cube as a mesh: all of the bed is in its box, the floor and
        // four sides within reach of 1 - 0.9 * 0.9 * 0.9 of it
        let container = bed.share_near_mesh(&mesh(DVec3::ZERO, DVec3::ONE));
        assert!(
            (container - (1.0 - 0.9 * 0.9 * 0.9)).abs() < 1e-12,
            "{container}"
        );
        // a tine-sized box dipping into the bed: its reach about it, less
        // what lies deeper inside it than the reach
        let lo = DVec3::new(0.4, 0.4, 0.3);
        let tine = bed.share_near_mesh(&mesh(lo, lo + DVec3::new(0.2, 0.2, 0.4)));
        let expected = 0.3 * 0.3 * 0.5 - 0.1 * 0.1 * 0.3;
        assert!((tine - expected).abs() < 1e-12, "{tine} against {expected}");
        // a mesh above the bed is near none of it
        let above = bed.share_near_mesh(&mesh(DVec3::splat(0.7), DVec3::splat(0.9)));
        assert_eq!(above, 0.0);
    }
}
