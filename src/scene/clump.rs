//! Clumps in scenes: a closed stone STL read as a solid, its exact mass
//! properties and a bubble-packed sphere template, placed (and scaled) as
//! `shape = "clump"` bodies or fills.

use std::collections::HashMap;
use std::rc::Rc;
use std::sync::Arc;

use glam::{DQuat, DVec3};
use rand::Rng;

use super::check::{self, absent, finite, orientation, Checked};
use super::error::Invalid;
use super::fill::PlacedSphere;
use super::key::KeyPath;
use super::model::BodySpec;
use super::source::SceneSource;
use crate::dem::clump::{
    bubble_pack, union_mass_properties, ClumpSpec, MassProperties, PackError, PackReport, PackSpec,
    ScaledSurface, Solid, Surface,
};
use crate::stones::measure;

/// Relative volume bound the mass properties of a sphere union are refined to.
const UNION_TOLERANCE: f64 = 5e-3;

/// Detail controls when a scene does not give them (`DESIGN.md`'s example).
const DEFAULT_RATIO: f64 = 0.3;
const DEFAULT_SMOOTHNESS: f64 = 150.0;

/// A rigid template ready to become clumps of any size: members in its
/// principal frame and its mass properties per unit density.
#[derive(Debug, Clone)]
pub struct ClumpTemplate {
    /// Members in the principal frame, relative to the centre of mass, m.
    members: Vec<(DVec3, f64)>,
    /// Volume, m³.
    volume: f64,
    /// Principal moments per unit density, m⁵.
    inertia: DVec3,
    /// Principal frame → the frame the template was given in.
    axes: DQuat,
    /// The solid's surface in the principal frame (none for a union of spheres).
    surface: Option<Arc<Surface>>,
    /// Largest distance of a member's surface from the centre of mass, m.
    pub bounding_radius: f64,
    /// What the template is and how well its mass properties are known.
    pub description: String,
}

impl ClumpTemplate {
    /// `centred` members (given axes, relative to the centroid) of a solid
    /// with `mass` properties and, when it has one, that `surface`.
    fn new(
        centred: &[(DVec3, f64)],
        mass: &MassProperties,
        surface: Option<Arc<Surface>>,
        description: String,
    ) -> Self {
        let to_principal = mass.axes.inverse();
        let members: Vec<(DVec3, f64)> = centred
            .iter()
            .map(|(o, r)| (to_principal * *o, *r))
            .collect();
        ClumpTemplate {
            bounding_radius: members
                .iter()
                .map(|(o, r)| o.length() + r)
                .fold(0.0, f64::max),
            members,
            volume: mass.volume,
            inertia: mass.principal,
            axes: mass.axes,
            surface,
            description,
        }
    }

    /// The rigid union of `spheres` (centre, radius in the clump's frame,
    /// key `key`), its mass properties bounded as `union_mass_properties` says.
    pub fn from_spheres(key: &KeyPath, spheres: &[[f64; 4]]) -> Checked<Self> {
        if spheres.is_empty() {
            return Err(Invalid::at(
                key.clone(),
                "allowed: at least one [x, y, z, radius]",
            ));
        }
        let members = spheres
            .iter()
            .enumerate()
            .map(|(i, &[x, y, z, r])| {
                let at = key.index(i);
                let c = finite(at.clone(), [x, y, z])?;
                Ok((
                    c,
                    check::positive(at, r, "m (the fourth number is the radius)")?,
                ))
            })
            .collect::<Checked<Vec<_>>>()?;
        let m = union_mass_properties(&members, UNION_TOLERANCE);
        let description = format!(
            "union of {} spheres: volume {:.4e} m³ ± {:.2} %, principal moments ± {:.2} %, centroid ± {:.2e} m (rigorous bounds)",
            members.len(),
            m.properties.volume,
            100.0 * m.volume_bound / m.properties.volume,
            100.0 * m.moment_bound / m.properties.principal.min_element(),
            m.centroid_bound
        );
        let centred: Vec<(DVec3, f64)> = members
            .iter()
            .map(|(c, r)| (*c - m.properties.centroid, *r))
            .collect();
        Ok(ClumpTemplate::new(
            &centred,
            &m.properties,
            None,
            description,
        ))
    }

    /// Volume of the solid, m³.
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// How many spheres each clump of it has.
    pub fn member_count(&self) -> usize {
        self.members.len()
    }

    /// Radius of its largest member, m.
    pub fn largest_member(&self) -> f64 {
        self.members.iter().map(|m| m.1).fold(0.0, f64::max)
    }

    /// Its members, `factor` times as large, placed relative to the centre
    /// of mass of the clump that `clump` makes turned by `turn`: where that
    /// clump's members will be.
    pub fn spheres(&self, factor: f64, turn: DQuat) -> impl Iterator<Item = PlacedSphere> + '_ {
        let orientation = turn * self.axes;
        self.members.iter().map(move |(o, r)| PlacedSphere {
            position: orientation * (*o * factor),
            radius: r * factor,
        })
    }

    /// A clump of this template enlarged by `factor`, placed as `at` says.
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
            surface: self.surface.as_ref().map(|s| ScaledSurface {
                surface: Arc::clone(s),
                scale: factor,
            }),
        }
    }
}

