//! Rigid-body walls that turn: the centre of mass they turn about and their
//! inertia, from the scene or from a closed mesh of uniform density.

use glam::{DMat3, DVec3};

use super::check::{positive, Checked};
use super::error::Invalid;
use super::key::KeyPath;
use crate::dem::clump::Solid;
use crate::dem::{RigidWall, WallShape};

/// A turning body's centre of mass lies this close to a given pivot, as a
/// fraction of the mesh's size.
const PIVOT_TOLERANCE: f64 = 1e-6;

/// Completes `body` (with free rotation axes) for a wall of `shape`: its
/// inertia about the centre of mass, and that centre, which becomes the
/// wall's pivot. `inertia` (principal moments along the reference axes)
/// and `pivot` are the scene's; what is left out comes from the mesh as a
/// solid of uniform density, which then has to be closed. `keys` name the
/// table holding `free_rotation` and `inertia`, and the `pivot` key.
pub fn turning(
    keys: (&KeyPath, &KeyPath),
    mut body: RigidWall,
    inertia: Option<[f64; 3]>,
    shape: &WallShape,
    pivot: Option<DVec3>,
) -> Checked<(RigidWall, DVec3)> {
    let (motion_key, pivot_key) = keys;
    let rotation_key = motion_key.key("free_rotation");
    let WallShape::Mesh(mesh) = shape else {
        return Err(Invalid::at(
            rotation_key,
            "a plane has no centre of mass to turn about: only a mesh wall may rotate",
        ));
    };
    let soup: Vec<[DVec3; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| mesh.vertices[v as usize]))
        .collect();
    let size = mesh.reach_from(mesh.vertices[0]).max(f64::MIN_POSITIVE);
    let solid = Solid::from_soup(&soup, 1e-9 * size).map(|s| s.mass_properties());
    let need_mesh = |what: &str, key: &str, error: String| {
        Invalid::at(
            rotation_key.clone(),
            format!("turning needs {what}: give `{key}`, or use a closed mesh ({error})"),
        )
    };
    let centre = match (pivot, &solid) {
        (Some(p), Ok(m))
            if inertia.is_none() && p.distance(m.centroid) > PIVOT_TOLERANCE * size =>
        {
            return Err(Invalid::new(
                pivot_key.clone(),
                format!("{:?}", p.to_array()),
                format!(
                    "a rigid body turns about its centre of mass, {:?} for this mesh: \
                     leave pivot out, or give inertia too (the pivot is then the centre of mass)",
                    m.centroid.to_array()
                ),
            ));
        }
        (Some(p), _) => p,
        (None, Ok(m)) => m.centroid,
        (None, Err(e)) => return Err(need_mesh("its centre of mass", "pivot", e.to_string())),
    };
    body.inertia = match (inertia, &solid) {
        (Some(moments), _) => principal_inertia(&motion_key.key("inertia"), moments)?,
        (None, Ok(m)) => m.inertia * (body.mass / m.volume),
        (None, Err(e)) => return Err(need_mesh("its inertia", "inertia", e.to_string())),
    };
    Ok((body, centre))
}

/// Principal moments a real body can have: positive, none above the sum of the other two.
fn principal_inertia(key: &KeyPath, moments: [f64; 3]) -> Checked<DMat3> {
    for (i, m) in moments.into_iter().enumerate() {
        positive(key.index(i), m, "kg m²")?;
    }
    let [a, b, c] = moments;
    if a > b + c || b > a + c || c > a + b {
        return Err(Invalid::new(
            key.clone(),
            format!("{moments:?}"),
            "allowed: no moment above the sum of the other two (a real body)",
        ));
    }
    Ok(DMat3::from_diagonal(DVec3::from_array(moments)))
}

/// Axis flags as a 0/1 mask.
pub fn axes(free: [bool; 3]) -> DVec3 {
    DVec3::from_array(free.map(|f| if f { 1.0 } else { 0.0 }))
}
