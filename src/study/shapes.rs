//! The thesis' shape study (chapter 4, `TAMPING.md`): 4300 particles of each
//! of four gradations settle in a cylinder, are compacted under a 25 kg lid
//! with friction off, then a tine twisting at 45 Hz about its vertical axis is
//! pushed 0.5 m into them at 0.5 m/s.
//!
//! Each gradation is an ordinary staged scene (settle, compact, insert),
//! written with the files it uses into its own folder so that it can be
//! rerun or changed with `ballast run`. The lid and the tine are placed from
//! the state before them (the heap's top, then the lid's height), so each
//! stage is a run `--from` the last one's checkpoint, as a parameter study
//! would do it.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use crate::dem::World;
use crate::run::checkpoint;
use crate::run::estimate::{Estimate, Machine};
use crate::run::{self, End, Outcome, Progress, RunOptions};
use crate::scene::{examples, LoadedScene, SceneSource};
use crate::tamping::tine::TineDesign;

/// Particles per gradation at full scale.
pub const PARTICLES: usize = 4300;

/// The stages of every gradation's scene, in order.
pub const STAGES: [&str; 3] = ["settle", "compact", "insert"];

/// The settle and compact stages end once the mean unbalanced force is at
/// most this share of the mean contact force (or at their `max_time`).
pub const UNBALANCED_RATIO: f64 = 0.01;

/// Longest the compact stage runs, simulated s.
pub const COMPACT_MAX_TIME: f64 = 1.5;

/// Steps between two readings of the settle and compact stages' criteria.
pub const CRITERIA_EVERY: u64 = 500;

/// How a gradation's particles are made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Spheres.
    Spheres,
    /// Clumps of these library stones, used in turn.
    Clumps(&'static [&'static str]),
}

/// One of the study's gradations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gradation {
    /// Folder and key name.
    pub name: &'static str,
    /// Name in the report.
    pub label: &'static str,
    /// Spheres or clumps.
    pub shape: Shape,
    /// The fill's `gradation = { ... }` value.
    pub sizes: &'static str,
    /// Hours PFC3D took in the thesis (Table 4.2): settle, compact, insert.
    pub thesis_hours: [f64; 3],
}

/// Sizes (diameters, m) of the thesis' assorted gradations: 10 % Gaussian in
/// 20–36 mm, 80 % in 36–44 mm, 10 % in 44–70 mm. The thesis calls them radii,
/// but a 70 mm radius would be far beyond its 40 mm identical spheres.
const ASSORTED: &str = r#"{ kind = "gaussian", bands = [{ fraction = 0.1, min = 0.020, max = 0.036 }, { fraction = 0.8, min = 0.036, max = 0.044 }, { fraction = 0.1, min = 0.044, max = 0.070 }] }"#;

const IDENTICAL: &str = r#"{ kind = "fixed", diameter = 0.040 }"#;

/// A fill sizes a stone by its sieve size; the thesis' clumps are "roughly the
/// same size as a sphere with 40 mm diameter", so these sieve sizes give the
/// stones the volume of the spheres: s01's sieve size is 0.880 of its
/// volume-equivalent diameter (`assets/stones/index.toml`), the 17 stones'
/// 0.928 on average.
const IDENTICAL_STONE: &str = r#"{ kind = "fixed", diameter = 0.0352 }"#;
const ASSORTED_STONES: &str = r#"{ kind = "gaussian", bands = [{ fraction = 0.1, min = 0.0186, max = 0.0334 }, { fraction = 0.8, min = 0.0334, max = 0.0408 }, { fraction = 0.1, min = 0.0408, max = 0.0650 }] }"#;

/// The 17 library stones of the assorted irregular gradation.
const STONES: [&str; 17] = [
    "s01", "s02", "s03", "s04", "s05", "s06", "s07", "s08", "s09", "s10", "s11", "s12", "s13",
    "s14", "s15", "s16", "s17",
];

/// The four gradations, in the thesis' order.
pub const GRADATIONS: [Gradation; 4] = [
    Gradation {
        name: "identical_spheres",
        label: "identical spheres",
        shape: Shape::Spheres,
        sizes: IDENTICAL,
        thesis_hours: [6.0, 33.0, 2.0],
    },
    Gradation {
        name: "assorted_spheres",
        label: "assorted spheres",
        shape: Shape::Spheres,
        sizes: ASSORTED,
        thesis_hours: [8.0, 47.0, 3.0],
    },
    Gradation {
        name: "identical_irregular",
        label: "identical irregular",
        shape: Shape::Clumps(&["s01"]),
        sizes: IDENTICAL_STONE,
        thesis_hours: [52.0, 132.0, 7.0],
    },
    Gradation {
        name: "assorted_irregular",
        label: "assorted irregular",
        shape: Shape::Clumps(&STONES),
        sizes: ASSORTED_STONES,
        thesis_hours: [81.0, 179.0, 9.0],
    },
];

