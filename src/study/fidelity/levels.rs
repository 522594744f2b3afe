//! The fidelity study's ladder: each rung changes one knob of the reference
//! scene, the way a user would trade accuracy for time; a level is one rung,
//! or rungs of different knobs together (`--levels clumps_8+e_0.1`), since
//! speed-ups multiply but errors need not add.

use std::path::Path;

use crate::scene::model::{BodyShape, Dt, FillSpec, GradationSpec, ModelName};
use crate::scene::Scene;

/// What a level changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Knob {
    /// The reference itself.
    Reference,
    /// Every clump fill as spheres of its stones' volume, with or without
    /// rolling resistance (the common substitute for the shape).
    Spheres {
        /// Turn rolling resistance on (μ_r = [`ROLLING_FRICTION`] where an
        /// interaction with friction gives none).
        rolling: bool,
    },
    /// Every clump fill packed coarser (`min_radius_ratio`, `smoothness`),
    /// aiming at about `members` spheres per stone.
    Clumps {
        /// Spheres per stone aimed at (the library stones' mean).
        members: usize,
        /// `min_radius_ratio`.
        ratio: f64,
        /// `smoothness`.
        smoothness: f64,
    },
    /// Every material's Young's modulus times this (the time step grows as
    /// its inverse square root).
    Stiffness(f64),
    /// `simulation.dt_safety`.
    DtSafety(f64),
    /// Hertz–Mindlin interactions as linear springs of Hertz's secant
    /// stiffness at an overlap of [`LINEAR_OVERLAP`] of the mean radius.
    Linear,
    /// `simulation.skin` times this.
    Skin(f64),
}

/// One rung of the ladder: one knob at one setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rung {
    /// `--levels` name.
    pub name: &'static str,
    /// Which knob family it belongs to (a report groups by it, and a
    /// combined level takes at most one rung of each).
    pub family: &'static str,
    /// What it changes.
    pub knob: Knob,
}

/// One level of the study: the reference, one rung, or rungs of different
/// families together.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// Folder and `--levels` name: the rungs' names joined by `+`.
    pub name: String,
    /// Its rungs, in the ladder's order (so a softened modulus comes before
    /// the linear springs sized from it).
    pub rungs: Vec<Rung>,
}

/// The rolling friction coefficient the spheres-with-rolling-resistance level
/// gives an interaction that has none: half_track_small's.
pub const ROLLING_FRICTION: f64 = 0.1;

/// The linear level's springs match Hertz at an overlap of this share of the
/// mean radius: about 300 N between two 40 mm basalt stones, the order of a
/// contact force under the tines.
pub const LINEAR_OVERLAP: f64 = 1e-3;

/// The finest template, the default reference's (`half_track_stones`).
pub const FINEST: (f64, f64) = (0.3, 60.0);

/// Every rung, in the report's order.
pub const LADDER: [Rung; 17] = [
    rung("reference", "reference", Knob::Reference),
    rung("spheres", "shape", Knob::Spheres { rolling: false }),
    rung("spheres_rolling", "shape", Knob::Spheres { rolling: true }),
    clumps("clumps_3", 3, 0.8),
    clumps("clumps_5", 5, 0.75),
    clumps("clumps_8", 8, 0.65),
    clumps("clumps_16", 16, 0.47),
    rung("e_0.3", "Young's modulus", Knob::Stiffness(0.3)),
    rung("e_0.1", "Young's modulus", Knob::Stiffness(0.1)),
    rung("e_0.01", "Young's modulus", Knob::Stiffness(0.01)),
    rung("dt_0.1", "time step", Knob::DtSafety(0.1)),
    rung("dt_0.4", "time step", Knob::DtSafety(0.4)),
    rung("dt_0.7", "time step", Knob::DtSafety(0.7)),
    rung("dt_1", "time step", Knob::DtSafety(1.0)),
    rung("linear", "contact law", Knob::Linear),
    rung("skin_0.5", "neighbour skin", Knob::Skin(0.5)),
    rung("skin_2", "neighbour skin", Knob::Skin(2.0)),
];

