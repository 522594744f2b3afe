//! The study's scenes: the reference at the study's scale, and each level's
//! scene written into its own folder with the files it names, so that any
//! level can be rerun or changed with `ballast run`.

use std::path::{Path, PathBuf};

use super::levels::{scale_sizes, Level};
use crate::run::estimate::Machine;
use crate::run::{self, RunOptions};
use crate::scene::model::stage::StageKindName;
use crate::scene::model::{BodyShape, GradationSpec, RegionSpec};
use crate::scene::{clump, LoadedScene, Scene, SceneSource};

/// The last stage's checkpoint: a run that wrote it finished.
fn final_checkpoint(scene: &Scene) -> String {
    let k = scene.stages.len();
    format!("{k:02}_{}.ckpt", scene.stages[k - 1].name)
}

/// Why a run could not run (written into its folder).
const FAILED: &str = "failed.txt";

/// History rows per vibration period, whatever a level's time step.
const ROWS_PER_PERIOD: f64 = 24.0;

/// Steps between checkpoints of a level that gives none: what `--resume`
/// after a crash loses, a minute or two of a reference run.
const CHECKPOINT_EVERY: u64 = 100_000;

/// The reference scene at the study's scale.
#[derive(Debug, Clone)]
pub struct Reference {
    /// Where it came from (its relative paths point from there).
    pub source: SceneSource,
    /// The scene, scaled.
    pub scene: Scene,
    /// Scale it was taken at.
    pub scale: f64,
    /// Index of its tamping stage.
    pub tamp: usize,
    /// Mean sieve size over volume-equivalent diameter of its clump fills'
    /// stones (1 without clumps).
    pub stone_ratio: f64,
}

impl Reference {
    /// Reads `source` and scales it: `scale` of each fill's count (at least
    /// one body), every size by `scale^(-1/3)`, and each fill region's top
    /// raised by four times what its largest body grew: random placement finds
    /// less room for larger bodies in the same region, as more of it lies
    /// within a radius of its sides.
    pub fn of(source: &SceneSource, scale: f64) -> Result<Reference, String> {
        if !(scale > 0.0 && scale <= 1.0) {
            return Err(format!(
                "--scale {scale}: allowed: 0 < scale <= 1 (of the reference's stones)"
            ));
        }
        let loaded = LoadedScene::load(source.clone(), &[]).map_err(|e| e.to_string())?;
        let mut scene = loaded.scene;
        let tamp = scene
            .stages
            .iter()
            .position(|s| s.kind == StageKindName::Tamp)
            .filter(|&k| k + 1 == scene.stages.len() && k > 0)
            .ok_or_else(|| {
                format!(
                    "{}: the fidelity study needs a staged tamping scene whose last stage (not its \
                     first) is of kind \"tamp\"",
                    source.name
                )
            })?;
        if scale != 1.0 {
            let grow = scale.powf(-1.0 / 3.0);
            for (i, fill) in scene.fills.iter_mut().enumerate() {
                let largest = largest_size(&fill.gradation);
                if !scale_sizes(&mut fill.gradation, grow) {
                    return Err(format!(
                        "--scale {scale}: fills[{i}] sizes its bodies by a named sieve curve, which \
                         cannot be scaled; give its sizes as a sieve table, or use --scale 1"
                    ));
                }
                fill.count = fill
                    .count
                    .map(|n| ((n as f64 * scale).round() as usize).max(1));
                let raise = 4.0 * (grow - 1.0) * largest;
                match &mut fill.region {
                    RegionSpec::Box { max, .. } => max[2] += raise,
                    RegionSpec::Cylinder { height, .. } => *height += raise,
                }
            }
        }
        let mut ratios = Vec::new();
        for fill in scene.fills.iter().filter(|f| f.shape == BodyShape::Clump) {
            for stone in &fill.stones {
                ratios.push(clump::sieve_ratio(source, stone)?);
            }
        }
        let stone_ratio = match ratios.is_empty() {
            true => 1.0,
            false => ratios.iter().sum::<f64>() / ratios.len() as f64,
        };
        Ok(Reference {
            source: source.clone(),
            scene,
            scale,
            tamp,
            stone_ratio,
        })
    }

    /// The scene of `run`, its paths still pointing from the reference's source.
    pub fn scene_of(&self, run: &StudyRun) -> Result<Scene, String> {
        let mut scene = self.scene.clone();
        run.level.apply(&mut scene, self.stone_ratio)?;
        scene.simulation.seed += run.seed as u64;
        if scene.output.checkpoint_every == 0 {
            scene.output.checkpoint_every = CHECKPOINT_EVERY;
        }
        Ok(scene)
    }

    /// The scene of `run` loaded from the reference's source (for an
    /// estimate: nothing is written).
    pub fn level_scene(&self, run: &StudyRun) -> Result<LoadedScene, String> {
        let text = toml::to_string(&self.scene_of(run)?).map_err(|e| e.to_string())?;
        let source = self
            .source
            .with_text(&format!("{} ({})", self.source.name, run.name), &text);
        LoadedScene::load(source, &[]).map_err(|e| format!("{}: {e}", run.name))
    }

