//! `shape = "clump"` bodies: a closed STL read as a solid, its exact mass
//! properties, and a bubble-packed sphere template placed at the body's pose.

use glam::{DQuat, DVec3};

use super::check::{absent, finite, positive, Checked};
use super::error::Invalid;
use super::key::KeyPath;
use super::model::BodySpec;
use super::source::SceneSource;
use crate::dem::clump::{bubble_pack, ClumpSpec, PackError, PackSpec, Solid};

/// Detail controls when a scene does not give them (`DESIGN.md`'s example).
const DEFAULT_RATIO: f64 = 0.3;
const DEFAULT_SMOOTHNESS: f64 = 150.0;

/// Builds the clump of body `key`, of `material` with `density`; returns it
/// and a line describing its template.
pub fn clump_body(
    key: &KeyPath,
    spec: &BodySpec,
    material: usize,
    density: f64,
    source: &SceneSource,
) -> Checked<(ClumpSpec, String)> {
    absent(
        key.key("radius"),
        &spec.radius,
        "shape = \"clump\" (its spheres come from the STL)",
    )?;
    let stl = spec.stl.clone().ok_or_else(|| {
        Invalid::at(
            key.key("stl"),
            "missing; shape = \"clump\" needs a closed STL",
        )
    })?;
    let scale = positive(
        key.key("scale"),
        spec.scale.unwrap_or(1.0),
        "(STL units to metres)",
    )?;
    let bad_stl = |e: String| Invalid::new(key.key("stl"), format!("\"{stl}\""), e);
    let bytes = source.read_relative(&stl).map_err(bad_stl)?;
    let soup = crate::io::stl::read_placed(&bytes, scale, DQuat::IDENTITY, DVec3::ZERO)
        .map_err(bad_stl)?;
    let size = soup
        .iter()
        .flatten()
        .fold(0.0f64, |m, p| m.max(p.abs().max_element()));
    let solid = Solid::from_soup(&soup, 1e-9 * size)
        .map_err(|e| bad_stl(format!("not a closed solid: {e}")))?;
    let pack = PackSpec {
        min_radius_ratio: spec.min_radius_ratio.unwrap_or(DEFAULT_RATIO),
        smoothness: spec.smoothness.unwrap_or(DEFAULT_SMOOTHNESS),
    };
    let packing = bubble_pack(&solid, pack).map_err(|e| match e {
        PackError::Ratio(v) => Invalid::new(
            key.key("min_radius_ratio"),
            v,
            "allowed: 0 < min_radius_ratio <= 1",
        ),
        PackError::Smoothness(v) => {
            Invalid::new(key.key("smoothness"), v, "allowed: 0 <= smoothness < 180")
        }
    })?;
    let orientation = match spec.orientation {
        None => DQuat::IDENTITY,
        Some([w, x, y, z]) => {
            let q = DQuat::from_xyzw(x, y, z, w);
            if !(q.is_finite() && q.length() > 0.0) {
                return Err(Invalid::new(
                    key.key("orientation"),
                    format!("{:?}", [w, x, y, z]),
                    "allowed: a non-zero quaternion w, x, y, z",
                ));
            }
            q.normalize()
        }
    };
    let mass = solid.mass_properties();
    // the body frame is the principal frame; the STL frame is rotated from it
    let to_principal = mass.axes.inverse();
    let r = packing.report;
    let line = format!(
        "{key}: clump of {} spheres from {stl}: volume {:.3e} m³, template volume error {:.1} %, inertia error {:.1} %, surface error mean {:.2} mm, max {:.2} mm",
        r.spheres,
        mass.volume,
        100.0 * r.volume_error,
        100.0 * r.inertia_error,
        1e3 * r.surface_error_mean,
        1e3 * r.surface_error_max
    );
    Ok((
        ClumpSpec {
            members: packing
                .spheres
                .iter()
                .map(|(o, r)| (to_principal * *o, *r))
                .collect(),
            material,
            mass: density * mass.volume,
            inertia: mass.principal * density,
            position: finite(key.key("position"), spec.position)?,
            orientation: orientation * mass.axes,
            velocity: finite(key.key("velocity"), spec.velocity)?,
            angular_velocity: finite(key.key("angular_velocity"), spec.angular_velocity)?,
        },
        line,
    ))
}
