//! Traffic loading on the sleeper (thesis 5.3, figure 5.8): each axle that
//! passes gives one cycle of two sine pulses, a large downward one (the share
//! of the axle load this sleeper carries) and a smaller upward one (the
//! neighbouring sleepers loaded). The cycle lasts the time between two axles.

use std::f64::consts::PI;

/// Checked traffic inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Traffic {
    /// Peak downward force on the sleeper, N.
    pub down: f64,
    /// Peak upward force on the sleeper, N.
    pub up: f64,
    /// One cycle: axle spacing / train speed, s.
    pub period: f64,
    /// Number of cycles.
    pub cycles: u32,
}

impl Traffic {
    /// Time all cycles take, s.
    pub fn duration(&self) -> f64 {
        self.period * f64::from(self.cycles)
    }

    /// Vertical force on the sleeper `t` seconds after the loading began, N
    /// (negative down): the downward half sine over the first half of each
    /// cycle, the upward one over the second; zero outside the cycles.
    pub fn force(&self, t: f64) -> f64 {
        if !(0.0..self.duration()).contains(&t) {
            return 0.0;
        }
        let half = 2.0 * (t / self.period).fract();
        if half < 1.0 {
            -self.down * (PI * half).sin()
        } else {
            self.up * (PI * (half - 1.0)).sin()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulses_peak_at_the_quarter_cycles_and_stop_after_the_last() {
        let t = Traffic {
            down: 100.0,
            up: 20.0,
            period: 0.1,
            cycles: 3,
        };
        assert!((t.force(0.025) + 100.0).abs() < 1e-9);
        assert!((t.force(0.075) - 20.0).abs() < 1e-9);
        assert!((t.force(0.225) + 100.0).abs() < 1e-9);
        assert_eq!(t.force(0.31), 0.0);
        assert_eq!(t.force(-0.01), 0.0);
        assert!((t.duration() - 0.3).abs() < 1e-15);
    }
}
