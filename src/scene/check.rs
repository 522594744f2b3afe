//! Small range checks shared by everything that reads a scene; each names the
//! key and the allowed range when it fails.

use glam::{DQuat, DVec3};

use super::error::Invalid;
use super::key::KeyPath;
use crate::dem::{Allowed, DemError};

/// Result of checking one value.
pub type Checked<T> = Result<T, Invalid>;

/// `value > 0` and finite.
pub fn positive(key: KeyPath, value: f64, unit: &str) -> Checked<f64> {
    bounded(key, value, value > 0.0, "> 0", unit)
}

/// STL units to metres, 1 when not given.
pub fn stl_scale(key: KeyPath, value: Option<f64>) -> Checked<f64> {
    positive(key, value.unwrap_or(1.0), "(STL units to metres)")
}

/// `value` within one of the engine's ranges, in the engine's words.
pub fn allowed(key: KeyPath, value: f64, rule: &Allowed) -> Checked<f64> {
    if (rule.holds)(value) {
        Ok(value)
    } else {
        Err(Invalid::new(key, value, format!("allowed: {}", rule.text)))
    }
}

/// `value >= 0` and finite.
pub fn non_negative(key: KeyPath, value: f64, unit: &str) -> Checked<f64> {
    bounded(key, value, value >= 0.0, ">= 0", unit)
}

/// `lo <= value <= hi`.
pub fn within(key: KeyPath, value: f64, lo: f64, hi: f64, unit: &str) -> Checked<f64> {
    bounded(
        key,
        value,
        (lo..=hi).contains(&value),
        &format!("{lo} to {hi}"),
        unit,
    )
}

fn bounded(key: KeyPath, value: f64, ok: bool, bound: &str, unit: &str) -> Checked<f64> {
    if ok && value.is_finite() {
        Ok(value)
    } else {
        let allowed = format!("allowed: {bound} {unit}");
        Err(Invalid::new(key, value, allowed.trim_end()))
    }
}

/// Every component finite.
pub fn finite(key: KeyPath, v: [f64; 3]) -> Checked<DVec3> {
    let d = DVec3::from_array(v);
    if d.is_finite() {
        Ok(d)
    } else {
        Err(Invalid::new(
            key,
            format!("{v:?}"),
            "allowed: finite numbers",
        ))
    }
}

/// A finite, non-zero direction, normalised.
pub fn direction(key: KeyPath, v: [f64; 3]) -> Checked<DVec3> {
    let d = finite(key.clone(), v)?;
    if d.length() > 0.0 {
        Ok(d.normalize())
    } else {
        Err(Invalid::new(
            key,
            format!("{v:?}"),
            "allowed: a non-zero direction",
        ))
    }
}

/// A unit quaternion from `[w, x, y, z]` (normalised; identity when not given).
pub fn orientation(key: KeyPath, value: Option<[f64; 4]>) -> Checked<DQuat> {
    let Some([w, x, y, z]) = value else {
        return Ok(DQuat::IDENTITY);
    };
    let q = DQuat::from_xyzw(x, y, z, w);
    if q.is_finite() && q.length() > 0.0 {
        Ok(q.normalize())
    } else {
        Err(Invalid::new(
            key,
            format!("{:?}", [w, x, y, z]),
            "allowed: a non-zero quaternion w, x, y, z",
        ))
    }
}

/// A key that must be given for this kind of table.
pub fn required<T: Clone>(key: KeyPath, value: &Option<T>, for_what: &str) -> Checked<T> {
    value
        .clone()
        .ok_or_else(|| Invalid::at(key, format!("missing; {for_what} needs it")))
}

/// A key that must not be given for this kind of table.
pub fn absent<T>(key: KeyPath, value: &Option<T>, for_what: &str) -> Checked<()> {
    match value {
        Some(_) => Err(Invalid::at(
            key,
            format!("not used by {for_what}; remove it"),
        )),
        None => Ok(()),
    }
}

/// Index of the material called `name`.
pub fn material(key: KeyPath, name: &str, names: &[String]) -> Checked<usize> {
    names.iter().position(|n| n == name).ok_or_else(|| {
        Invalid::new(
            key,
            format!("\"{name}\""),
            format!("unknown material; allowed: {}", quoted(names)),
        )
    })
}

/// `"a", "b", "c"`.
pub fn quoted(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// An engine parameter error, placed under the scene table `at`.
pub fn from_engine(at: KeyPath, e: DemError) -> Invalid {
    match e {
        DemError::InvalidParameter {
            key,
            value,
            allowed,
            ..
        } => Invalid::new(at.key(key), value, format!("allowed: {allowed}")),
        other => Invalid::at(at, other.to_string()),
    }
}