const fn rung(name: &'static str, family: &'static str, knob: Knob) -> Rung {
    Rung { name, family, knob }
}

/// Member counts measured on the 17 library stones: min_radius_ratio 0.8,
/// 0.75, 0.65 and 0.47 (smoothness 60) give 2.9, 4.7, 7.5 and 15.9 spheres a
/// stone, the finest template 36.
const fn clumps(name: &'static str, members: usize, ratio: f64) -> Rung {
    rung(
        name,
        "shape",
        Knob::Clumps {
            members,
            ratio,
            smoothness: FINEST.1,
        },
    )
}

/// The levels `--levels` names (comma separated, rungs of a combined level
/// joined by `+`; empty: every rung alone), the reference always first.
pub fn chosen(names: &[String]) -> Result<Vec<Level>, String> {
    let mut levels = vec![Level::of(vec![LADDER[0]])];
    let single: Vec<String>;
    let names = match names.is_empty() {
        true => {
            single = LADDER[1..].iter().map(|r| r.name.to_string()).collect();
            &single[..]
        }
        false => names,
    };
    for n in names {
        let level = combined(n)?;
        if !levels.contains(&level) {
            levels.push(level);
        }
    }
    Ok(levels)
}

/// The combined levels an earlier call ran into `out` (folders named
/// `a+b`), by name.
pub fn combined_in(out: &Path) -> Vec<Level> {
    let Ok(entries) = std::fs::read_dir(out) else {
        return Vec::new();
    };
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.contains('+'))
        .collect();
    names.sort();
    names.iter().filter_map(|n| combined(n).ok()).collect()
}

/// The level `name` names: rungs joined by `+`, at most one of each family.
fn combined(name: &str) -> Result<Level, String> {
    let mut rungs: Vec<Rung> = Vec::new();
    for part in name.split('+') {
        let found = LADDER.iter().find(|r| r.name == part).ok_or_else(|| {
            let all: Vec<&str> = LADDER.iter().map(|r| r.name).collect();
            format!(
                "--levels {name}: no level {part:?}; allowed: {}, or several of different \
                 kinds joined by + (e.g. clumps_8+e_0.1)",
                all.join(", ")
            )
        })?;
        if let Some(other) = rungs.iter().find(|r| r.family == found.family) {
            return Err(format!(
                "--levels {name}: {} and {} both set the {}; a combined level takes one of each kind",
                other.name, found.name, found.family
            ));
        }
        rungs.push(*found);
    }
    if rungs.len() > 1 && rungs.iter().any(|r| r.knob == Knob::Reference) {
        return Err(format!(
            "--levels {name}: the reference is every study's first level and combines with nothing"
        ));
    }
    let place = |r: &Rung| LADDER.iter().position(|l| l == r);
    rungs.sort_by_key(place);
    Ok(Level::of(rungs))
}

impl Level {
    /// The level of these rungs, named by them.
    fn of(rungs: Vec<Rung>) -> Level {
        let names: Vec<&str> = rungs.iter().map(|r| r.name).collect();
        Level {
            name: names.join("+"),
            rungs,
        }
    }

    /// Whether this is the reference itself.
    pub fn is_reference(&self) -> bool {
        self.rungs.iter().all(|r| r.knob == Knob::Reference)
    }

    /// The knob family it belongs to ("combined" for several).
    pub fn family(&self) -> &'static str {
        match self.rungs[..] {
            [one] => one.family,
            _ => "combined",
        }
    }

    /// What the level does, in words, for the report.
    pub fn describe(&self) -> String {
        let parts: Vec<String> = self.rungs.iter().map(Rung::describe).collect();
        parts.join("; ")
    }

    /// Changes `scene` (the reference) into this level, rung by rung; `Err`
    /// says why a rung does not apply to it.
    pub fn apply(&self, scene: &mut Scene, stone_ratio: f64) -> Result<(), String> {
        self.rungs
            .iter()
            .try_for_each(|r| r.apply(scene, stone_ratio))
    }
}