/// The study's geometry and loads at a scale (1 = the thesis' 4300
/// particles). Particles keep their size; lengths scale with the cube root of
/// the particle count, the lid's mass with its area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setup {
    /// Particles.
    pub count: usize,
    /// Container radius, m.
    pub radius: f64,
    /// Lid mass, kg.
    pub lid_mass: f64,
    /// Insertion depth below the compacted surface, m.
    pub depth: f64,
}

/// Insertion speed, m/s.
pub const INSERT_SPEED: f64 = 0.5;
/// Tine twist frequency, Hz.
pub const FREQUENCY: f64 = 45.0;
/// Tine twist amplitude, rad: the 65 mm blade's edges swing ±3 mm.
pub const TWIST: f64 = 0.09;
/// Gap left between the heap and the lid or the tine tip when they come in, m.
pub const CLEARANCE: f64 = 0.003;
/// The tine stops at least this far above the floor, m: three 40 mm
/// diameters, about what the thesis' 0.5 m leaves under it in a 4300-particle
/// bed. A reduced bed is shallower than its scaled depth allows for this, as
/// its particles keep their size; closer, a particle is crushed between the
/// tip and the floor.
const FLOOR_CLEARANCE: f64 = 0.12;
/// Shallowest insertion worth reporting, m (two diameters).
const MIN_DEPTH: f64 = 0.08;
/// Steps between a stage's checkpoints, so that `--resume` after a crash or
/// a kill loses no more: 5 to 10 minutes of a full-scale clump stage on two
/// cores (100 to 180 steps/s).
const CHECKPOINT_EVERY: u64 = 50_000;

impl Setup {
    /// The setup at `scale` (0 < scale ≤ 1).
    pub fn at(scale: f64) -> Result<Setup, String> {
        if !(scale > 0.0 && scale <= 1.0) {
            return Err(format!(
                "--scale {scale}: allowed: 0 < scale <= 1 (of the thesis' {PARTICLES} particles)"
            ));
        }
        let count = (PARTICLES as f64 * scale).round() as usize;
        if count < 30 {
            return Err(format!(
                "--scale {scale}: {count} particles are too few for a bed; allowed: scale >= {:.4}",
                30.0 / PARTICLES as f64
            ));
        }
        let length = scale.cbrt();
        Ok(Setup {
            count,
            radius: 0.35 * length,
            lid_mass: 25.0 * length * length,
            depth: 0.5 * length,
        })
    }

    /// Height of the fill region, m: loose enough for random placement to
    /// find room (it jams near 0.34 of 41.6 mm spheres' volume for the s01
    /// clumps, checked member by member), no taller, as the fall from the top
    /// is most of what settling costs.
    fn fill_height(&self) -> f64 {
        let loose = 0.25;
        let volume = self.count as f64 * std::f64::consts::PI / 6.0 * 0.0416f64.powi(3);
        volume / (loose * std::f64::consts::PI * (self.radius - 0.01).powi(2))
    }
}

/// Where the lid and the tine go, once the state before them is known
/// (until then, above the container).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LidAndTine {
    /// Lid height, m.
    pub lid: Option<f64>,
    /// Tine tip height, m.
    pub tip: Option<f64>,
    /// Insertion depth, m (the setup's, less where the bed is too shallow for it).
    pub depth: Option<f64>,
}

