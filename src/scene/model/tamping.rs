//! The data model of `[tamping]`: the sleeper, the tines and the 13 tamping
//! inputs of `TAMPING.md`, with their defaults, as the scene file spells
//! them. Their ranges are checked where they are built
//! ([`crate::scene::tamping`]).

use serde::{Deserialize, Serialize};

/// `[tamping]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TampingSpec {
    /// The half sleeper.
    pub sleeper: SleeperSpec,
    /// Input 2: the tines and where they go.
    pub tines: TinesSpec,
    /// Input 1: sleeper lift, m.
    #[serde(default = "defaults::lift")]
    pub lift: f64,
    /// Speed of the lift, m/s.
    #[serde(default = "defaults::lift_velocity")]
    pub lift_velocity: f64,
    /// Input 3: how the squeeze moves the tines.
    #[serde(default)]
    pub squeeze: SqueezeSpec,
    /// Input 4: vibration trajectory.
    #[serde(default)]
    pub vibration: VibrationSpec,
    /// Input 5: Hz.
    #[serde(default = "defaults::frequency")]
    pub frequency: f64,
    /// Input 6: m (rad for torsional vibration).
    #[serde(default = "defaults::amplitude")]
    pub amplitude: f64,
    /// Input 7: m/s.
    #[serde(default = "defaults::insertion_velocity")]
    pub insertion_velocity: f64,
    /// Input 8: blade top edge below the (lifted) sleeper bottom, m.
    #[serde(default = "defaults::insertion_depth")]
    pub insertion_depth: f64,
    /// Input 9: squeeze force per tine, N.
    #[serde(default = "defaults::squeeze_force")]
    pub squeeze_force: f64,
    /// Input 10: closest opposing tine tips may come, m (default: the sleeper width).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub squeeze_limit: Option<f64>,
    /// Input 11: s.
    #[serde(default = "defaults::hold_time")]
    pub hold_time: f64,
    /// Input 12: m/s.
    #[serde(default = "defaults::release_velocity")]
    pub release_velocity: f64,
    /// Input 13: m/s.
    #[serde(default = "defaults::withdrawal_velocity")]
    pub withdrawal_velocity: f64,
    /// Fastest squeeze, m/s.
    #[serde(default = "defaults::squeeze_velocity")]
    pub squeeze_velocity: f64,
    /// Servo gain of the squeeze, (0, 1].
    #[serde(default = "defaults::squeeze_gain")]
    pub squeeze_gain: f64,
    /// Time the lowered sleeper settles at the end, s.
    #[serde(default = "defaults::lowering_time")]
    pub lowering_time: f64,
    /// Simulated time the cycle starts at, s: before it the ballast and the
    /// free sleeper settle and the tines wait.
    #[serde(default)]
    pub start_time: f64,
}

mod defaults {
    pub fn lift() -> f64 {
        0.02
    }
    pub fn lift_velocity() -> f64 {
        0.05
    }
    pub fn frequency() -> f64 {
        35.0
    }
    pub fn amplitude() -> f64 {
        0.004
    }
    pub fn insertion_velocity() -> f64 {
        0.5
    }
    pub fn insertion_depth() -> f64 {
        0.015
    }
    pub fn squeeze_force() -> f64 {
        6000.0
    }
    pub fn hold_time() -> f64 {
        1.0
    }
    pub fn release_velocity() -> f64 {
        0.2
    }
    pub fn withdrawal_velocity() -> f64 {
        0.5
    }
    pub fn squeeze_velocity() -> f64 {
        0.15
    }
    pub fn squeeze_gain() -> f64 {
        0.02
    }
    pub fn lowering_time() -> f64 {
        0.1
    }
    pub fn scale() -> f64 {
        0.001
    }
    pub fn vertical() -> [f64; 3] {
        [0.0, 0.0, 1.0]
    }
    pub fn along_track() -> [f64; 3] {
        [1.0, 0.0, 0.0]
    }
    pub fn free_axes() -> [bool; 3] {
        [false, false, true]
    }
}

