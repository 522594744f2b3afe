//! The range a setting allows, with the words an error gives it: one home
//! for each rule, read by the engine's checks and by the scene's.

use super::error::DemError;

/// A setting's allowed values.
#[derive(Debug, Clone, Copy)]
pub struct Allowed {
    /// The setting's name, as scenes and the API spell it.
    pub key: &'static str,
    /// Whether a value is allowed.
    pub holds: fn(f64) -> bool,
    /// The allowed values, in words ("0 <= local_damping < 1").
    pub text: &'static str,
}

impl Allowed {
    /// `value`, or the engine's error naming the setting and its range.
    pub fn check(&self, value: f64) -> Result<f64, DemError> {
        if (self.holds)(value) {
            Ok(value)
        } else {
            Err(DemError::InvalidParameter {
                what: self.key.into(),
                key: self.key,
                value,
                allowed: self.text.into(),
            })
        }
    }
}