/// The scene text of `g` at `setup`; `place` puts the lid and the tine.
pub fn scene_text(g: &Gradation, setup: &Setup, place: LidAndTine) -> String {
    let fill_top = setup.fill_height();
    let r = setup.radius;
    let wall_top = fill_top + 0.1;
    let fall = (2.0 * fill_top / 9.81).sqrt();
    let insert_time = (place.depth.unwrap_or(setup.depth) + CLEARANCE) / INSERT_SPEED;
    let tine_length = setup.depth + 0.15;
    let clump_keys = match g.shape {
        Shape::Spheres => String::new(),
        Shape::Clumps(stones) => {
            let list: Vec<String> = stones
                .iter()
                .map(|s| format!("\"stones/{s}.stl\""))
                .collect();
            format!(
                "shape = \"clump\"\nstones = [{}]\nscale = 0.001\nmin_radius_ratio = 0.4\nsmoothness = 120.0\n",
                list.join(", ")
            )
        }
    };
    format!(
        r#"# Shape study (thesis chapter 4): {label}, {count} particles.
# Written by `ballast study shapes`; the lid and the tine were placed from
# the state before them (01_settle.ckpt, 02_compact.ckpt).

[simulation]
dt = "auto"
seed = 4300

[domain]
min = [{lo}, {lo}, -0.05]
max = [{hi}, {hi}, {top}]

# Table 4.1: basalt for the particles and every wall, Hertz, damping 0.6
[[materials]]
name = "basalt"
density = 2750.0
youngs_modulus = 50e9
poisson = 0.2

[[interactions]]
between = ["basalt", "basalt"]
model = "hertz"
friction = 0.6
damping_normal = 0.6
damping_shear = 0.6

[[fills]]
material = "basalt"
{clump_keys}region = {{ kind = "cylinder", center = [0.0, 0.0, 0.0], radius = {fill_r}, height = {fill_top} }}
gradation = {sizes}
count = {count}
velocity = [0.0, 0.0, -1.0]

[[walls]]                  # floor
kind = "plane"
material = "basalt"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]

[[walls]]                  # container
kind = "cylinder"
material = "basalt"
center = [0.0, 0.0, 0.0]
radius = {r}
height = {wall_top}
segments = 64

[[walls]]                  # 25 kg static load on the heap (scaled with its area)
kind = "plane"
name = "lid"
material = "basalt"
point = [0.0, 0.0, {lid}]
normal = [0.0, 0.0, -1.0]
stage = "compact"
motion = {{ kind = "rigid_body", mass = {lid_mass}, free_axes = [false, false, true] }}

[[walls]]                  # flat tine, twisting about its shaft axis
kind = "mesh"
name = "tine"
material = "basalt"
stl = "tine.stl"
scale = 0.001
position = [0.0, 0.0, {tip}]
pivot = [0.0, 0.0, {pivot}]
stage = "insert"
motion = {{ kind = "sum", parts = [{{ kind = "translate", velocity = [0.0, 0.0, -{speed}] }}, {{ kind = "twist", axis = [0.0, 0.0, 1.0], amplitude = {twist}, frequency = {frequency} }}] }}

[[stages]]
name = "settle"
until = {{ max_time = {settle_max}, min_time = {fall}, unbalanced_force = {unbalanced:?}, check_every = {criteria_every} }}

[[stages]]
name = "compact"
friction = 0.0
until = {{ max_time = {compact_max:?}, min_time = 0.2, unbalanced_force = {unbalanced:?}, check_every = {criteria_every} }}

[[stages]]
name = "insert"
until = {{ max_time = {insert_time}, min_time = {insert_time} }}

[output]
history_every = 200
checkpoint_every = {checkpoint_every}
"#,
        label = g.label,
        count = setup.count,
        lo = -(r + 0.05),
        hi = r + 0.05,
        top = wall_top + 0.2,
        fill_r = r - 0.005,
        sizes = g.sizes,
        lid = place.lid.unwrap_or(wall_top),
        lid_mass = setup.lid_mass,
        tip = place.tip.unwrap_or(wall_top),
        pivot = place.tip.unwrap_or(wall_top) + 0.5 * tine_length,
        speed = INSERT_SPEED,
        twist = TWIST,
        frequency = FREQUENCY,
        settle_max = fall + 2.0,
        unbalanced = UNBALANCED_RATIO,
        compact_max = COMPACT_MAX_TIME,
        criteria_every = CRITERIA_EVERY,
        checkpoint_every = CHECKPOINT_EVERY,
    )
}

/// The tine of the study: the standard flat blade on a shaft long enough for
/// the insertion depth.
pub fn tine(setup: &Setup) -> TineDesign {
    let flat = crate::tamping::tine::standard()[0].1;
    TineDesign {
        shaft_length: setup.depth + 0.15 - flat.blade_height,
        ..flat
    }
}

/// What one gradation's runs left: its folder and the checkpoint of each stage.
#[derive(Debug, Clone, PartialEq)]
pub struct GradationRun {
    /// The gradation.
    pub gradation: Gradation,
    /// Its folder (`scene.toml`, `tine.stl`, `stones/`, one folder per stage).
    pub dir: PathBuf,
}

