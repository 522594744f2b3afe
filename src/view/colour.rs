//! Colour maps: a perceptually ordered ramp for measured quantities and a
//! fixed palette for materials.

/// The quantity a sphere is coloured by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColourBy {
    /// Its material, from a fixed palette.
    #[default]
    Material,
    /// Speed of its body, m/s.
    Velocity,
    /// Distance its body has moved since a reference state, m.
    Displacement,
    /// Number of distinct bodies and walls its body touches.
    Contacts,
    /// Sum of the contact force magnitudes on its body, N.
    Force,
}

impl ColourBy {
    /// Every choice, in menu order.
    pub const ALL: [ColourBy; 5] = [
        ColourBy::Material,
        ColourBy::Velocity,
        ColourBy::Displacement,
        ColourBy::Contacts,
        ColourBy::Force,
    ];

    /// The name on the command line and in menus.
    pub fn name(self) -> &'static str {
        match self {
            ColourBy::Material => "material",
            ColourBy::Velocity => "velocity",
            ColourBy::Displacement => "displacement",
            ColourBy::Contacts => "contacts",
            ColourBy::Force => "force",
        }
    }

    /// The unit of the legend.
    pub fn unit(self) -> &'static str {
        match self {
            ColourBy::Material => "",
            ColourBy::Velocity => "m/s",
            ColourBy::Displacement => "m",
            ColourBy::Contacts => "contacts",
            ColourBy::Force => "N",
        }
    }
}

named_choices!(ColourBy, "colouring");

/// Stops of the ramp (viridis at eighths, from its published hex values), sRGB.
const RAMP: [[f32; 3]; 9] = [
    [0.267, 0.004, 0.329],
    [0.278, 0.176, 0.482],
    [0.231, 0.322, 0.545],
    [0.173, 0.447, 0.557],
    [0.129, 0.569, 0.549],
    [0.157, 0.682, 0.502],
    [0.369, 0.788, 0.384],
    [0.678, 0.863, 0.188],
    [0.992, 0.906, 0.145],
];

/// The ramp's colour at `s` in [0, 1] (clamped), as sRGB components.
pub fn ramp(s: f32) -> [f32; 3] {
    let x = s.clamp(0.0, 1.0) * (RAMP.len() - 1) as f32;
    let i = (x.floor() as usize).min(RAMP.len() - 2);
    let t = x - i as f32;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

/// Stone-like tones for materials 0, 1, 2, … (sRGB), cycling.
const MATERIALS: [[f32; 3]; 6] = [
    [0.62, 0.60, 0.57],
    [0.80, 0.52, 0.30],
    [0.40, 0.55, 0.70],
    [0.55, 0.70, 0.45],
    [0.75, 0.45, 0.55],
    [0.85, 0.78, 0.45],
];

/// The palette colour of material `m` (sRGB).
pub fn material(m: usize) -> [f32; 3] {
    MATERIALS[m % MATERIALS.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_runs_from_its_first_stop_to_its_last_and_clamps() {
        assert_eq!(ramp(0.0), RAMP[0]);
        assert_eq!(ramp(1.0), RAMP[8]);
        assert_eq!(ramp(-3.0), RAMP[0]);
        assert_eq!(ramp(7.0), RAMP[8]);
        let mid = ramp(0.5);
        assert!((mid[1] - RAMP[4][1]).abs() < 1e-6);
    }

    #[test]
    fn names_parse_back() {
        for c in ColourBy::ALL {
            assert_eq!(c.name().parse::<ColourBy>(), Ok(c));
        }
        assert!("speed"
            .parse::<ColourBy>()
            .unwrap_err()
            .contains("velocity"));
    }
}
