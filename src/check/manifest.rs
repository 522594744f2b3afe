//! A baseline's manifest: what was run to make it, and the tolerances a user
//! declared for outputs meant to differ across platforms.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::compare::Tolerance;
use super::CheckError;
use crate::scene::LoadedScene;

/// File name of a manifest inside a baseline folder.
pub const FILE: &str = "manifest.toml";

/// `manifest.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The scene as named on the command line (path or `example:NAME`).
    pub scene: String,
    /// CRC-32 of the scene with its `--set` values applied, hex.
    pub scene_hash: String,
    /// Program version that blessed it.
    pub program: String,
    /// Date it was blessed, YYYY-MM-DD (UTC).
    pub date: String,
    /// Steps run.
    pub steps: u64,
    /// `--set` values applied to the scene.
    #[serde(default)]
    pub sets: Vec<String>,
    /// Per output file, per column: allowed deviation (bitwise where absent).
    #[serde(default)]
    pub tolerances: BTreeMap<String, BTreeMap<String, Tolerance>>,
}

impl Manifest {
    /// A manifest blessed now by this program.
    pub fn new(
        scene: String,
        scene_hash: String,
        steps: u64,
        sets: Vec<String>,
        tolerances: BTreeMap<String, BTreeMap<String, Tolerance>>,
    ) -> Self {
        Manifest {
            scene,
            scene_hash,
            program: env!("CARGO_PKG_VERSION").to_string(),
            date: today(),
            steps,
            sets,
            tolerances,
        }
    }

    /// Reads and checks a manifest.
    pub fn read(path: &Path) -> Result<Self, CheckError> {
        let text = std::fs::read_to_string(path).map_err(|source| CheckError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let bad = |message: String| CheckError::Manifest {
            path: path.to_path_buf(),
            message,
        };
        let m: Manifest = toml::from_str(&text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start].matches('\n').count() + 1)
                .map(|l| format!("line {l}: "))
                .unwrap_or_default();
            bad(format!("{line}{}", e.message()))
        })?;
        for (file, columns) in &m.tolerances {
            if !super::OUTPUTS.contains(&file.as_str()) {
                return Err(bad(format!(
                    "tolerances for \"{file}\": allowed files: {}",
                    super::OUTPUTS.join(", ")
                )));
            }
            for (column, t) in columns {
                if !(t.abs >= 0.0 && t.rel >= 0.0 && t.abs.is_finite() && t.rel.is_finite()) {
                    return Err(bad(format!(
                        "tolerance of {file} column {column}: abs and rel must be finite and >= 0"
                    )));
                }
            }
        }
        Ok(m)
    }

    /// Writes the manifest.
    pub fn write(&self, path: &Path) -> Result<(), CheckError> {
        let text = format!(
            "# Baseline of `ballast check`; refresh with `ballast check {} --bless`.\n\
             # Add per-column tolerances under [tolerances.\"FILE\"], e.g.\n\
             # [tolerances.\"history.csv\"]\n\
             # kinetic_energy = {{ abs = 1e-12, rel = 1e-9 }}\n\n{}",
            self.scene,
            toml::to_string(self).expect("a manifest always serialises")
        );
        std::fs::write(path, text).map_err(|source| CheckError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

/// CRC-32 (hex) of the resolved scene.
pub fn scene_hash(loaded: &LoadedScene) -> String {
    format!("{:08x}", crc32fast::hash(loaded.to_toml().as_bytes()))
}

/// Today's UTC date, YYYY-MM-DD.
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Proleptic Gregorian date of a day count since 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

#[cfg(test)]
mod tests {
    use super::civil_from_days;

    #[test]
    fn dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(20_435), (2025, 12, 13));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
    }
}