impl GradationRun {
    /// Folder of stage `k`'s run.
    pub fn stage_dir(&self, k: usize) -> PathBuf {
        stage_folder(&self.dir, k)
    }

    /// Checkpoint at the end of stage `k`.
    pub fn checkpoint(&self, k: usize) -> PathBuf {
        self.stage_dir(k)
            .join(format!("{:02}_{}.ckpt", k + 1, STAGES[k]))
    }
}

/// Runs gradation `g` into `dir`, stage by stage. Resuming, a stage that
/// finished there is kept (its scene must be the one the study writes now)
/// and one that was cut off goes on from its last checkpoint.
pub fn run_gradation(
    g: &Gradation,
    setup: &Setup,
    dir: &Path,
    resume: bool,
    stop: &AtomicBool,
    progress: &mut dyn Progress,
) -> Result<GradationRun, String> {
    let at = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
    write_files(g, setup, dir)?;
    let done = GradationRun {
        gradation: *g,
        dir: dir.to_path_buf(),
    };
    let mut place = LidAndTine::default();
    let mut before = None;
    for (k, stage) in STAGES.iter().enumerate() {
        let scene_path = dir.join("scene.toml");
        let text = stage_scene(g, setup, &done, k, before.as_ref(), &mut place)?;
        std::fs::write(&scene_path, &text).map_err(|e| at(&scene_path, e))?;
        let loaded = load(&scene_path)?;
        if resume && done.checkpoint(k).exists() {
            kept(&done.checkpoint(k), &loaded).map_err(|e| {
                format!("{e}; continue it with what wrote it, or run the study into another --out")
            })?;
            before = Some(loaded);
            continue;
        }
        let cut_off = done.stage_dir(k).join(run::CHECKPOINT);
        let resume_from = (resume && cut_off.exists()).then_some(cut_off);
        let options = RunOptions {
            out: done.stage_dir(k),
            end: End::SceneDuration,
            from: match resume_from {
                Some(_) => None,
                None => k.checked_sub(1).map(|before| done.checkpoint(before)),
            },
            resume: resume_from,
            stage: Some(stage.to_string()),
            // a fresh study refused a folder with results before it began
            overwrite: true,
        };
        let summary = run::run(&loaded, &options, stop, progress)
            .map_err(|e| format!("{} stage {stage}: {e}", g.name))?;
        if summary.outcome == Outcome::Interrupted {
            return Err(format!(
                "interrupted in {} stage {stage}; its state is in {}: continue with the same \
                 options and --resume",
                g.name,
                summary.checkpoint.display()
            ));
        }
        before = Some(loaded);
    }
    Ok(done)
}

/// Writes the files the scene of `g` names into `dir`: its tine and stones.
fn write_files(g: &Gradation, setup: &Setup, dir: &Path) -> Result<(), String> {
    let at = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
    std::fs::create_dir_all(dir).map_err(|e| at(dir, e))?;
    let tine_path = dir.join("tine.stl");
    std::fs::write(&tine_path, tine(setup).stl_bytes()).map_err(|e| at(&tine_path, e))?;
    if let Shape::Clumps(stones) = g.shape {
        let stone_dir = dir.join("stones");
        std::fs::create_dir_all(&stone_dir).map_err(|e| at(&stone_dir, e))?;
        for s in stones {
            let bytes = examples::asset(&format!("assets/stones/{s}.stl"))
                .ok_or_else(|| format!("stone {s} is not among the embedded assets"))?;
            let path = stone_dir.join(format!("{s}.stl"));
            std::fs::write(&path, bytes).map_err(|e| at(&path, e))?;
        }
    }
    Ok(())
}

/// What gradation `g` will cost at `setup`, running nothing: its scene
/// with the lid and the tine where they stand before they are placed
/// (which changes no stage's length), built in a temporary folder that
/// holds its files and is removed after.
pub fn estimate(g: &Gradation, setup: &Setup, machine: Machine) -> Result<Estimate, String> {
    let dir = tempfile::tempdir().map_err(|e| format!("cannot make a temporary folder: {e}"))?;
    write_files(g, setup, dir.path())?;
    let text = scene_text(g, setup, LidAndTine::default());
    let source = SceneSource::from_text(&format!("{} (shape study)", g.name), &text, dir.path());
    let loaded = LoadedScene::load(source, &[]).map_err(|e| e.to_string())?;
    run::estimate_run(&loaded, &RunOptions::whole(dir.path().join("out")), machine)
        .map_err(|e| format!("{}: {e}", g.name))
}

