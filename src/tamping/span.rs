//! How long a tamping cycle lasts, known before it runs: every phase but the
//! squeeze (and the release that undoes it) runs a set distance at a set
//! speed, or for a set time; the squeeze stops when its force is reached,
//! between one vibration period and the whole room to the squeezing limit.
//! The insertion is measured from where the sleeper was built: a sleeper
//! that sinks into the bed before the cycle lengthens it a little.

use super::cycle::{CycleInputs, TinePlacement};

/// Shortest, likely and longest durations of something, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    /// Shortest, s.
    pub low: f64,
    /// Likely, s.
    pub likely: f64,
    /// Longest, s.
    pub high: f64,
}

impl Span {
    /// A duration known exactly.
    pub fn exactly(seconds: f64) -> Span {
        Span {
            low: seconds,
            likely: seconds,
            high: seconds,
        }
    }
}

impl std::ops::Add for Span {
    type Output = Span;
    fn add(self, other: Span) -> Span {
        Span {
            low: self.low + other.low,
            likely: self.likely + other.likely,
            high: self.high + other.high,
        }
    }
}

/// How much slower than its top speed a squeezing tine likely travels the
/// whole room, at most: the servo slows it as the bed's resistance nears the
/// force. In `half_track_small` the slowest tine crossed its 26 mm in 0.40 s
/// against 0.26 s at 0.1 m/s.
pub const SERVO_SLOWDOWN: f64 = 2.0;

/// The cycle of `inputs` with tines placed at `tines`, from its start to its
/// end: the slowest tine sets it, since the sleeper is lowered once every
/// tine is out, and it likely crosses the whole room (of four or more tines
/// one meets the least resistance).
pub fn cycle_span(inputs: &CycleInputs, tines: &[TinePlacement]) -> Span {
    let lift = Span::exactly(inputs.lift / inputs.lift_velocity);
    let slowest = tines
        .iter()
        .map(|t| tine_span(inputs, t))
        .reduce(|a, b| Span {
            low: a.low.max(b.low),
            likely: a.likely.max(b.likely),
            high: a.high.max(b.high),
        })
        .unwrap_or(Span::exactly(0.0));
    lift + slowest + Span::exactly(inputs.lowering_time)
}

/// One tine from the start of its insertion to the end of its withdrawal.
fn tine_span(inputs: &CycleInputs, t: &TinePlacement) -> Span {
    let tip_end = t.sleeper_bottom + inputs.lift - inputs.insertion_depth - t.blade_height;
    let depth = (t.origin.z - tip_end).max(0.0);
    let room = (t.limit_x - t.origin.x).abs();
    let period = 1.0 / inputs.frequency;
    let across = room / inputs.squeeze_velocity;
    let squeeze = Span {
        low: period,
        likely: across.max(period),
        high: (SERVO_SLOWDOWN * across).max(period),
    };
    let back = room / inputs.release_velocity;
    let release = Span {
        low: 0.0,
        likely: back,
        high: back,
    };
    Span::exactly(depth / inputs.insertion_velocity)
        + squeeze
        + Span::exactly(inputs.hold_time)
        + release
        + Span::exactly(depth / inputs.withdrawal_velocity)
}

#[cfg(test)]
mod tests {
    use glam::{DQuat, DVec3};

    use super::*;
    use crate::tamping::{SqueezeMotion, Vibration};

    #[test]
    fn the_fixed_phases_add_up_and_the_squeeze_spans_a_period_to_twice_the_room() {
        let inputs = CycleInputs {
            lift: 0.02,
            lift_velocity: 0.1,
            squeeze_motion: SqueezeMotion::Parallel,
            vibration: Vibration::Linear { axis: DVec3::X },
            frequency: 40.0,
            amplitude: 0.004,
            insertion_velocity: 0.5,
            insertion_depth: 0.015,
            squeeze_force: 6000.0,
            hold_time: 0.2,
            release_velocity: 0.2,
            withdrawal_velocity: 1.0,
            squeeze_velocity: 0.1,
            squeeze_gain: 0.5,
            lowering_time: 0.1,
        };
        // tip 0.3 m above a sleeper bottom at 0.2 m, blades 0.05 m: 0.135 m down once lifted;
        // 0.03 m of room to the squeezing limit
        let tine = TinePlacement {
            origin: DVec3::new(0.0, 0.0, 0.3),
            frame: DQuat::IDENTITY,
            blade_height: 0.05,
            limit_x: 0.03,
            sleeper_bottom: 0.2,
        };
        let span = cycle_span(&inputs, &[tine]);
        let down = 0.3 - (0.2 + 0.02 - 0.015 - 0.05);
        let fixed = 0.02 / 0.1 + down / 0.5 + 0.2 + down / 1.0 + 0.1;
        let tol = 1e-12;
        assert!((span.low - (fixed + 1.0 / 40.0)).abs() < tol, "{span:?}");
        assert!(
            (span.likely - (fixed + 0.03 / 0.1 + 0.03 / 0.2)).abs() < tol,
            "{span:?}"
        );
        assert!(
            (span.high - (fixed + 2.0 * 0.03 / 0.1 + 0.03 / 0.2)).abs() < tol,
            "{span:?}"
        );
    }
}
