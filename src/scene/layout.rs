//! Where the scene's walls land in the engine's wall list, so that outputs
//! can name them: walls are appended stage by stage, each stage's own walls
//! in scene order, then the sleeper when it enters then, then the tines in
//! the tamp stage (a scene without stages: its walls, the sleeper, the tines).

use std::ops::Range;

use super::check::Checked;
use super::error::Invalid;
use super::key::KeyPath;
use super::model::{Scene, WallKind, WallSpec};
use crate::stages::StageKind;

/// A wall the scene names (`name = "..."`): its displacement and the force
/// on it are columns of the history.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NamedWall {
    /// Its name, the prefix of its columns.
    pub name: String,
    /// The engine walls it became (a box is up to six planes).
    pub walls: std::ops::Range<usize>,
}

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

/// Engine walls each scene wall becomes, in scene order, over all stages.
pub fn wall_ranges(scene: &Scene) -> Checked<Vec<Range<usize>>> {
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
    let mut ranges = vec![0..0; scene.walls.len()];
    let mut next = 0;
    for stage in 0..stages.len().max(1) {
        for (i, spec) in scene.walls.iter().enumerate() {
            if enters(&spec.stage) == stage {
                ranges[i] = next..next + engine_walls(spec);
                next = ranges[i].end;
            }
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
    Ok(ranges)
}

/// Engine walls of the scene walls that leave at the start of stage `stage`
/// (0-based).
pub fn leaving(scene: &Scene, stage: usize) -> Checked<Vec<usize>> {
    let stages = super::stage::plan(scene)?;
    let Some(name) = stages.get(stage).map(|s| &s.name) else {
        return Ok(Vec::new());
    };
    let ranges = wall_ranges(scene)?;
    Ok(scene
        .walls
        .iter()
        .zip(ranges)
        .filter(|(spec, _)| spec.leaves.as_ref() == Some(name))
        .flat_map(|(_, walls)| walls)
        .collect())
}

/// The named walls of `scene` with their engine walls, in engine order;
/// checks the names (letters, digits and `_`, unique).
pub fn named_walls(scene: &Scene) -> Checked<Vec<NamedWall>> {
    let ranges = wall_ranges(scene)?;
    let mut named: Vec<NamedWall> = Vec::new();
    for (i, (spec, walls)) in scene.walls.iter().zip(ranges).enumerate() {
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
    // a stage's walls come after those of the stages before it
    named.sort_by_key(|n| n.walls.start);
    Ok(named)
}
