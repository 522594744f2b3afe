//! Clumps in scenes: a closed stone STL read as a solid, its exact mass
//! properties and a bubble-packed sphere template, placed (and scaled) as
//! `shape = "clump"` bodies or fills.

use glam::{DQuat, DVec3};
use rand::Rng;

use super::check::{self, absent, finite, orientation, Checked};
use super::error::Invalid;
use super::key::KeyPath;
use super::model::BodySpec;
use super::source::SceneSource;
use crate::dem::clump::{bubble_pack, ClumpSpec, PackError, PackSpec, Solid};
use crate::stones::measure;

/// Detail controls when a scene does not give them (`DESIGN.md`'s example).
const DEFAULT_RATIO: f64 = 0.3;
const DEFAULT_SMOOTHNESS: f64 = 150.0;

/// A stone ready to become clumps of any size.
#[derive(Debug, Clone)]
pub struct StoneTemplate {
    /// Members in the principal frame, relative to the centre of mass, m.
    members: Vec<(DVec3, f64)>,
    /// Volume, m³.
    volume: f64,
    /// Principal moments per unit density, m⁵.
    inertia: DVec3,
    /// Principal frame → STL frame.
    axes: DQuat,
    /// Smallest square sieve it passes, m.
    pub sieve_size: f64,
    /// Largest distance of a member's surface from the centre of mass, m.
    pub bounding_radius: f64,
    /// What the template is and how well it fits its STL.
    pub description: String,
}

impl StoneTemplate {
    /// Reads the STL at `stl` (key `key`), scales it to metres and packs it.
    pub fn load(
        key: &KeyPath,
        stl: &str,
        scale: f64,
        pack: PackSpec,
        source: &SceneSource,
        ratio_key: KeyPath,
        smoothness_key: KeyPath,
    ) -> Checked<Self> {
        let bad_stl = |e: String| Invalid::new(key.clone(), format!("\"{stl}\""), e);
        let (soup, size) = source
            .read_stl(stl, scale, DQuat::IDENTITY, DVec3::ZERO)
            .map_err(bad_stl)?;
        let solid = Solid::from_soup(&soup, 1e-9 * size)
            .map_err(|e| bad_stl(format!("not a closed solid: {e}")))?;
        let packing = bubble_pack(&solid, pack).map_err(|e| match e {
            PackError::Ratio(v) => {
                Invalid::new(ratio_key.clone(), v, "allowed: 0 < min_radius_ratio <= 1")
            }
            PackError::Smoothness(v) => {
                Invalid::new(smoothness_key.clone(), v, "allowed: 0 <= smoothness < 180")
            }
        })?;
        let mass = solid.mass_properties();
        let to_principal = mass.axes.inverse();
        let members: Vec<(DVec3, f64)> = packing
            .spheres
            .iter()
            .map(|(o, r)| (to_principal * *o, *r))
            .collect();
        let r = packing.report;
        Ok(StoneTemplate {
            bounding_radius: members.iter().map(|(o, r)| o.length() + r).fold(0.0, f64::max),
            members,
            volume: mass.volume,
            inertia: mass.principal,
            axes: mass.axes,
            sieve_size: measure(&solid).sieve_size,
            description: format!(
                "{} spheres from {stl}: volume {:.3e} m³, template volume error {:.1} %, inertia error {:.1} %, surface error mean {:.2} mm, max {:.2} mm",
                r.spheres,
                mass.volume,
                100.0 * r.volume_error,
                100.0 * r.inertia_error,
                1e3 * r.surface_error_mean,
                1e3 * r.surface_error_max
            ),
        })
    }

    /// Volume of the stone, m³.
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// A clump of this stone enlarged by `factor`, placed as `at` says.
    pub fn clump(&self, factor: f64, density: f64, material: usize, at: Placement) -> ClumpSpec {
        ClumpSpec {
            members: self
                .members
                .iter()
                .map(|(o, r)| (*o * factor, r * factor))
                .collect(),
            material,
            mass: density * self.volume * factor.powi(3),
            inertia: self.inertia * (density * factor.powi(5)),
            position: at.position,
            orientation: at.orientation * self.axes,
            velocity: at.velocity,
            angular_velocity: at.angular_velocity,
        }
    }
}

/// Where a clump goes and how it moves at the start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Centre of mass, m.
    pub position: DVec3,
    /// Rotation of the STL frame.
    pub orientation: DQuat,
    /// m/s.
    pub velocity: DVec3,
    /// World frame, rad/s.
    pub angular_velocity: DVec3,
}

/// Detail controls of a body or fill, checked.
pub fn pack_spec(ratio: Option<f64>, smoothness: Option<f64>) -> PackSpec {
    PackSpec {
        min_radius_ratio: ratio.unwrap_or(DEFAULT_RATIO),
        smoothness: smoothness.unwrap_or(DEFAULT_SMOOTHNESS),
    }
}

/// A uniformly random rotation (Shoemake).
pub fn random_rotation(rng: &mut impl Rng) -> DQuat {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    DQuat::from_xyzw(
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    )
    .normalize()
}

/// The clump of `shape = "clump"` body `key`, of `material` with `density`,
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
    let scale = check::stl_scale(key.key("scale"), spec.scale)?;
    let pack = pack_spec(spec.min_radius_ratio, spec.smoothness);
    let template = StoneTemplate::load(
        &key.key("stl"),
        &stl,
        scale,
        pack,
        source,
        key.key("min_radius_ratio"),
        key.key("smoothness"),
    )?;
    let orientation = orientation(key.key("orientation"), spec.orientation)?;
    let at = Placement {
        position: finite(key.key("position"), spec.position)?,
        orientation,
        velocity: finite(key.key("velocity"), spec.velocity)?,
        angular_velocity: finite(key.key("angular_velocity"), spec.angular_velocity)?,
    };
    let clump = template.clump(1.0, density, material, at);
    Ok((clump, format!("{key}: clump of {}", template.description)))
}
