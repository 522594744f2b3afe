//! The data model of `[[stages]]`: each stage's name, kind, criteria,
//! traffic and friction, as the scene file spells them.

use serde::{Deserialize, Serialize};

/// `[[stages]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageSpec {
    /// Name: letters, digits, `_` and `-` (it names the stage's checkpoint).
    pub name: String,
    /// What the stage does.
    #[serde(default)]
    pub kind: StageKindName,
    /// Completion criteria (settle: required; load: after the cycles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until: Option<UntilSpec>,
    /// Load: the traffic cycles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traffic: Option<TrafficSpec>,
    /// Friction coefficient of every interaction while the stage runs (the
    /// scene's come back when it ends), e.g. 0 to compact a bed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
}

/// Stage kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StageKindName {
    /// Run until the criteria hold.
    #[default]
    Settle,
    /// Traffic cycles on the sleeper, then the criteria.
    Load,
    /// The tamping cycle.
    Tamp,
}

/// `until = { ... }` of a stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UntilSpec {
    /// Longest the stage runs, s.
    pub max_time: f64,
    /// Shortest the stage runs, s.
    #[serde(default)]
    pub min_time: f64,
    /// Total kinetic energy at most, J.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kinetic_energy: Option<f64>,
    /// Fastest body at most, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// Mean unbalanced force / mean contact force at most.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unbalanced_force: Option<f64>,
    /// Net force on the sleeper / its weight at most.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sleeper_unbalanced: Option<f64>,
    /// Solid fraction of every measurement sphere at least.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solid_fraction: Option<f64>,
    /// Steps between readings.
    #[serde(default = "default_check_every")]
    pub check_every: u64,
}

fn default_check_every() -> u64 {
    1000
}

/// `traffic = { ... }` of a load stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrafficSpec {
    /// Axle load, N.
    pub axle_load: f64,
    /// Share of the axle load on the modelled sleeper, (0, 1].
    #[serde(default = "default_share")]
    pub share: f64,
    /// Upward pulse / downward pulse, [0, 1].
    #[serde(default = "default_uplift")]
    pub uplift: f64,
    /// m/s.
    pub train_speed: f64,
    /// m.
    pub axle_spacing: f64,
    /// Number of cycles (axles).
    pub cycles: u32,
}

/// Half the axle on one rail, about half of that on the sleeper under the wheel.
fn default_share() -> f64 {
    0.25
}

fn default_uplift() -> f64 {
    0.1
}
