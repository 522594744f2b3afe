//! The recently opened scene files, kept in the user's config folder
//! (`$XDG_CONFIG_HOME/ballast/recent.txt`, else `~/.config/...`).

use std::path::{Path, PathBuf};

/// Files listed at most.
const KEPT: usize = 8;

/// The list file, when a config folder is known.
fn list_file() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(base.join("ballast").join("recent.txt"))
}

/// The recent files, newest first, that still exist.
pub fn load() -> Vec<PathBuf> {
    list_file()
        .and_then(|f| std::fs::read_to_string(f).ok())
        .map(|text| {
            text.lines()
                .map(PathBuf::from)
                .filter(|p| p.exists())
                .collect()
        })
        .unwrap_or_default()
}

/// Puts `path` first in `list` and saves the list (best effort: a config
/// folder that cannot be written only loses the list).
pub fn remember(list: &mut Vec<PathBuf>, path: &Path) {
    let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    list.retain(|p| *p != path);
    list.insert(0, path);
    list.truncate(KEPT);
    if let Some(f) = list_file() {
        let text: String = list.iter().map(|p| format!("{}\n", p.display())).collect();
        let _ = f.parent().map(std::fs::create_dir_all);
        let _ = std::fs::write(f, text);
    }
}
