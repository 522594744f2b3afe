//! An orbit camera about a target in a z-up world, and the fixed named
//! views that make frames reproducible. wgpu's clip space (depth 0..1).

use glam::{Mat4, Vec3};

/// Elevation is kept short of the poles, where "up" stops being defined.
const MAX_PITCH: f32 = 89.5_f32 * std::f32::consts::PI / 180.0;
/// Vertical field of view, radians.
const FOV_Y: f32 = 0.6;
/// Margin around the bounds when a view frames them.
const MARGIN: f32 = 1.08;

/// Fixed views of a scene (x along the track, y along the sleeper, z up).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NamedView {
    /// Oblique, from the front left and above.
    #[default]
    Iso,
    /// Cross-section along the sleeper: looking along the track (+x).
    Section,
    /// From the side: looking across the track (+y).
    Side,
    /// From above.
    Top,
}

impl NamedView {
    /// Every view, in menu order.
    pub const ALL: [NamedView; 4] = [
        NamedView::Iso,
        NamedView::Section,
        NamedView::Side,
        NamedView::Top,
    ];

    /// The name on the command line and in menus.
    pub fn name(self) -> &'static str {
        match self {
            NamedView::Iso => "iso",
            NamedView::Section => "section",
            NamedView::Side => "side",
            NamedView::Top => "top",
        }
    }

    /// Azimuth and elevation of the eye seen from the target, radians.
    fn angles(self) -> (f32, f32) {
        use std::f32::consts::{FRAC_PI_2, PI};
        match self {
            NamedView::Iso => (-PI / 3.0, PI / 6.0),
            NamedView::Section => (PI, 0.0),
            NamedView::Side => (-FRAC_PI_2, 0.0),
            NamedView::Top => (-FRAC_PI_2, MAX_PITCH),
        }
    }
}

named_choices!(NamedView, "view");

/// A camera orbiting `target` at `distance`, azimuth `yaw` about z and
/// elevation `pitch`, both radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The point looked at, m.
    pub target: Vec3,
    /// Eye to target, m.
    pub distance: f32,
    /// Azimuth of the eye about z, radians.
    pub yaw: f32,
    /// Elevation of the eye, radians.
    pub pitch: f32,
}

impl Camera {
    /// The named view framing the box `min..max` whole.
    pub fn framing(min: Vec3, max: Vec3, view: NamedView) -> Self {
        let (yaw, pitch) = view.angles();
        let radius = (0.5 * (max - min).length()).max(1e-3);
        Camera {
            target: 0.5 * (min + max),
            distance: MARGIN * radius / (0.5 * FOV_Y).sin(),
            yaw,
            pitch,
        }
    }

    /// Unit vector from the target towards the eye.
    fn backward(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(cp * cy, cp * sy, sp)
    }

    /// Where the eye is, m.
    pub fn eye(&self) -> Vec3 {
        self.target + self.distance * self.backward()
    }

    /// World to clip space for a viewport of `aspect` = width / height.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        let view = glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Z);
        let near = 0.01 * self.distance;
        let far = 100.0 * self.distance;
        let proj = glam::camera::rh::proj::directx::perspective(FOV_Y, aspect.max(1e-3), near, far);
        proj * view
    }

    /// Turns the eye about the target by `yaw` and `pitch` radians.
    pub fn orbit(&mut self, yaw: f32, pitch: f32) {
        self.yaw = (self.yaw + yaw).rem_euclid(std::f32::consts::TAU);
        self.pitch = (self.pitch + pitch).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Moves eye and target across the view by fractions of the view height.
    pub fn pan(&mut self, right: f32, up: f32) {
        let back = self.backward();
        let r = Vec3::Z.cross(back).normalize_or_zero();
        let u = back.cross(r);
        let height = 2.0 * self.distance * (0.5 * FOV_Y).tan();
        self.target += height * (-right * r + up * u);
    }

    /// Moves the eye towards the target (`factor` < 1) or away (> 1).
    pub fn zoom(&mut self, factor: f32) {
        self.distance = (self.distance * factor).clamp(1e-3, 1e4);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Normalised device coordinates of `p`.
    fn ndc(c: &Camera, p: Vec3) -> Vec3 {
        let q = c.view_projection(1.0) * p.extend(1.0);
        q.truncate() / q.w
    }

    #[test]
    fn a_framing_view_sees_every_corner_of_its_box() {
        let (min, max) = (Vec3::new(0.0, -1.0, 0.0), Vec3::new(0.6, 1.5, 0.8));
        for view in NamedView::ALL {
            let c = Camera::framing(min, max, view);
            for i in 0..8 {
                let p = Vec3::new(
                    if i & 1 == 0 { min.x } else { max.x },
                    if i & 2 == 0 { min.y } else { max.y },
                    if i & 4 == 0 { min.z } else { max.z },
                );
                let d = ndc(&c, p);
                assert!(d.x.abs() <= 1.0 && d.y.abs() <= 1.0, "{view}: {p} at {d}");
                assert!((0.0..=1.0).contains(&d.z), "{view}: depth {}", d.z);
            }
        }
    }

    #[test]
    fn the_section_view_looks_along_the_track_with_z_up() {
        let c = Camera::framing(Vec3::ZERO, Vec3::ONE, NamedView::Section);
        let centre = ndc(&c, Vec3::splat(0.5));
        let higher = ndc(&c, Vec3::new(0.5, 0.5, 0.9));
        let further_along = ndc(&c, Vec3::new(0.9, 0.5, 0.5));
        let across = ndc(&c, Vec3::new(0.5, 0.9, 0.5));
        assert!(higher.y > centre.y + 0.1);
        assert!((further_along.x - centre.x).abs() < 1e-5 && further_along.z > centre.z);
        // looking along +x, +y is to the left
        assert!(across.x < centre.x - 0.1);
    }

    #[test]
    fn orbit_keeps_the_eye_off_the_poles_and_zoom_moves_it() {
        let mut c = Camera::framing(Vec3::ZERO, Vec3::ONE, NamedView::Iso);
        c.orbit(0.0, 10.0);
        assert_eq!(c.pitch, MAX_PITCH);
        let d = c.distance;
        c.zoom(0.5);
        assert_eq!(c.distance, 0.5 * d);
        let t = c.target;
        c.pan(0.1, 0.0);
        let height = 2.0 * c.distance * (0.5 * FOV_Y).tan();
        assert!(((c.target - t).length() - 0.1 * height).abs() < 1e-5);
        // panning sideways moves across the view, not along it
        assert!((c.target - t).dot(c.eye() - c.target).abs() < 1e-5);
    }
}
