//! The parametric tine: a blade plate on a square shaft, written as a closed
//! STL so a tine can be redesigned and rerun without a CAD package. The
//! standard designs in `tines/` come from here (`ballast tines`).
//!
//! Tine frame: the blade faces +x (the squeeze direction of a front tine),
//! spans y, its lowest point (the tip) is at z = 0 and the shaft axis is the
//! z axis. Millimetres in the STL (`scale = 0.001`), metres here.

use glam::DVec3;

/// Dimensions of a tine, m (slant in degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TineDesign {
    /// Blade width across the sleeper (y).
    pub blade_width: f64,
    /// Blade height (z) from the tip to the top edge.
    pub blade_height: f64,
    /// Blade thickness along the squeeze (x).
    pub thickness: f64,
    /// Slant of the blade's underside about y, degrees: the face towards the
    /// sleeper is this much shorter at the bottom (0 = square).
    pub slant: f64,
    /// Shaft length above the blade.
    pub shaft_length: f64,
    /// Side of the square shaft section.
    pub shaft_section: f64,
}

/// The standard designs: name, design, what it is.
pub fn standard() -> [(&'static str, TineDesign, &'static str); 3] {
    let flat = TineDesign {
        blade_width: 0.065,
        blade_height: 0.17,
        thickness: 0.02,
        slant: 0.0,
        shaft_length: 0.25,
        shaft_section: 0.04,
    };
    [
        ("flat", flat, "standard flat blade, 65 mm × 170 mm"),
        (
            "wide",
            TineDesign {
                blade_width: 0.09,
                ..flat
            },
            "wide blade, 90 mm × 170 mm",
        ),
        (
            "slanted",
            TineDesign { slant: 5.0, ..flat },
            "slanted-plate blade, underside slanted 5°",
        ),
    ]
}

impl TineDesign {
    /// Why the design cannot be built, if it cannot.
    pub fn check(&self) -> Result<(), String> {
        let positive = [
            ("blade_width", self.blade_width),
            ("blade_height", self.blade_height),
            ("thickness", self.thickness),
            ("shaft_length", self.shaft_length),
            ("shaft_section", self.shaft_section),
        ];
        if let Some((name, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            return Err(format!("{name} = {v}: allowed > 0 m"));
        }
        if !(0.0..45.0).contains(&self.slant) {
            return Err(format!("slant = {}: allowed 0 ≤ slant < 45°", self.slant));
        }
        let drop = self.thickness * self.slant.to_radians().tan();
        if drop >= self.blade_height {
            return Err("the slant cuts through the whole blade; make it smaller".into());
        }
        if self.shaft_section > self.blade_width.min(self.blade_height) {
            return Err("shaft_section: allowed at most the blade width and height".into());
        }
        Ok(())
    }

    /// Closed triangle soup (outward normals) of blade and shaft, m.
    pub fn soup(&self) -> Vec<[DVec3; 3]> {
        let (hx, hy) = (0.5 * self.thickness, 0.5 * self.blade_width);
        let drop = self.thickness * self.slant.to_radians().tan();
        let h = self.blade_height;
        // blade: bottom rises by `drop` towards +x
        let blade = [
            DVec3::new(-hx, -hy, 0.0),
            DVec3::new(hx, -hy, drop),
            DVec3::new(hx, hy, drop),
            DVec3::new(-hx, hy, 0.0),
            DVec3::new(-hx, -hy, h),
            DVec3::new(hx, -hy, h),
            DVec3::new(hx, hy, h),
            DVec3::new(-hx, hy, h),
        ];
        let s = 0.5 * self.shaft_section;
        let top = h + self.shaft_length;
        let shaft = [
            DVec3::new(-s, -s, h),
            DVec3::new(s, -s, h),
            DVec3::new(s, s, h),
            DVec3::new(-s, s, h),
            DVec3::new(-s, -s, top),
            DVec3::new(s, -s, top),
            DVec3::new(s, s, top),
            DVec3::new(-s, s, top),
        ];
        let mut soup = hexahedron(&blade);
        soup.extend(hexahedron(&shaft));
        soup
    }

    /// Binary STL in millimetres.
    pub fn stl_bytes(&self) -> Vec<u8> {
        crate::io::stl::soup_bytes(&self.soup(), 1e3)
    }
}

/// The design as TOML, written next to its STL: the dimensions a scene needs
/// (`blade_height`) and how to rebuild it.
pub fn describe(name: &str, d: &TineDesign, what: &str) -> String {
    format!(
        "# Tine {name}: {what}. STL in millimetres (scale = 0.001), tine frame:\n\
         # blade facing +x, tip at z = 0, shaft along z. Rebuild with\n\
         # ballast tines --name {name} --blade-width {} --blade-height {} --thickness {} --slant {} --shaft-length {} --shaft-section {}\n\
         blade_width = {}\nblade_height = {}\nthickness = {}\nslant = {}\nshaft_length = {}\nshaft_section = {}\n",
        d.blade_width, d.blade_height, d.thickness, d.slant, d.shaft_length, d.shaft_section,
        d.blade_width, d.blade_height, d.thickness, d.slant, d.shaft_length, d.shaft_section,
    )
}

/// Closed, outward triangle soup of the axis-aligned box `lo`–`hi` (a sleeper).
pub fn cuboid(lo: DVec3, hi: DVec3) -> Vec<[DVec3; 3]> {
    let corner = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    hexahedron(&[
        corner(lo.x, lo.y, lo.z),
        corner(hi.x, lo.y, lo.z),
        corner(hi.x, hi.y, lo.z),
        corner(lo.x, hi.y, lo.z),
        corner(lo.x, lo.y, hi.z),
        corner(hi.x, lo.y, hi.z),
        corner(hi.x, hi.y, hi.z),
        corner(lo.x, hi.y, hi.z),
    ])
}

/// Twelve outward triangles of a hexahedron with corners bottom 0–3, top 4–7
/// (each face counter-clockwise seen from above).
fn hexahedron(v: &[DVec3; 8]) -> Vec<[DVec3; 3]> {
    const QUADS: [[usize; 4]; 6] = [
        [0, 3, 2, 1], // bottom
        [4, 5, 6, 7], // top
        [0, 1, 5, 4], // −y
        [1, 2, 6, 5], // +x
        [2, 3, 7, 6], // +y
        [3, 0, 4, 7], // −x
    ];
    QUADS
        .iter()
        .flat_map(|q| [[v[q[0]], v[q[1]], v[q[2]]], [v[q[0]], v[q[2]], v[q[3]]]])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::clump::Solid;

    /// Every standard tine is a closed, outward solid of the expected volume.
    #[test]
    fn standard_tines_are_closed_solids() {
        for (name, d, _) in standard() {
            d.check().unwrap();
            let blade_only = TineDesign {
                shaft_length: 1e-9,
                ..d
            };
            let solid = Solid::from_soup(&blade_only.soup()[..12], 1e-12).unwrap();
            let drop = d.thickness * d.slant.to_radians().tan();
            let volume = d.blade_width * d.thickness * (d.blade_height - 0.5 * drop);
            let got = solid.mass_properties().volume;
            assert!((got - volume).abs() < 1e-12, "{name}: {got} vs {volume}");
        }
    }
}