    /// Vibration frequency of the tamping, Hz.
    pub fn frequency(&self) -> f64 {
        self.scene.tamping.as_ref().map_or(1.0, |t| t.frequency)
    }
}

/// The largest body size a gradation draws, m (0 for a named curve).
fn largest_size(g: &GradationSpec) -> f64 {
    match g {
        GradationSpec::Fixed { diameter } => *diameter,
        GradationSpec::Gaussian { bands } => bands.iter().map(|b| b.max).fold(0.0, f64::max),
        GradationSpec::Sieve { sizes, .. } => sizes.last().copied().unwrap_or(0.0),
        GradationSpec::Curve { .. } => 0.0,
    }
}

/// One run of the study: a level, at a seed of the reference's fills.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRun {
    /// Folder name: the level's, `_seedN` for the reference's further seeds.
    pub name: String,
    /// The level.
    pub level: Level,
    /// Added to the scene's seed (0 but for the reference's scatter).
    pub seed: usize,
    /// Its folder.
    pub dir: PathBuf,
    /// Why the level does not apply to this reference, when it does not.
    pub not_applicable: Option<String>,
    /// Name of the checkpoint its last stage writes.
    pub final_checkpoint: String,
}

impl StudyRun {
    /// Whether all its stages ran.
    pub fn finished(&self) -> bool {
        self.dir.join(&self.final_checkpoint).exists()
    }

    /// Why it failed, when it did.
    pub fn failed(&self) -> Option<String> {
        std::fs::read_to_string(self.dir.join(FAILED)).ok()
    }

    /// Whether it is one of the reference's seeds.
    pub fn is_reference(&self) -> bool {
        self.level.is_reference()
    }
}

/// The runs of `levels` (the reference first, at `seeds` seeds) in `out`.
pub fn plan(
    reference: &Reference,
    levels: &[Level],
    seeds: usize,
    out: &Path,
) -> Result<Vec<StudyRun>, String> {
    if seeds == 0 {
        return Err("--seeds 0: allowed: at least 1 (3 give the reference's scatter)".into());
    }
    let final_checkpoint = final_checkpoint(&reference.scene);
    let mut runs = Vec::new();
    for level in levels {
        let copies = if level.is_reference() { seeds } else { 1 };
        for seed in 0..copies {
            let name = match seed {
                0 => level.name.to_string(),
                k => format!("{}_seed{}", level.name, k + 1),
            };
            let mut run = StudyRun {
                dir: out.join(&name),
                name,
                level: level.clone(),
                seed,
                not_applicable: None,
                final_checkpoint: final_checkpoint.clone(),
            };
            run.not_applicable = reference.scene_of(&run).err();
            runs.push(run);
        }
    }
    Ok(runs)
}

/// Writes the scene of `run` into its folder (the files it names into
/// `out/files/`, history rows [`ROWS_PER_PERIOD`] per vibration period at its
/// time step, the sleeper laid on the bed of `bed` when given) and its
/// estimate beside it, and returns it loaded from there. With `kept`, a
/// scene already in the folder (a resumed study) must be this one; without,
/// it is replaced.
pub fn write(
    reference: &Reference,
    run: &StudyRun,
    out: &Path,
    machine: Machine,
    (bed, kept): (Option<&crate::dem::World>, bool),
) -> Result<LoadedScene, String> {
    let at = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
    let mut scene = reference.scene_of(run)?;
    if let Some(world) = bed {
        lay_sleeper(&mut scene, world);
    }
    copy_files(&mut scene, &reference.source, out)?;
    std::fs::create_dir_all(&run.dir).map_err(|e| at(&run.dir, e))?;
    let path = run.dir.join("scene.toml");
    let text = |scene: &Scene| -> Result<String, String> {
        let body = toml::to_string(scene).map_err(|e| e.to_string())?;
        Ok(format!(
            "# Fidelity study, level {} ({}), written by `ballast study fidelity` from {} at \
             scale {}.\n{body}",
            run.name,
            run.level.describe(),
            reference.source.name,
            reference.scale
        ))
    };
    let load = |text: &str| {
        let source = SceneSource::from_text(&path.display().to_string(), text, &run.dir);
        LoadedScene::load(source, &[]).map_err(|e| e.to_string())
    };
    // the time step is known once the world is built: the estimate builds it
    let first = load(&text(&scene)?)?;
    let estimate = run::estimate_run(&first, &RunOptions::whole(run.dir.clone()), machine)
        .map_err(|e| format!("{}: {e}", run.name))?;
    let period = 1.0 / reference.frequency();
    scene.output.history_every = ((period / ROWS_PER_PERIOD / estimate.dt).floor() as u64).max(1);
    let text = text(&scene)?;
    let now = load(&text)?;
    match std::fs::read_to_string(&path).ok().filter(|_| kept) {
        // the scenes, not their header comments, must be the same
        Some(old) if load(&old).map(|l| l.to_toml()) != Ok(now.to_toml()) => {
            return Err(format!(
                "{}: written from another scene than this study's (another reference, --scale, or \
                 version of ballast); run the study into another --out",
                path.display()
            ))
        }
        Some(_) => {}
        None => {
            std::fs::write(&path, &text).map_err(|e| at(&path, e))?;
            let estimate_path = run.dir.join("estimate.txt");
            std::fs::write(
                &estimate_path,
                format!("{}\n{estimate}\n", estimate.total.likely),
            )
            .map_err(|e| at(&estimate_path, e))?;
        }
    }
    Ok(now)
}

