//! The scene being edited: its text as opened plus the changes made in the
//! app, each a `key.path=value` assignment exactly as `--set` takes it, so
//! every edit is checked by the same validation as the command line and a
//! bad value changes nothing.

use std::path::{Path, PathBuf};

use ballast::scene::tamping::BuiltTamping;
use ballast::scene::{LoadedScene, SceneSource};

/// An open scene and its unsaved changes.
pub struct Document {
    source: SceneSource,
    sets: Vec<String>,
    /// The scene with every change applied (always valid).
    pub loaded: LoadedScene,
    /// Where it was opened from or last saved to (none for an embedded example).
    pub path: Option<PathBuf>,
    /// Whether there are changes not saved.
    pub dirty: bool,
    /// The saved state runs continue from (a checkpoint opened or saved),
    /// instead of the scene's initial state.
    pub checkpoint: Option<PathBuf>,
    /// The scene's sleeper, tines and cycle as `[tamping]` builds them (none
    /// without it), or why they cannot be built; kept from the check of
    /// each change, so the editors never rebuild them per frame.
    pub tamping: Result<Option<BuiltTamping>, String>,
}

impl Document {
    /// Opens `source`.
    pub fn open(source: SceneSource, path: Option<PathBuf>) -> Result<Self, String> {
        let loaded = LoadedScene::load(source.clone(), &[]).map_err(|e| e.to_string())?;
        let tamping = loaded.built_tamping().map_err(|e| e.to_string());
        Ok(Document {
            tamping,
            source,
            sets: Vec::new(),
            loaded,
            path,
            dirty: false,
            checkpoint: None,
        })
    }

    /// Opens a checkpoint: the scene it was written from, runs continuing
    /// from its state (relative paths in that scene resolve beside it).
    pub fn open_checkpoint(path: &Path) -> Result<Self, String> {
        let saved = ballast::run::checkpoint::read(path).map_err(|e| e.to_string())?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let source = SceneSource::from_text(&path.display().to_string(), &saved.scene, &dir);
        let mut doc = Document::open(source, None)?;
        doc.checkpoint = Some(path.to_path_buf());
        Ok(doc)
    }

    /// Opens a scene file or a checkpoint, whichever `path` is.
    pub fn open_any(path: &Path) -> Result<Self, String> {
        if ballast::run::checkpoint::is_checkpoint(path) {
            Document::open_checkpoint(path)
        } else {
            Document::open_file(path)
        }
    }

    /// Opens a scene file.
    pub fn open_file(path: &Path) -> Result<Self, String> {
        let source = SceneSource::from_file(path).map_err(|e| e.to_string())?;
        Document::open(source, Some(path.to_path_buf()))
    }

    /// The scene's name, for the title bar.
    pub fn name(&self) -> &str {
        &self.source.name
    }

    /// Sets `key` to `value` (TOML), or says why the scene refuses it and
    /// leaves the scene as it was.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), String> {
        let assignment = format!("{key}={value}");
        let mut sets: Vec<String> = self
            .sets
            .iter()
            .filter(|s| s.split_once('=').is_none_or(|(k, _)| k != key))
            .cloned()
            .collect();
        sets.push(assignment);
        let loaded = LoadedScene::load(self.source.clone(), &sets).map_err(|e| e.to_string())?;
        // the physics and the tamping table are checked when they are built,
        // not when they are read
        loaded.check_physics().map_err(|e| e.to_string())?;
        let tamping = loaded.built_tamping().map_err(|e| e.to_string())?;
        self.tamping = Ok(tamping);
        self.sets = sets;
        self.loaded = loaded;
        self.dirty = true;
        Ok(())
    }

    /// Writes the scene, changes applied, to `path`; it becomes the
    /// document's file.
    pub fn save(&mut self, path: &Path) -> Result<(), String> {
        std::fs::write(path, self.loaded.to_toml())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        self.path = Some(path.to_path_buf());
        self.dirty = false;
        Ok(())
    }
}
