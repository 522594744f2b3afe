//! Vibration trajectories superposed on a tine's motion through every phase:
//! linear along an axis, elliptical (two axes and a phase), torsional about a
//! pivot axis, or user expressions of t. Everything is in the tine's own frame
//! (a back tine is its front twin turned half round), so opposing tines
//! vibrate as mirror images.

use std::f64::consts::TAU;

use exmex::prelude::*;
use exmex::FlatEx;
use glam::{DQuat, DVec3};

/// Variables a vibration expression may use, in the alphabetical order exmex
/// evaluates them in: a (amplitude, tamping.amplitude), f (frequency, Hz), t (s).
pub const EXPRESSION_VARIABLES: [&str; 3] = ["a", "f", "t"];

/// How a tine vibrates (frequency and amplitude are the tamping inputs).
#[derive(Debug, Clone)]
pub enum Vibration {
    /// u(t) = A sin(2π f t) along `axis`.
    Linear {
        /// Unit axis, tine frame.
        axis: DVec3,
    },
    /// u(t) = A₁ sin(2π f t) a₁ + A₂ sin(2π f t + φ) a₂.
    Elliptical {
        /// Unit axes, tine frame.
        axes: [DVec3; 2],
        /// Amplitude along each, m.
        amplitudes: [f64; 2],
        /// Phase of the second, rad.
        phase: f64,
    },
    /// θ(t) = A sin(2π f t) about `axis` through `pivot`.
    Torsional {
        /// Unit axis, tine frame.
        axis: DVec3,
        /// A point on the axis, tine frame (relative to the tine's origin), m.
        pivot: DVec3,
    },
    /// Offsets x(t), y(t), z(t) in the tine frame, m.
    Offsets(Box<[FlatEx<f64>; 3]>),
    /// Angle(t) about `axis` through `pivot`, rad.
    Angle {
        /// The expression.
        angle: Box<FlatEx<f64>>,
        /// Unit axis, tine frame.
        axis: DVec3,
        /// A point on the axis, tine frame, m.
        pivot: DVec3,
    },
}

/// Where vibration puts a tine at a time, relative to its unvibrated pose, in
/// its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shake {
    /// Translation, m.
    pub offset: DVec3,
    /// Rotation about `pivot`.
    pub rotation: DQuat,
    /// Point the rotation is about, relative to the tine's origin, m.
    pub pivot: DVec3,
}

impl Vibration {
    /// Parses an expression of `a`, `f` and `t`; the error says what is wrong.
    pub fn parse(text: &str) -> Result<FlatEx<f64>, String> {
        let e = exmex::parse::<f64>(text).map_err(|e| format!("not an expression: {e}"))?;
        if let Some(v) = e
            .var_names()
            .iter()
            .find(|v| !EXPRESSION_VARIABLES.contains(&v.as_str()))
        {
            return Err(format!(
                "unknown variable '{v}'; allowed: t (s), f (frequency, Hz), a (amplitude), and constants such as PI"
            ));
        }
        Ok(e)
    }

    /// The shake at time `t` of a vibration at `frequency` with `amplitude`.
    pub fn at(&self, t: f64, frequency: f64, amplitude: f64) -> Shake {
        let wave = |phase: f64| (TAU * frequency * t + phase).sin();
        let still = Shake {
            offset: DVec3::ZERO,
            rotation: DQuat::IDENTITY,
            pivot: DVec3::ZERO,
        };
        match self {
            Vibration::Linear { axis } => Shake {
                offset: *axis * (amplitude * wave(0.0)),
                ..still
            },
            Vibration::Elliptical {
                axes,
                amplitudes,
                phase,
            } => Shake {
                offset: axes[0] * (amplitudes[0] * wave(0.0))
                    + axes[1] * (amplitudes[1] * wave(*phase)),
                ..still
            },
            Vibration::Torsional { axis, pivot } => Shake {
                rotation: DQuat::from_axis_angle(*axis, amplitude * wave(0.0)),
                pivot: *pivot,
                ..still
            },
            Vibration::Offsets(e) => {
                let v = |x: &FlatEx<f64>| evaluate(x, t, frequency, amplitude);
                Shake {
                    offset: DVec3::new(v(&e[0]), v(&e[1]), v(&e[2])),
                    ..still
                }
            }
            Vibration::Angle { angle, axis, pivot } => Shake {
                rotation: DQuat::from_axis_angle(*axis, evaluate(angle, t, frequency, amplitude)),
                pivot: *pivot,
                ..still
            },
        }
    }

    /// Largest speed of any point within `reach` of the tine's origin, m/s,
    /// sampled finely over one period for expressions (used to bound the time step).
    pub fn max_speed(&self, frequency: f64, amplitude: f64, reach: f64) -> f64 {
        let w = TAU * frequency;
        match self {
            Vibration::Linear { .. } => w * amplitude,
            Vibration::Elliptical { amplitudes, .. } => w * (amplitudes[0] + amplitudes[1]),
            Vibration::Torsional { pivot, .. } => w * amplitude * (reach + pivot.length()),
            Vibration::Offsets(_) | Vibration::Angle { .. } => {
                const SAMPLES: usize = 2000;
                let period = 1.0 / frequency;
                let h = period / SAMPLES as f64;
                let reach = match self {
                    Vibration::Angle { pivot, .. } => reach + pivot.length(),
                    _ => 0.0,
                };
                (0..SAMPLES)
                    .map(|k| {
                        let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
                        let (a, b) = (
                            self.at(t0, frequency, amplitude),
                            self.at(t1, frequency, amplitude),
                        );
                        let turn = (b.rotation * a.rotation.inverse())
                            .to_scaled_axis()
                            .length();
                        ((b.offset - a.offset).length() + turn * reach) / h
                    })
                    .fold(0.0, f64::max)
                    * 1.5
            }
        }
    }
}

fn evaluate(e: &FlatEx<f64>, t: f64, frequency: f64, amplitude: f64) -> f64 {
    // values in the order of the variables the expression uses (alphabetical)
    let values: Vec<f64> = e
        .var_names()
        .iter()
        .map(|v| match v.as_str() {
            "a" => amplitude,
            "f" => frequency,
            _ => t,
        })
        .collect();
    e.eval(&values).unwrap_or(f64::NAN)
}