impl Rung {
    /// What the rung does, in words.
    fn describe(&self) -> String {
        match self.knob {
            Knob::Reference => "the reference scene as given".into(),
            Knob::Spheres { rolling: false } => "stones as spheres of their volume".into(),
            Knob::Spheres { rolling: true } => format!(
                "stones as spheres of their volume, rolling resistance on (μ_r {ROLLING_FRICTION} \
                 where a contact with friction has none)"
            ),
            Knob::Clumps {
                members,
                ratio,
                smoothness,
            } => format!(
                "clumps of about {members} spheres (min_radius_ratio {ratio}, smoothness {smoothness})"
            ),
            Knob::Stiffness(f) => format!("Young's modulus × {f}"),
            Knob::DtSafety(f) => format!("time-step safety factor {f}"),
            Knob::Linear => format!(
                "linear springs of Hertz's secant stiffness at an overlap of {} % of the mean radius",
                100.0 * LINEAR_OVERLAP
            ),
            Knob::Skin(f) => format!("neighbour skin × {f}"),
        }
    }

    /// Changes `scene` as this rung does; `Err` says why the rung does not
    /// apply to it (spheres where it has no clumps, a knob already at the
    /// reference's value).
    fn apply(&self, scene: &mut Scene, stone_ratio: f64) -> Result<(), String> {
        let clump_fills = || scene.fills.iter().any(is_clump_fill);
        match self.knob {
            Knob::Reference => Ok(()),
            Knob::Spheres { rolling } => {
                if !clump_fills() && !rolling {
                    return Err("the reference's fills are spheres already".into());
                }
                if rolling && scene.effects.rolling_resistance && !clump_fills() {
                    return Err("the reference is spheres with rolling resistance already".into());
                }
                for fill in scene.fills.iter_mut().filter(|f| is_clump_fill(f)) {
                    as_spheres(fill, stone_ratio);
                }
                scene.effects.rolling_resistance = rolling;
                if rolling {
                    // a frictionless contact (a symmetry wall) stays free to roll
                    for i in scene.interactions.iter_mut().filter(|i| i.friction > 0.0) {
                        if i.rolling_friction == 0.0 {
                            i.rolling_friction = ROLLING_FRICTION;
                        }
                    }
                }
                Ok(())
            }
            Knob::Clumps {
                ratio, smoothness, ..
            } => {
                if !clump_fills() {
                    return Err("the reference's fills are spheres, not stones".into());
                }
                for fill in scene.fills.iter_mut().filter(|f| is_clump_fill(f)) {
                    fill.min_radius_ratio = Some(ratio);
                    fill.smoothness = Some(smoothness);
                }
                Ok(())
            }
            Knob::Stiffness(f) => {
                for m in scene.materials.iter_mut() {
                    m.youngs_modulus *= f;
                }
                Ok(())
            }
            Knob::DtSafety(_) if scene.simulation.dt != Dt::Auto => {
                Err("the reference gives its time step (dt is not \"auto\")".into())
            }
            Knob::DtSafety(f) => {
                if scene.simulation.dt_safety == f {
                    return Err(format!("the reference's dt_safety is {f} already"));
                }
                scene.simulation.dt_safety = f;
                Ok(())
            }
            Knob::Linear => linear(scene),
            Knob::Skin(f) => {
                scene.simulation.skin *= f;
                Ok(())
            }
        }
    }
}

fn is_clump_fill(fill: &FillSpec) -> bool {
    fill.shape == BodyShape::Clump
}

/// Makes a clump fill a fill of spheres of its stones' volume: each drawn
/// sieve size over `stone_ratio` (sieve size / volume-equivalent diameter).
fn as_spheres(fill: &mut FillSpec, stone_ratio: f64) {
    fill.shape = BodyShape::Sphere;
    fill.stones.clear();
    fill.scale = None;
    fill.min_radius_ratio = None;
    fill.smoothness = None;
    scale_sizes(&mut fill.gradation, 1.0 / stone_ratio);
}

