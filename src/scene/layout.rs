//! Where the scene's walls land in the engine's wall list, so that outputs
//! can name them: walls are appended stage by stage, each stage's own walls
//! in scene order, then the sleeper when it enters then, then the tines in
//! the tamp stage (a scene without stages: its walls, the sleeper, the tines).

use super::check::Checked;
use super::error::Invalid;
use super::key::KeyPath;
use super::model::{Scene, WallKind, WallSpec};
pub use crate::measure::history::NamedWall;
use crate::stages::StageKind;

/// Box faces in engine order, as `open` names them.
pub const BOX_FACES: [&str; 6] = ["-x", "+x", "-y", "+y", "-z", "+z"];

/// Indices into [`BOX_FACES`] of the faces a box with `open` faces has.
pub fn closed_faces(open: &[String]) -> impl Iterator<Item = usize> + '_ {
    (0..BOX_FACES.len()).filter(|&i| !open.iter().any(|o| o == BOX_FACES[i]))
}

/// Engine walls one scene wall becomes.
fn engine_walls(spec: &WallSpec) -> usize {
    match spec.kind {
        WallKind::Box => closed_faces(spec.open.as_deref().unwrap_or_default()).count(),
        WallKind::Plane | WallKind::Cylinder | WallKind::Mesh => 1,
    }
}

/// The named walls of `scene` with their engine walls; checks the names
/// (letters, digits and `_`, unique).
pub fn named_walls(scene: &Scene) -> Checked<Vec<NamedWall>> {
    let stages = super::stage::plan(scene)?;
    let enters = |tag: &Option<String>| {
        tag.as_ref()
            .and_then(|name| stages.iter().position(|s| s.name == *name))
            .unwrap_or(0)
    };
    let tines = scene
        .tamping
        .as_ref()
        .map_or(0, |t| 2 * t.tines.pairs.len());
    let mut named: Vec<NamedWall> = Vec::new();
    let mut next = 0;
    for stage in 0..stages.len().max(1) {
        for (i, spec) in scene.walls.iter().enumerate() {
            if enters(&spec.stage) != stage {
                continue;
            }
            let walls = next..next + engine_walls(spec);
            next = walls.end;
            let Some(name) = &spec.name else { continue };
            let key = KeyPath::root("walls").index(i).key("name");
            let good = |c: char| c.is_ascii_alphanumeric() || c == '_';
            if name.is_empty() || !name.chars().all(good) {
                return Err(Invalid::new(
                    key,
                    format!("\"{name}\""),
                    "allowed: letters, digits and _ (it prefixes history.csv columns)",
                ));
            }
            if named.iter().any(|n| n.name == *name) {
                return Err(Invalid::new(
                    key,
                    format!("\"{name}\""),
                    "wall names must be unique",
                ));
            }
            named.push(NamedWall {
                name: name.clone(),
                walls,
            });
        }
        if let Some(t) = &scene.tamping {
            if stages.is_empty() {
                next += 1 + tines;
            } else {
                next += usize::from(enters(&t.sleeper.stage) == stage);
                next += if stages[stage].kind == StageKind::Tamp {
                    tines
                } else {
                    0
                };
            }
        }
    }
    Ok(named)
}
