//! The scene's `[[stages]]`: names, kinds, completion criteria and traffic,
//! which stage each tagged body, fill, wall and the sleeper enters in, and
//! which stage a wall leaves in.

use super::check::{non_negative, positive, within, Checked};
use super::error::Invalid;
use super::key::KeyPath;
use super::model::stage::{StageKindName, StageSpec, TrafficSpec, UntilSpec};
use super::model::Scene;
use crate::stages::{Stage, StageKind, Until};
use crate::tamping::Traffic;

/// Checks `scene.stages` and every `stage = "..."` tag; empty for a scene
/// without stages.
pub fn plan(scene: &Scene) -> Checked<Vec<Stage>> {
    let root = KeyPath::root("stages");
    let mut stages: Vec<Stage> = Vec::new();
    for (i, spec) in scene.stages.iter().enumerate() {
        let key = root.index(i);
        let good = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
        if spec.name.is_empty() || !spec.name.chars().all(good) {
            return Err(Invalid::new(
                key.key("name"),
                format!("\"{}\"", spec.name),
                "allowed: letters, digits, _ and - (it names the stage's checkpoint)",
            ));
        }
        if stages.iter().any(|s| s.name == spec.name) {
            return Err(Invalid::new(
                key.key("name"),
                format!("\"{}\"", spec.name),
                "stage names must be unique",
            ));
        }
        stages.push(Stage {
            name: spec.name.clone(),
            kind: kind(&key, spec)?,
            friction: friction(scene, &key, spec.friction)?,
        });
    }
    check_tags(scene, &stages)?;
    Ok(stages)
}

fn kind(key: &KeyPath, spec: &StageSpec) -> Checked<StageKind> {
    let refuse = |what: &str, kind: &str| {
        Invalid::at(key.key(what), format!("not used by kind = \"{kind}\""))
    };
    match spec.kind {
        StageKindName::Settle => {
            if spec.traffic.is_some() {
                return Err(refuse("traffic", "settle"));
            }
            let until = spec.until.as_ref().ok_or_else(|| {
                Invalid::at(
                    key.key("until"),
                    "missing; a settle stage needs until = { max_time = ..., ... }",
                )
            })?;
            Ok(StageKind::Settle(self::until(&key.key("until"), until)?))
        }
        StageKindName::Load => {
            let traffic = spec.traffic.as_ref().ok_or_else(|| {
                Invalid::at(
                    key.key("traffic"),
                    "missing; a load stage needs traffic = { axle_load = ..., train_speed = ..., axle_spacing = ..., cycles = ... }",
                )
            })?;
            let traffic = self::traffic(&key.key("traffic"), traffic)?;
            let until = spec
                .until
                .as_ref()
                .map(|u| self::until(&key.key("until"), u))
                .transpose()?;
            Ok(StageKind::Load(traffic, until))
        }
        StageKindName::Tamp => {
            if spec.traffic.is_some() {
                return Err(refuse("traffic", "tamp"));
            }
            if spec.until.is_some() {
                return Err(refuse("until", "tamp (it ends with the tamping cycle)"));
            }
            Ok(StageKind::Tamp)
        }
    }
}

/// A stage's friction: at least 0, and above 0 only where the scene runs
/// with friction (a frictionless world has no tangential springs to use it).
fn friction(scene: &Scene, key: &KeyPath, friction: Option<f64>) -> Checked<Option<f64>> {
    let Some(mu) = friction else {
        return Ok(None);
    };
    let mu = non_negative(key.key("friction"), mu, "")?;
    let frictional = scene.effects.friction && scene.interactions.iter().any(|i| i.friction > 0.0);
    if mu > 0.0 && !frictional {
        return Err(Invalid::new(
            key.key("friction"),
            mu,
            "allowed: 0 in a scene without friction (effects.friction = false or every interaction's friction 0)",
        ));
    }
    Ok(Some(mu))
}

fn until(key: &KeyPath, spec: &UntilSpec) -> Checked<Until> {
    let max_time = positive(key.key("max_time"), spec.max_time, "s")?;
    let min_time = within(
        key.key("min_time"),
        spec.min_time,
        0.0,
        max_time,
        "s (up to max_time)",
    )?;
    let optional = |name: &str, v: Option<f64>, unit: &str| -> Checked<Option<f64>> {
        v.map(|v| non_negative(key.key(name), v, unit)).transpose()
    };
    let solid_fraction = spec
        .solid_fraction
        .map(|v| within(key.key("solid_fraction"), v, 0.0, 1.0, ""))
        .transpose()?;
    if spec.check_every == 0 {
        return Err(Invalid::new(
            key.key("check_every"),
            0,
            "allowed: >= 1 step",
        ));
    }
    Ok(Until {
        max_time,
        min_time,
        kinetic_energy: optional("kinetic_energy", spec.kinetic_energy, "J")?,
        max_speed: optional("max_speed", spec.max_speed, "m/s")?,
        unbalanced_force: optional("unbalanced_force", spec.unbalanced_force, "")?,
        sleeper_unbalanced: optional("sleeper_unbalanced", spec.sleeper_unbalanced, "")?,
        solid_fraction,
        check_every: spec.check_every,
    })
}