/// Multiplies every size of a gradation by `factor`; a named curve has no
/// sizes of its own to change, so it is refused.
pub fn scale_sizes(g: &mut GradationSpec, factor: f64) -> bool {
    match g {
        GradationSpec::Fixed { diameter } => *diameter *= factor,
        GradationSpec::Gaussian { bands } => {
            for b in bands.iter_mut() {
                b.min *= factor;
                b.max *= factor;
            }
        }
        GradationSpec::Sieve { sizes, .. } => sizes.iter_mut().for_each(|s| *s *= factor),
        GradationSpec::Curve { .. } => return false,
    }
    true
}

/// Every Hertz interaction as a linear one of the same friction and damping,
/// its springs Hertz's secant stiffness F/δ = (4/3) E* √(R* δ) at δ =
/// [`LINEAR_OVERLAP`] R for two bodies of the fills' mean radius R (R* = R/2),
/// and k_s / k_n = 2(1 − ν)/(2 − ν) as Mindlin's ratio at the start of a contact.
fn linear(scene: &mut Scene) -> Result<(), String> {
    let radius = mean_radius(&scene.fills).ok_or(
        "the reference has no fill of fixed, Gaussian or sieve sizes to size the springs by",
    )?;
    let materials = scene.materials.clone();
    let find = |name: &str| materials.iter().find(|m| m.name == name);
    let mut changed = 0;
    for i in scene.interactions.iter_mut() {
        if i.model != ModelName::Hertz {
            continue;
        }
        let (Some(a), Some(b)) = (find(&i.between[0]), find(&i.between[1])) else {
            continue;
        };
        let plane = |m: &crate::scene::model::MaterialSpec| {
            (1.0 - m.poisson * m.poisson) / m.youngs_modulus
        };
        let e_star = 1.0 / (plane(a) + plane(b));
        let r_star = 0.5 * radius;
        let overlap = LINEAR_OVERLAP * radius;
        let k_n = 4.0 / 3.0 * e_star * (r_star * overlap).sqrt();
        let nu = 0.5 * (a.poisson + b.poisson);
        i.model = ModelName::Linear;
        i.stiffness = None;
        i.normal_stiffness = Some(k_n);
        i.shear_stiffness = Some(k_n * 2.0 * (1.0 - nu) / (2.0 - nu));
        changed += 1;
    }
    match changed {
        0 => Err("the reference has no Hertz interaction".into()),
        _ => Ok(()),
    }
}

