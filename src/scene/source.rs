//! Where a scene's text and the files it names (STL meshes) come from: a
//! folder on disk, or the examples embedded in the binary.

use std::path::{Component, Path, PathBuf};

use glam::{DQuat, DVec3};

use super::error::{Origin, SceneError};
use super::examples;

/// How relative paths in a scene are resolved.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Base {
    /// Relative to this folder on disk.
    Dir(PathBuf),
    /// Relative to this folder of the embedded assets.
    Embedded(&'static str),
}

/// A scene's text and where its relative paths point.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneSource {
    /// Name for messages: the path as given, or `example:NAME`.
    pub name: String,
    /// TOML text.
    pub text: String,
    base: Base,
}

impl SceneSource {
    /// Reads a scene file.
    pub fn from_file(path: &Path) -> Result<Self, SceneError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: name.clone(),
            origin: Origin::Scene,
            key: String::new(),
            value: None,
            problem: format!("cannot read the scene file: {e}"),
        })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(SceneSource {
            name,
            text,
            base: Base::Dir(dir),
        })
    }

    /// A scene given as text, with relative paths resolved against `dir`.
    pub fn from_text(name: &str, text: &str, dir: &Path) -> Self {
        SceneSource {
            name: name.to_string(),
            text: text.to_string(),
            base: Base::Dir(dir.to_path_buf()),
        }
    }

    /// Another scene text named `name` whose relative paths point where
    /// this one's do.
    pub fn with_text(&self, name: &str, text: &str) -> Self {
        SceneSource {
            name: name.to_string(),
            text: text.to_string(),
            base: self.base.clone(),
        }
    }

    /// One of the embedded example scenes.
    pub fn example(name: &str) -> Result<Self, SceneError> {
        let text = examples::scene_text(name).ok_or_else(|| SceneError {
            file: format!("example:{name}"),
            origin: Origin::Scene,
            key: String::new(),
            value: None,
            problem: format!(
                "no such example; the examples are: {}",
                examples::names().collect::<Vec<_>>().join(", ")
            ),
        })?;
        Ok(SceneSource {
            name: format!("example:{name}"),
            text: text.to_string(),
            base: Base::Embedded(examples::SCENE_DIR),
        })
    }

    /// Reads the STL the scene names at `relative` and places its triangles
    /// (`position + orientation · (scale · v)`); returns them and the largest
    /// coordinate magnitude, which sets the welding tolerance.
    pub fn read_stl(
        &self,
        relative: &str,
        scale: f64,
        orientation: DQuat,
        position: DVec3,
    ) -> Result<(Vec<[DVec3; 3]>, f64), String> {
        let bytes = self.read_relative(relative)?;
        let soup = crate::io::stl::read_placed(&bytes, scale, orientation, position)?;
        let size = soup
            .iter()
            .flatten()
            .fold(0.0f64, |m, p| m.max(p.abs().max_element()));
        Ok((soup, size))
    }

    /// Reads a file the scene names by a path relative to the scene.
    pub fn read_relative(&self, relative: &str) -> Result<Vec<u8>, String> {
        match &self.base {
            Base::Dir(dir) => {
                let path = dir.join(relative);
                std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))
            }
            // an absolute path (a tine the app imported) is never an embedded asset
            Base::Embedded(_) if Path::new(relative).is_absolute() => {
                std::fs::read(relative).map_err(|e| format!("cannot read {relative}: {e}"))
            }
            Base::Embedded(dir) => {
                let path = normalise(&Path::new(dir).join(relative));
                examples::asset(&path)
                    .map(<[u8]>::to_vec)
                    .ok_or_else(|| format!("{path} is not among the embedded assets"))
            }
        }
    }
}

/// `a/b/../c` → `a/c`, with `/` separators (embedded asset keys).
fn normalise(path: &Path) -> String {
    let mut parts: Vec<String> = Vec::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                parts.pop();
            }
            Component::Normal(p) => parts.push(p.to_string_lossy().into_owned()),
            _ => {}
        }
    }
    parts.join("/")
}