/// `[tamping.sleeper]`: a box with mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SleeperSpec {
    /// Centre of the bottom face, m.
    pub bottom_center: [f64; 3],
    /// Width along the track, length along the sleeper, depth; m.
    pub size: [f64; 3],
    /// kg.
    pub mass: f64,
    /// Material name.
    pub material: String,
    /// Axes it may move along when free.
    #[serde(default = "defaults::free_axes")]
    pub free_axes: [bool; 3],
    /// World axes it may turn about when free, through its centre of mass
    /// (the box's centre; a uniform box's inertia).
    #[serde(default, skip_serializing_if = "super::is_none_free")]
    pub free_rotation: [bool; 3],
    /// Stage it enters in, in a scene with stages (default: the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage: Option<String>,
}

/// `[tamping.tines]`: one tine design in pairs across the sleeper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TinesSpec {
    /// Closed STL in the tine frame (`ballast tines` writes the standard ones).
    pub stl: String,
    /// STL units to metres.
    #[serde(default = "defaults::scale")]
    pub scale: f64,
    /// Blade height from the tip to its top edge, m.
    pub blade_height: f64,
    /// Material name.
    pub material: String,
    /// Position of each pair along the sleeper (y), m.
    pub pairs: Vec<f64>,
    /// Distance from the sleeper's side face to each tine's shaft axis at the start, m.
    pub opening: f64,
    /// Height of the tips at the start, m (default 20 mm above the sleeper top).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_start: Option<f64>,
    /// Tilt of the STL about the axis along the sleeper through the tip,
    /// degrees, the top leaning towards the sleeper when positive: shapes
    /// the tine only; the squeeze and vibration keep the tine frame.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tilt: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Input 3.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SqueezeSpec {
    /// Straight towards the sleeper.
    #[default]
    Parallel,
    /// Rotation about a horizontal axis along the sleeper, `pivot_height` above the tip.
    Pivot {
        /// m.
        pivot_height: f64,
    },
}

/// Input 4, in the tine frame (x towards the sleeper).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum VibrationSpec {
    /// Along `axis` with `amplitude`.
    Linear {
        /// Axis.
        #[serde(default = "defaults::along_track")]
        axis: [f64; 3],
    },
    /// Two axes, an amplitude for each (replacing `amplitude`) and a phase.
    Elliptical {
        /// Axes.
        axes: [[f64; 3]; 2],
        /// m.
        amplitudes: [f64; 2],
        /// rad.
        phase: f64,
    },
    /// About `axis` through `pivot` (tine frame), amplitude in rad.
    Torsional {
        /// Axis.
        #[serde(default = "defaults::vertical")]
        axis: [f64; 3],
        /// m.
        #[serde(default)]
        pivot: [f64; 3],
    },
    /// Expressions of t (s), f and a: offsets x, y, z (m), or an angle (rad)
    /// about `axis` through `pivot`.
    Expression {
        /// m.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        x: Option<String>,
        /// m.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y: Option<String>,
        /// m.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        z: Option<String>,
        /// rad.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        angle: Option<String>,
        /// Axis of the angle.
        #[serde(default = "defaults::vertical")]
        axis: [f64; 3],
        /// m.
        #[serde(default)]
        pivot: [f64; 3],
    },
}

impl SleeperSpec {
    /// Whether the point `x` lies over or under the sleeper's footprint (its
    /// bottom face's extent across and along the track), where it starts.
    pub fn covers(&self, x: [f64; 3]) -> bool {
        let (c, s) = (self.bottom_center, self.size);
        (x[0] - c[0]).abs() < 0.5 * s[0] && (x[1] - c[1]).abs() < 0.5 * s[1]
    }
}

impl Default for VibrationSpec {
    fn default() -> Self {
        VibrationSpec::Linear {
            axis: defaults::along_track(),
        }
    }
}