/// Copies every file `scene` names into `out/files/` and points the scene
/// at the copies (from a level's folder, `../files/NAME`).
fn copy_files(scene: &mut Scene, source: &SceneSource, out: &Path) -> Result<(), String> {
    let files = out.join("files");
    std::fs::create_dir_all(&files).map_err(|e| format!("{}: {e}", files.display()))?;
    let mut paths: Vec<&mut String> = Vec::new();
    for fill in scene.fills.iter_mut() {
        paths.extend(fill.stones.iter_mut());
    }
    paths.extend(scene.bodies.iter_mut().filter_map(|b| b.stl.as_mut()));
    paths.extend(scene.walls.iter_mut().filter_map(|w| w.stl.as_mut()));
    if let Some(t) = scene.tamping.as_mut() {
        paths.push(&mut t.tines.stl);
    }
    let mut taken: Vec<(String, String)> = Vec::new();
    for path in paths {
        let given = path.clone();
        let copy = match taken.iter().find(|(from, _)| *from == given) {
            Some((_, copy)) => copy.clone(),
            None => {
                let stem = Path::new(&given)
                    .file_name()
                    .map_or("file".into(), |n| n.to_string_lossy().to_string());
                // two files of one name from different folders each get their own copy
                let copy = match taken.iter().any(|(_, c)| *c == stem) {
                    true => format!("{}_{stem}", taken.len()),
                    false => stem,
                };
                let bytes = source.read_relative(&given)?;
                let target = files.join(&copy);
                std::fs::write(&target, bytes).map_err(|e| format!("{}: {e}", target.display()))?;
                taken.push((given, copy.clone()));
                copy
            }
        };
        *path = format!("../files/{copy}");
    }
    Ok(())
}

/// Writes why `run` failed into its folder, so that the report shows it
/// and a resumed study does not run it again.
pub fn record_failure(run: &StudyRun, why: &str) -> Result<(), String> {
    let path = run.dir.join(FAILED);
    std::fs::create_dir_all(&run.dir).map_err(|e| format!("{}: {e}", run.dir.display()))?;
    std::fs::write(&path, why).map_err(|e| format!("{}: {e}", path.display()))
}

/// Gap left between a level's settled bed and the sleeper laid on it, m.
pub const SLEEPER_GAP: f64 = 0.002;

/// The stage after which the sleeper is laid on the bed: the one before the
/// sleeper's own (None when the sleeper comes in with the first stage).
pub fn bed_stage(scene: &Scene) -> Option<usize> {
    let sleeper = scene.tamping.as_ref()?.sleeper.stage.as_ref()?;
    let k = scene.stages.iter().position(|s| &s.name == sleeper)?;
    k.checked_sub(1)
}

/// Lays the sleeper [`SLEEPER_GAP`] above the highest body under its
/// footprint in `world` (the bed after [`bed_stage`]), moving what comes in
/// with it or after it (the fills of later stages, the tines' start) by as
/// much: every level's sleeper starts as far above its own bed, however
/// high the level's stones settled. Returns how far it moved, m.
pub fn lay_sleeper(scene: &mut Scene, world: &crate::dem::World) -> f64 {
    let Some(bed) = bed_stage(scene) else {
        return 0.0;
    };
    let Some(tamping) = scene.tamping.as_mut() else {
        return 0.0;
    };
    let sleeper = &tamping.sleeper;
    let (c, size) = (sleeper.bottom_center, sleeper.size);
    let b = &world.spheres;
    let domain = &world.config.domain;
    let top = (0..b.len())
        .filter(|&i| {
            let (x, r) = (b.position[i], b.radius[i]);
            let d = domain.min_image(x - glam::DVec3::from_array(c));
            d.x.abs() < 0.5 * size[0] + r && d.y.abs() < 0.5 * size[1] + r
        })
        .map(|i| b.position[i].z + b.radius[i])
        .fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        return 0.0;
    }
    let shift = top + SLEEPER_GAP - c[2];
    tamping.sleeper.bottom_center[2] += shift;
    if let Some(tip) = tamping.tines.tip_start.as_mut() {
        *tip += shift;
    }
    let later: Vec<String> = scene.stages[bed + 1..]
        .iter()
        .map(|s| s.name.clone())
        .collect();
    for fill in scene
        .fills
        .iter_mut()
        .filter(|f| f.stage.as_ref().is_some_and(|s| later.contains(s)))
    {
        match &mut fill.region {
            RegionSpec::Box { min, max } => {
                min[2] += shift;
                max[2] += shift;
            }
            RegionSpec::Cylinder { center, .. } => center[2] += shift,
        }
    }
    shift
}