/// Mean radius of the fills' bodies, m: the middle of each fill's sizes,
/// weighted by its count (1 where it gives a solid fraction).
fn mean_radius(fills: &[FillSpec]) -> Option<f64> {
    let (mut sum, mut weight) = (0.0, 0.0);
    for f in fills {
        let diameter = match &f.gradation {
            GradationSpec::Fixed { diameter } => *diameter,
            GradationSpec::Gaussian { bands } => bands
                .iter()
                .map(|b| b.fraction * 0.5 * (b.min + b.max))
                .sum(),
            GradationSpec::Sieve { sizes, .. } => 0.5 * (sizes[0] + sizes[sizes.len() - 1]),
            GradationSpec::Curve { .. } => continue,
        };
        let w = f.count.unwrap_or(1) as f64;
        sum += w * 0.5 * diameter;
        weight += w;
    }
    (weight > 0.0).then(|| sum / weight)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_comes_first_and_names_are_checked() {
        let picked = chosen(&["e_0.1".into(), "spheres".into(), "e_0.1".into()]).unwrap();
        let names: Vec<&str> = picked.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(names, ["reference", "e_0.1", "spheres"]);
        let err = chosen(&["e_2".into()]).unwrap_err();
        assert!(err.contains("e_2") && err.contains("allowed: reference, spheres"));
        assert_eq!(chosen(&[]).unwrap().len(), LADDER.len());
    }

    #[test]
    fn rungs_of_different_kinds_combine_in_the_ladders_order() {
        let picked = chosen(&["e_0.1+clumps_8".into(), "clumps_8+e_0.1".into()]).unwrap();
        assert_eq!(picked.len(), 2, "one level, however its rungs are ordered");
        let pair = &picked[1];
        assert_eq!(pair.name, "clumps_8+e_0.1");
        assert_eq!(pair.family(), "combined");
        assert!(!pair.is_reference());
        assert!(pair.describe().contains("clumps of about 8") && pair.describe().contains("× 0.1"));
        let same_kind = chosen(&["clumps_8+spheres".into()]).unwrap_err();
        assert!(
            same_kind.contains("clumps_8 and spheres both set the shape"),
            "{same_kind}"
        );
        assert!(chosen(&["reference+e_0.1".into()]).is_err());
        assert!(chosen(&["e_0.1+".into()])
            .unwrap_err()
            .contains("no level \"\""));
    }

    #[test]
    fn a_combined_level_applies_each_rung_and_sizes_springs_from_the_softened_modulus() {
        let source = crate::scene::SceneSource::example("half_track_stones").unwrap();
        let scene = crate::scene::LoadedScene::load(source, &[]).unwrap().scene;
        let level = |name: &str| chosen(&[name.into()]).unwrap().pop().unwrap();
        let normal_stiffness = |s: &Scene| {
            let i = s.interactions.iter().find(|i| i.model == ModelName::Linear);
            i.and_then(|i| i.normal_stiffness).unwrap()
        };
        let mut alone = scene.clone();
        level("linear").apply(&mut alone, 1.0).unwrap();
        let mut pair = scene.clone();
        level("e_0.1+linear").apply(&mut pair, 1.0).unwrap();
        // Hertz's secant stiffness grows with E*: a tenth of the modulus, a tenth of the spring
        let ratio = normal_stiffness(&pair) / normal_stiffness(&alone);
        assert!((ratio - 0.1).abs() < 1e-12, "{ratio}");
        let mut coarse_soft = scene.clone();
        level("clumps_8+e_0.1")
            .apply(&mut coarse_soft, 1.0)
            .unwrap();
        let fill = coarse_soft.fills.iter().find(|f| is_clump_fill(f)).unwrap();
        assert_eq!(fill.min_radius_ratio, Some(0.65));
        let basalt = |s: &Scene| s.materials[0].youngs_modulus;
        assert_eq!(basalt(&coarse_soft), 0.1 * basalt(&scene));
    }

    #[test]
    fn spheres_with_rolling_resistance_keep_the_stones_volume_and_a_free_symmetry_wall() {
        let source = crate::scene::SceneSource::example("half_track_stones").unwrap();
        let mut scene = crate::scene::LoadedScene::load(source, &[]).unwrap().scene;
        let rolling = LADDER.iter().find(|l| l.name == "spheres_rolling").unwrap();
        rolling.apply(&mut scene, 0.928).unwrap();
        assert!(scene.effects.rolling_resistance);
        for fill in &scene.fills {
            assert_eq!(fill.shape, BodyShape::Sphere);
            assert!(fill.stones.is_empty() && fill.min_radius_ratio.is_none());
            // a 37.1 mm sieve size over 0.928: the 40 mm sphere of the stone's volume
            let GradationSpec::Fixed { diameter } = fill.gradation else {
                panic!("fixed sizes")
            };
            assert!((diameter - 0.0371 / 0.928).abs() < 1e-12);
        }
        for i in &scene.interactions {
            let expected = if i.friction > 0.0 {
                ROLLING_FRICTION
            } else {
                0.0
            };
            assert_eq!(i.rolling_friction, expected, "{:?}", i.between);
        }
        // the spheres level does not apply to spheres
        let spheres = LADDER.iter().find(|l| l.name == "spheres").unwrap();
        assert!(spheres.apply(&mut scene.clone(), 1.0).is_err());
    }

    #[test]
    fn sizes_scale_except_a_named_curve() {
        let mut g = GradationSpec::Fixed { diameter: 0.04 };
        assert!(scale_sizes(&mut g, 1.5));
        assert_eq!(g, GradationSpec::Fixed { diameter: 0.06 });
        let mut curve = GradationSpec::Curve {
            name: "arema_24".into(),
        };
        assert!(!scale_sizes(&mut curve, 1.5));
    }
}