/// The scene text of stage `k` of the run in `done`: from the compact stage
/// on, the lid lies on the settled heap, and from the insert stage on, the
/// tine stands above the compacted bed's lid (`before` is stage `k - 1`'s
/// scene, `place` what the stages before `k` placed).
fn stage_scene(
    g: &Gradation,
    setup: &Setup,
    done: &GradationRun,
    k: usize,
    before: Option<&LoadedScene>,
    place: &mut LidAndTine,
) -> Result<String, String> {
    if k == 1 {
        place.lid = Some(heap_top(&read_world(&done.checkpoint(0))?) + CLEARANCE);
    }
    if k == 2 {
        let before = before.ok_or("the insert stage's scene follows the compact stage's")?;
        let lid = wall_height(before, &read_world(&done.checkpoint(1))?, "lid")?;
        place.tip = Some(lid + CLEARANCE);
        let depth = setup.depth.min(lid - FLOOR_CLEARANCE);
        if depth < MIN_DEPTH {
            return Err(format!(
                "{}: the compacted bed is {lid:.3} m deep, too shallow to insert the tine \
                 {MIN_DEPTH} m and stop {FLOOR_CLEARANCE} m above the floor; use a larger --scale",
                g.name
            ));
        }
        place.depth = Some(depth);
    }
    Ok(scene_text(g, setup, *place))
}

/// Checks each stage checkpoint that the run in `done` holds against the
/// scene the study gives that stage, writing nothing: a report read from
/// a folder that another --scale or another version of ballast wrote would
/// measure its beds against the wrong container.
pub fn check_finished(g: &Gradation, setup: &Setup, done: &GradationRun) -> Result<(), String> {
    let mut place = LidAndTine::default();
    let mut before = None;
    for k in (0..STAGES.len()).take_while(|&k| done.checkpoint(k).exists()) {
        let text = stage_scene(g, setup, done, k, before.as_ref(), &mut place)?;
        let source = SceneSource::from_text("scene.toml", &text, &done.dir);
        let loaded = LoadedScene::load(source, &[]).map_err(|e| e.to_string())?;
        kept(&done.checkpoint(k), &loaded)?;
        before = Some(loaded);
    }
    Ok(())
}

/// Checks that the stage checkpoint at `path` was written from `loaded`,
/// the scene the study gives that stage now.
fn kept(path: &Path, loaded: &LoadedScene) -> Result<(), String> {
    let saved = checkpoint::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    match saved.scene == loaded.to_toml() {
        true => Ok(()),
        false => Err(format!(
            "{}: written from another scene than this study's (another --scale, or another \
             version of ballast)",
            path.display()
        )),
    }
}

/// Folder of stage `k`'s run in the gradation folder `dir`.
fn stage_folder(dir: &Path, k: usize) -> PathBuf {
    dir.join(format!("{}_{}", k + 1, STAGES[k]))
}

/// Stage folders of the gradation folder `dir` that an earlier run left.
pub fn earlier_results(dir: &Path) -> Vec<PathBuf> {
    (0..STAGES.len())
        .map(|k| stage_folder(dir, k))
        .filter(|d| d.exists())
        .collect()
}

/// The world saved in `path`.
pub fn read_world(path: &Path) -> Result<World, String> {
    checkpoint::read(path)
        .map(|c| c.world)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// Highest point of any sphere, m.
pub fn heap_top(world: &World) -> f64 {
    let b = &world.spheres;
    (0..b.len())
        .map(|i| b.position[i].z + b.radius[i])
        .fold(0.0, f64::max)
}

/// The scene file at `path`, loaded.
fn load(path: &Path) -> Result<LoadedScene, String> {
    let source = SceneSource::from_file(path).map_err(|e| e.to_string())?;
    LoadedScene::load(source, &[]).map_err(|e| e.to_string())
}

/// Height of the named plane wall `name` in `world`, m.
pub fn wall_height(loaded: &LoadedScene, world: &World, name: &str) -> Result<f64, String> {
    let named = loaded.named_walls().map_err(|e| e.to_string())?;
    named
        .iter()
        .find(|n| n.name == name)
        .and_then(|n| world.walls.get(n.walls.start))
        .and_then(|w| w.plane())
        .map(|(point, _)| point.z)
        .ok_or_else(|| format!("the state has no plane wall named {name}"))
}