fn traffic(key: &KeyPath, spec: &TrafficSpec) -> Checked<Traffic> {
    let axle_load = positive(key.key("axle_load"), spec.axle_load, "N")?;
    if !(spec.share > 0.0 && spec.share <= 1.0) {
        return Err(Invalid::new(
            key.key("share"),
            spec.share,
            "allowed: 0 < share <= 1 (of the axle load)",
        ));
    }
    let share = spec.share;
    let uplift = within(
        key.key("uplift"),
        spec.uplift,
        0.0,
        1.0,
        "(of the downward pulse)",
    )?;
    let speed = positive(key.key("train_speed"), spec.train_speed, "m/s")?;
    let spacing = positive(key.key("axle_spacing"), spec.axle_spacing, "m")?;
    if spec.cycles == 0 {
        return Err(Invalid::new(key.key("cycles"), 0, "allowed: >= 1"));
    }
    let down = axle_load * share;
    Ok(Traffic {
        down,
        up: down * uplift,
        period: spacing / speed,
        cycles: spec.cycles,
    })
}

/// Every `stage = "..."` names a stage, and every wall's `leaves = "..."`
/// one after it enters; the sleeper is in before any load or tamp stage;
/// exactly one tamp stage, last, when the scene has `[tamping]`.
fn check_tags(scene: &Scene, stages: &[Stage]) -> Checked<()> {
    let index = |key: KeyPath, tag: &Option<String>| -> Checked<usize> {
        match tag {
            None => Ok(0),
            Some(name) => stages.iter().position(|s| s.name == *name).ok_or_else(|| {
                let names: Vec<String> = stages.iter().map(|s| format!("\"{}\"", s.name)).collect();
                let allowed = if names.is_empty() {
                    "allowed: only in a scene with [[stages]]".to_string()
                } else {
                    format!("allowed: a stage name, one of {}", names.join(", "))
                };
                Invalid::new(key, format!("\"{name}\""), allowed)
            }),
        }
    };
    for (i, b) in scene.bodies.iter().enumerate() {
        index(KeyPath::root("bodies").index(i).key("stage"), &b.stage)?;
    }
    for (i, f) in scene.fills.iter().enumerate() {
        index(KeyPath::root("fills").index(i).key("stage"), &f.stage)?;
    }
    for (i, w) in scene.walls.iter().enumerate() {
        let key = KeyPath::root("walls").index(i);
        let enters = index(key.key("stage"), &w.stage)?;
        if w.leaves.is_some() && index(key.key("leaves"), &w.leaves)? <= enters {
            let later: Vec<String> = stages[enters + 1..]
                .iter()
                .map(|s| format!("\"{}\"", s.name))
                .collect();
            let allowed = match later.is_empty() {
                true => "allowed: none, as no stage comes after the one it enters in".to_string(),
                false => format!(
                    "allowed: a stage after the one it enters in, one of {}",
                    later.join(", ")
                ),
            };
            let name = w.leaves.as_deref().unwrap_or_default();
            return Err(Invalid::new(
                key.key("leaves"),
                format!("\"{name}\""),
                allowed,
            ));
        }
    }
    let tamps: Vec<usize> = (0..stages.len())
        .filter(|&i| stages[i].kind == StageKind::Tamp)
        .collect();
    if stages.is_empty() {
        if let Some(spec) = &scene.tamping {
            index(
                KeyPath::root("tamping").key("sleeper").key("stage"),
                &spec.sleeper.stage,
            )?;
        }
        return Ok(());
    }
    let Some(spec) = &scene.tamping else {
        if let Some(&i) = tamps.first() {
            return Err(Invalid::at(
                KeyPath::root("stages").index(i).key("kind"),
                "a tamp stage needs a [tamping] table",
            ));
        }
        if let Some(i) = stages
            .iter()
            .position(|s| matches!(s.kind, StageKind::Load(..)))
        {
            return Err(Invalid::at(
                KeyPath::root("stages").index(i).key("kind"),
                "a load stage loads the sleeper of [tamping.sleeper], and the scene has none",
            ));
        }
        return Ok(());
    };
    if tamps.len() != 1 || tamps[0] != stages.len() - 1 {
        return Err(Invalid::at(
            KeyPath::root("stages"),
            "a scene with [tamping] needs exactly one stage of kind = \"tamp\", the last",
        ));
    }
    let sleeper_key = KeyPath::root("tamping").key("sleeper").key("stage");
    let sleeper = index(sleeper_key.clone(), &spec.sleeper.stage)?;
    if let Some(load) = stages
        .iter()
        .position(|s| matches!(s.kind, StageKind::Load(..)))
    {
        if load < sleeper {
            return Err(Invalid::at(
                sleeper_key,
                format!(
                    "the sleeper enters after stage \"{}\", which loads it; allowed: a stage up to that one",
                    stages[load].name
                ),
            ));
        }
    }
    Ok(())
}
