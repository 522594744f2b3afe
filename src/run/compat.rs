//! Whether a checkpoint may be continued with a scene: a resumed run needs the
//! scene that wrote it (only `[output]` and `simulation.duration` may change);
//! a run from the end of a stage needs the same scene up to that stage, and
//! may change everything that only later stages use (their bodies, fills,
//! walls and criteria, which walls leave in them, the tamping inputs, the
//! tines, the measurement spheres).

use std::collections::BTreeSet;
use std::path::Path;

use super::RunError;
use crate::scene::model::{OutputSpec, Scene};
use crate::stages::Stage;

/// Refuses a checkpoint whose physics differs from the scene being run.
pub fn same_physics(saved: &str, scene: &Scene, path: &Path) -> Result<(), RunError> {
    let saved = parse(saved, path)?;
    compare(&view(&saved), &view(scene), path)
}

/// Refuses a checkpoint that ends stage `done` (0-based) of a scene that
/// differs from `scene` in anything those stages used.
pub fn same_until_stage(
    saved: &str,
    scene: &Scene,
    stages: &[Stage],
    done: usize,
    path: &Path,
) -> Result<(), RunError> {
    let saved = parse(saved, path)?;
    let before = |s: &Scene| {
        let mut t = view(s);
        t.remove("measure");
        let entered = |tag: Option<&toml::Value>| match tag.and_then(|v| v.as_str()) {
            None => true,
            Some(name) => stages[..=done].iter().any(|s| s.name == name),
        };
        for list in ["bodies", "fills", "walls"] {
            if let Some(toml::Value::Array(items)) = t.get_mut(list) {
                items.retain(|item| entered(item.get("stage")));
            }
        }
        // a wall's leaving is part of the state once it has left, not before
        if let Some(toml::Value::Array(walls)) = t.get_mut("walls") {
            for wall in walls.iter_mut().filter_map(|w| w.as_table_mut()) {
                if wall.get("leaves").is_some() && !entered(wall.get("leaves")) {
                    wall.remove("leaves");
                }
            }
        }
        if let Some(toml::Value::Array(items)) = t.get_mut("stages") {
            items.truncate(done + 1);
        }
        // the sleeper is part of the state once it is in; the cycle is not
        let sleeper = t
            .get("tamping")
            .and_then(|tamping| tamping.get("sleeper"))
            .filter(|sleeper| entered(sleeper.get("stage")))
            .cloned();
        t.remove("tamping");
        if let Some(sleeper) = sleeper {
            t.insert("sleeper".into(), sleeper);
        }
        t
    };
    compare(&before(&saved), &before(scene), path)
}

fn parse(saved: &str, path: &Path) -> Result<Scene, RunError> {
    toml::from_str(saved).map_err(|e| RunError::OtherScene {
        checkpoint: path.to_path_buf(),
        differs: format!("its scene does not parse: {e}"),
    })
}

/// The scene as a table without what may always change.
fn view(scene: &Scene) -> toml::Table {
    let mut s = scene.clone();
    s.output = OutputSpec::default();
    s.simulation.duration = 1.0;
    toml::Table::try_from(&s).expect("a scene always serialises")
}

fn compare(a: &toml::Table, b: &toml::Table, path: &Path) -> Result<(), RunError> {
    let differs: BTreeSet<String> = a
        .keys()
        .chain(b.keys())
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| match k.as_str() {
            "sleeper" => "[tamping.sleeper]".to_string(),
            k => format!("[{k}]"),
        })
        .collect();
    if differs.is_empty() {
        Ok(())
    } else {
        Err(RunError::OtherScene {
            checkpoint: path.to_path_buf(),
            differs: differs.into_iter().collect::<Vec<_>>().join(", "),
        })
    }
}
