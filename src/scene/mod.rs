//! The scene file (TOML): its model, `--set` overrides, checks that name the
//! file, line and key of every bad value, fills, and the builder of a `World`.

pub mod build;
pub mod check;
pub mod clump;
pub mod error;
pub mod examples;
pub mod fill;
pub mod gradation;
pub mod key;
pub mod layout;
pub mod model;
pub mod overrides;
pub mod rigid;
pub mod source;
pub mod stage;
pub mod tamping;

pub use build::Built;
pub use error::{Origin, SceneError};
pub use key::KeyPath;
pub use model::Scene;
pub use source::SceneSource;

use error::{Invalid, Locator};

/// A parsed scene, ready to build, that still knows where each value came from.
#[derive(Debug, Clone)]
pub struct LoadedScene {
    /// The scene, `--set` values applied.
    pub scene: Scene,
    /// Its text and where its relative paths point.
    pub source: SceneSource,
    locator: Locator,
}

impl LoadedScene {
    /// Parses `source` and applies `sets` (`key.path=value` each).
    pub fn load(source: SceneSource, sets: &[String]) -> Result<Self, SceneError> {
        let mut locator = Locator::new(source.name.clone(), source.text.clone(), Vec::new());
        let mut table: toml::Table = toml::from_str(&source.text)
            .map_err(|e| locator.at_offset(e.span().map(|s| s.start), e.message().to_string()))?;
        let mut overridden = Vec::new();
        for s in sets {
            let key = overrides::apply(&mut table, s).map_err(|problem| SceneError {
                file: source.name.clone(),
                origin: Origin::CommandLine,
                key: String::new(),
                value: None,
                problem,
            })?;
            overridden.push(key);
        }
        locator = Locator::new(source.name.clone(), source.text.clone(), overridden);
        let scene: Scene = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| locator.locate(from_serde(&e)))?;
        Ok(LoadedScene {
            scene,
            source,
            locator,
        })
    }

    /// Builds the world, placing fills; errors are located in the scene file.
    pub fn build(&self) -> Result<Built, SceneError> {
        build::build(&self.scene, &self.source).map_err(|e| self.locator.locate(e))
    }

    /// Checks the materials and interactions alone (no world is built), so an
    /// editor refuses a bad value when it is given, not when the run starts.
    pub fn check_physics(&self) -> Result<(), SceneError> {
        build::physics(&self.scene)
            .map(drop)
            .map_err(|e| self.locator.locate(e))
    }

    /// The measurement spheres a run records, `[output]` checked: what a run
    /// resumed from a checkpoint needs of the scene besides its world.
    pub fn recording(&self) -> Result<Vec<crate::measure::MeasureSphere>, SceneError> {
        build::recording(&self.scene).map_err(|e| self.locator.locate(e))
    }

    /// How the run's headless frames look, `[output.frames]` checked.
    pub fn frame_style(&self) -> Result<crate::view::FrameStyle, SceneError> {
        build::frame_style(&self.scene.output.frames).map_err(|e| self.locator.locate(e))
    }

    /// The tamping cycle of a scene without stages whose world (from a
    /// checkpoint) has `walls` walls, the cycle's last; `None` without `[tamping]`.
    pub fn tamping(&self, walls: usize) -> Result<Option<crate::tamping::Tamping>, SceneError> {
        let tines = self
            .scene
            .tamping
            .as_ref()
            .map_or(0, |t| 2 * t.tines.pairs.len());
        let first_tine = walls.saturating_sub(tines);
        self.tamping_at(first_tine.saturating_sub(1), first_tine, 0.0)
    }

    /// The tamping cycle with the sleeper at engine wall `sleeper` and the
    /// tines from `first_tine` on, starting `start_time` s later than the
    /// scene says; `None` without `[tamping]`.
    pub fn tamping_at(
        &self,
        sleeper: usize,
        first_tine: usize,
        start_time: f64,
    ) -> Result<Option<crate::tamping::Tamping>, SceneError> {
        Ok(self
            .built_tamping()?
            .map(|b| b.placed_at(sleeper, first_tine, start_time)))
    }

    /// The sleeper's and the tines' walls and the cycle of `[tamping]`, the
    /// walls not yet in a world; `None` without `[tamping]`.
    pub fn built_tamping(&self) -> Result<Option<tamping::BuiltTamping>, SceneError> {
        let Some(spec) = &self.scene.tamping else {
            return Ok(None);
        };
        tamping::build(spec, &self.scene.material_names(), &self.source)
            .map(Some)
            .map_err(|e| self.locator.locate(e))
    }

    /// The stages, checked (empty for a scene without stages).
    pub fn stages(&self) -> Result<Vec<crate::stages::Stage>, SceneError> {
        stage::plan(&self.scene).map_err(|e| self.locator.locate(e))
    }

    /// The walls the scene names, with their engine walls (see [`layout`]).
    pub fn named_walls(&self) -> Result<Vec<layout::NamedWall>, SceneError> {
        layout::named_walls(&self.scene).map_err(|e| self.locator.locate(e))
    }

    /// Engine walls that leave the world as stage `index` begins (see
    /// [`layout::leaving`]).
    pub fn walls_leaving(&self, index: usize) -> Result<Vec<usize>, SceneError> {
        layout::leaving(&self.scene, index).map_err(|e| self.locator.locate(e))
    }

    /// What stage `index` adds to `world` when it begins (see
    /// [`build::stage_additions`]).
    pub fn stage_additions(
        &self,
        index: usize,
        world: &crate::dem::World,
    ) -> Result<(crate::dem::Additions, bool, Vec<String>), SceneError> {
        build::stage_additions(&self.scene, &self.source, index, world)
            .map_err(|e| self.locator.locate(e))
    }

    /// What each stage adds to the world, counted without placing anything
    /// (one entry for a scene without stages).
    pub fn stage_loads(&self) -> Result<Vec<build::StageLoad>, SceneError> {
        build::stage_loads(&self.scene, &self.source).map_err(|e| self.locator.locate(e))
    }

    /// The scene as TOML, with every default written out.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.scene).expect("a scene always serialises")
    }
}

/// Turns a serde error with its path into a located problem; an unknown key is
/// placed at the key itself.
fn from_serde(e: &serde_path_to_error::Error<toml::de::Error>) -> Invalid {
    use serde_path_to_error::Segment as S;
    let mut key = KeyPath::default();
    for seg in e.path().iter() {
        key = match seg {
            S::Seq { index } => key.index(*index),
            S::Map { key: k } => key.key(k),
            S::Enum { .. } | S::Unknown => key,
        };
    }
    let message = e.inner().message().to_string();
    if let Some(unknown) = message
        .strip_prefix("unknown field `")
        .and_then(|m| m.split('`').next())
    {
        if key.0.last() != Some(&key::Segment::Key(unknown.to_string())) {
            key = key.key(unknown);
        }
    }
    Invalid::at(key, message)
}
