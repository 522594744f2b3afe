//! The simulation box: where periodic axes wrap and how distances see their images.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// An axis-aligned box; periodic axes wrap, the others only seed the grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// Lower corner, m.
    pub min: DVec3,
    /// Upper corner, m.
    pub max: DVec3,
    /// Which axes are periodic.
    pub periodic: [bool; 3],
}

impl Domain {
    /// A non-periodic box.
    pub fn new(min: DVec3, max: DVec3) -> Self {
        Domain {
            min,
            max,
            periodic: [false; 3],
        }
    }

    /// The same box with the given periodic axes.
    pub fn with_periodic(mut self, periodic: [bool; 3]) -> Self {
        self.periodic = periodic;
        self
    }

    /// Edge lengths, m.
    pub fn size(&self) -> DVec3 {
        self.max - self.min
    }

    /// True when at least one axis wraps.
    pub fn any_periodic(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// Minimum-image form of a separation vector.
    #[inline(always)]
    pub fn min_image(&self, mut d: DVec3) -> DVec3 {
        let size = self.size();
        for axis in 0..3 {
            if self.periodic[axis] {
                let l = size[axis];
                d[axis] -= l * (d[axis] / l).round();
            }
        }
        d
    }

    /// Maps a position back into the primary cell on periodic axes.
    pub fn wrap(&self, mut p: DVec3) -> DVec3 {
        let size = self.size();
        for axis in 0..3 {
            if self.periodic[axis] {
                let l = size[axis];
                let offset = p[axis] - self.min[axis];
                let mut wrapped = offset - l * (offset / l).floor();
                if wrapped >= l {
                    wrapped -= l;
                }
                p[axis] = self.min[axis] + wrapped;
            }
        }
        p
    }
}