/// A stone: the bubble-packed template of a closed STL and its sieve size.
#[derive(Debug, Clone)]
pub struct StoneTemplate {
    /// The clump template, mass properties exact from the STL.
    pub template: ClumpTemplate,
    /// Smallest square sieve it passes, m.
    pub sieve_size: f64,
}

impl StoneTemplate {
    /// Reads the STL at `stl` (key `key`), scales it to metres and packs it.
    fn load(
        key: &KeyPath,
        stl: &str,
        scale: f64,
        pack: PackSpec,
        source: &SceneSource,
        [ratio_key, smoothness_key]: [KeyPath; 2],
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
        let r = packing.report;
        let description = format!(
            "{} spheres from {stl}: volume {:.3e} m³, template volume error {:.1} %, inertia error {:.1} %, surface error mean {:.2} mm, max {:.2} mm",
            r.spheres,
            mass.volume,
            100.0 * r.volume_error,
            100.0 * r.inertia_error,
            1e3 * r.surface_error_mean,
            1e3 * r.surface_error_max
        );
        Ok(StoneTemplate {
            template: ClumpTemplate::new(
                &packing.spheres,
                &mass,
                Some(Arc::new(Surface::of_solid(&solid, &mass))),
                description,
            ),
            sieve_size: measure(&solid).sieve_size,
        })
    }
}

/// Sieve size over volume-equivalent diameter of the closed STL at `stl`
/// (what a fill of spheres standing in for these stones divides its sieve
/// sizes by to keep their volume); the STL is read, not packed.
pub fn sieve_ratio(source: &SceneSource, stl: &str) -> Result<f64, String> {
    let (soup, size) = source.read_stl(stl, 1.0, DQuat::IDENTITY, DVec3::ZERO)?;
    let solid = Solid::from_soup(&soup, 1e-9 * size)
        .map_err(|e| format!("{stl}: not a closed solid: {e}"))?;
    let volume = solid.mass_properties().volume;
    let equivalent = (6.0 * volume / std::f64::consts::PI).cbrt();
    Ok(measure(&solid).sieve_size / equivalent)
}

/// How well the template of the closed STL at `stl` (STL units times
/// `scale` to metres) packed as `pack` says represents the stone.
pub fn pack_report(
    source: &SceneSource,
    stl: &str,
    scale: f64,
    pack: PackSpec,
) -> Result<PackReport, String> {
    let (soup, size) = source.read_stl(stl, scale, DQuat::IDENTITY, DVec3::ZERO)?;
    let solid = Solid::from_soup(&soup, 1e-9 * size)
        .map_err(|e| format!("{stl}: not a closed solid: {e}"))?;
    bubble_pack(&solid, pack)
        .map(|p| p.report)
        .map_err(|e| format!("{stl}: cannot pack it: {e:?}"))
}

/// The stone templates of one build, so that a stone several bodies or fills
/// name with the same scale and detail is read and packed once.
#[derive(Debug, Default)]
pub struct TemplateCache {
    packed: HashMap<(String, [u64; 3]), Rc<StoneTemplate>>,
}

impl TemplateCache {
    /// The template of the STL at `stl` (key `key`) scaled by `scale` and
    /// packed as `pack` says; packed now unless an earlier use packed it.
    pub fn get(
        &mut self,
        key: &KeyPath,
        stl: &str,
        scale: f64,
        pack: PackSpec,
        source: &SceneSource,
        detail_keys: [KeyPath; 2],
    ) -> Checked<Rc<StoneTemplate>> {
        let id = (
            stl.to_string(),
            [scale, pack.min_radius_ratio, pack.smoothness].map(f64::to_bits),
        );
        if let Some(t) = self.packed.get(&id) {
            return Ok(Rc::clone(t));
        }
        let t = Rc::new(StoneTemplate::load(
            key,
            stl,
            scale,
            pack,
            source,
            detail_keys,
        )?);
        self.packed.insert(id, Rc::clone(&t));
        Ok(t)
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
    cache: &mut TemplateCache,
) -> Checked<(ClumpSpec, String)> {
    absent(
        key.key("radius"),
        &spec.radius,
        "shape = \"clump\" (its spheres come from the STL or from spheres)",
    )?;
    let template = match (&spec.stl, &spec.spheres) {
        (Some(stl), None) => {
            let scale = check::stl_scale(key.key("scale"), spec.scale)?;
            let pack = pack_spec(spec.min_radius_ratio, spec.smoothness);
            let stone = cache.get(
                &key.key("stl"),
                stl,
                scale,
                pack,
                source,
                [key.key("min_radius_ratio"), key.key("smoothness")],
            )?;
            stone.template.clone()
        }
        (None, Some(spheres)) => {
            let given = "spheres (those keys pack an STL)";
            absent(key.key("scale"), &spec.scale, given)?;
            absent(key.key("min_radius_ratio"), &spec.min_radius_ratio, given)?;
            absent(key.key("smoothness"), &spec.smoothness, given)?;
            ClumpTemplate::from_spheres(&key.key("spheres"), spheres)?
        }
        (Some(_), Some(_)) => {
            return Err(Invalid::at(
                key.key("spheres"),
                "give either stl or spheres, not both",
            ))
        }
        (None, None) => return Err(Invalid::at(
            key.key("stl"),
            "missing; shape = \"clump\" needs a closed STL, or spheres = [[x, y, z, radius], ...]",
        )),
    };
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
