//! The scene's walls (planes, boxes, cylinders, meshes) and their motion
//! (prescribed paths, velocities, servos, rigid bodies).

use glam::DVec3;

use crate::dem::{Motion, Path, RigidWall, Servo, TriMesh, Wall, WallShape};
use crate::scene::check::{self, direction, finite, non_negative, positive, required, Checked};
use crate::scene::error::Invalid;
use crate::scene::key::KeyPath;
use crate::scene::layout::{closed_faces, BOX_FACES};
use crate::scene::model::{MotionSpec, WallKind, WallSpec};
use crate::scene::rigid::{self, axes};
use crate::scene::source::SceneSource;

/// Cylinder facets when a scene does not say.
pub(super) const CYLINDER_SEGMENTS: usize = 48;

/// Which optional keys each wall kind takes.
pub(super) fn wall_keys(kind: WallKind) -> &'static [&'static str] {
    match kind {
        WallKind::Plane => &["point", "normal"],
        WallKind::Box => &["min", "max", "open"],
        WallKind::Cylinder => &["center", "radius", "height", "segments"],
        WallKind::Mesh => &["stl", "scale", "position", "orientation"],
    }
}

/// The engine walls of `spec` (a box is up to six planes), each with its
/// material, pivot and motion, checked.
pub(super) fn wall(
    key: &KeyPath,
    spec: &WallSpec,
    names: &[String],
    source: &SceneSource,
) -> Checked<Vec<Wall>> {
    refuse_unused_keys(key, spec)?;
    let material = check::material(key.key("material"), &spec.material, names)?;
    let motion = match &spec.motion {
        Some(m) => motion(&key.key("motion"), m)?,
        None => Motion::Static,
    };
    let kind = format!("kind = \"{}\"", kind_name(spec.kind));
    let (shapes, default_pivot): (Vec<WallShape>, DVec3) = match spec.kind {
        WallKind::Plane => {
            let point = finite(
                key.key("point"),
                required(key.key("point"), &spec.point, &kind)?,
            )?;
            let normal = direction(
                key.key("normal"),
                required(key.key("normal"), &spec.normal, &kind)?,
            )?;
            (vec![WallShape::Plane { point, normal }], point)
        }
        WallKind::Box => box_planes(key, spec, &motion, &kind)?,
        WallKind::Cylinder => cylinder(key, spec, &kind)?,
        WallKind::Mesh => mesh(key, spec, source, &kind)?,
    };
    let given_pivot = spec
        .pivot
        .map(|p| finite(key.key("pivot"), p))
        .transpose()?;
    let mut pivot = given_pivot.unwrap_or(default_pivot);
    let mut motion = motion;
    if let (Motion::RigidBody(body), Some(MotionSpec::RigidBody { inertia, .. })) =
        (&motion, &spec.motion)
    {
        if body.rotates() {
            let (body, centre) = rigid::turning(
                (&key.key("motion"), &key.key("pivot")),
                *body,
                *inertia,
                &shapes[0],
                given_pivot,
            )?;
            (motion, pivot) = (Motion::RigidBody(body), centre);
        }
    }
    Ok(shapes
        .into_iter()
        .map(|s| {
            Wall::new(s, material)
                .with_pivot(pivot)
                .with_motion(motion.clone())
        })
        .collect())
}

/// Refuses a key the wall's kind does not use, naming the ones it takes.
fn refuse_unused_keys(key: &KeyPath, spec: &WallSpec) -> Checked<()> {
    let given: [(&str, bool); 13] = [
        ("point", spec.point.is_some()),
        ("normal", spec.normal.is_some()),
        ("min", spec.min.is_some()),
        ("max", spec.max.is_some()),
        ("open", spec.open.is_some()),
        ("center", spec.center.is_some()),
        ("radius", spec.radius.is_some()),
        ("height", spec.height.is_some()),
        ("segments", spec.segments.is_some()),
        ("stl", spec.stl.is_some()),
        ("scale", spec.scale.is_some()),
        ("position", spec.position.is_some()),
        ("orientation", spec.orientation.is_some()),
    ];
    let Some((name, _)) = given
        .iter()
        .find(|(n, g)| *g && !wall_keys(spec.kind).contains(n))
    else {
        return Ok(());
    };
    Err(Invalid::at(
        key.key(name),
        format!(
            "not used by kind = \"{}\" (it takes: {})",
            kind_name(spec.kind),
            wall_keys(spec.kind).join(", ")
        ),
    ))
}

/// A box's closed faces as planes facing in, and its centre.
fn box_planes(
    key: &KeyPath,
    spec: &WallSpec,
    motion: &Motion,
    kind: &str,
) -> Checked<(Vec<WallShape>, DVec3)> {
    let min = finite(key.key("min"), required(key.key("min"), &spec.min, kind)?)?;
    let max = finite(key.key("max"), required(key.key("max"), &spec.max, kind)?)?;
    if (0..3).any(|a| max[a] <= min[a]) {
        return Err(Invalid::new(
            key.key("max"),
            format!("{:?}", max.to_array()),
            "allowed: above min on every axis",
        ));
    }
    if !matches!(motion, Motion::Static | Motion::Prescribed { .. }) {
        return Err(Invalid::at(
            key.key("motion"),
            "a box moves as six planes: only static or prescribed motion",
        ));
    }
    let open = spec.open.clone().unwrap_or_default();
    if let Some(bad) = open.iter().find(|f| !BOX_FACES.contains(&f.as_str())) {
        return Err(Invalid::new(
            key.key("open"),
            format!("\"{bad}\""),
            "allowed faces: \"-x\", \"+x\", \"-y\", \"+y\", \"-z\", \"+z\"",
        ));
    }
    let planes = closed_faces(&open)
        .map(|i| {
            let axis = DVec3::AXES[i / 2];
            let (point, normal) = if i % 2 == 0 {
                (min, axis)
            } else {
                (max, -axis)
            };
            WallShape::Plane { point, normal }
        })
        .collect();
    Ok((planes, 0.5 * (min + max)))
}

/// A cylinder's side as a triangle mesh, and its base centre.
fn cylinder(key: &KeyPath, spec: &WallSpec, kind: &str) -> Checked<(Vec<WallShape>, DVec3)> {
    let center = finite(
        key.key("center"),
        required(key.key("center"), &spec.center, kind)?,
    )?;
    let radius = positive(
        key.key("radius"),
        required(key.key("radius"), &spec.radius, kind)?,
        "m",
    )?;
    let height = positive(
        key.key("height"),
        required(key.key("height"), &spec.height, kind)?,
        "m",
    )?;
    let segments = spec.segments.unwrap_or(CYLINDER_SEGMENTS);
    if segments < 3 {
        return Err(Invalid::new(key.key("segments"), segments, "allowed: >= 3"));
    }
    let mesh = TriMesh::from_soup(
        &cylinder_soup(center, radius, height, segments),
        1e-9 * radius,
    )
    .map_err(|e| check::from_engine(key.clone(), e))?;
    Ok((vec![WallShape::Mesh(mesh)], center))
}

/// A mesh wall read from its STL, placed, and its position.
fn mesh(
    key: &KeyPath,
    spec: &WallSpec,
    source: &SceneSource,
    kind: &str,
) -> Checked<(Vec<WallShape>, DVec3)> {
    let stl = required(key.key("stl"), &spec.stl, kind)?;
    let scale = check::stl_scale(key.key("scale"), spec.scale)?;
    let position = finite(key.key("position"), spec.position.unwrap_or_default())?;
    let orientation = check::orientation(key.key("orientation"), spec.orientation)?;
    let (soup, size) = source
        .read_stl(&stl, scale, orientation, position)
        .map_err(|e| Invalid::new(key.key("stl"), format!("\"{stl}\""), e))?;
    let mesh = TriMesh::from_soup(&soup, 1e-9 * size.max(1e-3))
        .map_err(|e| Invalid::new(key.key("stl"), format!("\"{stl}\""), e.to_string()))?;
    Ok((vec![WallShape::Mesh(mesh)], position))
}

pub(super) fn kind_name(kind: WallKind) -> &'static str {
    match kind {
        WallKind::Plane => "plane",
        WallKind::Box => "box",
        WallKind::Cylinder => "cylinder",
        WallKind::Mesh => "mesh",
    }
}

pub(super) fn cylinder_soup(
    base: DVec3,
    radius: f64,
    height: f64,
    segments: usize,
) -> Vec<[DVec3; 3]> {
    let at = |i: usize, z: f64| {
        let a = std::f64::consts::TAU * (i % segments) as f64 / segments as f64;
        base + DVec3::new(radius * a.cos(), radius * a.sin(), z)
    };
    (0..segments)
        .flat_map(|i| {
            let (a0, a1, b0, b1) = (at(i, 0.0), at(i + 1, 0.0), at(i, height), at(i + 1, height));
            [[a0, a1, b1], [a0, b1, b0]]
        })
        .collect()
}

pub(super) fn motion(key: &KeyPath, spec: &MotionSpec) -> Checked<Motion> {
    Ok(match spec {
        MotionSpec::Static => Motion::Static,
        MotionSpec::Servo {
            direction: d,
            target_force,
            gain,
            max_speed,
        } => {
            if !target_force.is_finite() {
                return Err(Invalid::new(
                    key.key("target_force"),
                    target_force,
                    "allowed: a finite force in N",
                ));
            }
            if !(*gain > 0.0 && *gain <= 1.0) {
                return Err(Invalid::new(
                    key.key("gain"),
                    gain,
                    "allowed: 0 < gain <= 1 (0.02 holds a Hertz bed)",
                ));
            }
            Motion::Servo(Servo {
                direction: direction(key.key("direction"), *d)?,
                target: *target_force,
                gain: *gain,
                max_speed: positive(key.key("max_speed"), *max_speed, "m/s")?,
            })
        }
        MotionSpec::RigidBody {
            mass,
            applied_force,
            free_axes,
            free_rotation,
            inertia: _,
        } => Motion::RigidBody(RigidWall {
            free_rotation: axes(*free_rotation),
            ..RigidWall::translating(
                positive(key.key("mass"), *mass, "kg")?,
                finite(key.key("applied_force"), *applied_force)?,
                axes(*free_axes),
            )
        }),
        prescribed => Motion::Prescribed {
            path: path(key, prescribed)?,
            start_time: 0.0,
            start_pose: Default::default(),
        },
    })
}

pub(super) fn path(key: &KeyPath, spec: &MotionSpec) -> Checked<Path> {
    let wave = |amplitude: f64, frequency: f64, phase: f64| -> Checked<()> {
        non_negative(key.key("amplitude"), amplitude, "")?;
        non_negative(key.key("frequency"), frequency, "Hz")?;
        if !phase.is_finite() {
            return Err(Invalid::new(
                key.key("phase"),
                phase,
                "allowed: a finite angle in rad",
            ));
        }
        Ok(())
    };
    Ok(match spec {
        MotionSpec::Translate { velocity } => Path::Translate {
            velocity: finite(key.key("velocity"), *velocity)?,
        },
        MotionSpec::Rotate { axis, rate } => Path::Rotate {
            axis: direction(key.key("axis"), *axis)?,
            rate: if rate.is_finite() {
                *rate
            } else {
                return Err(Invalid::new(
                    key.key("rate"),
                    rate,
                    "allowed: a finite rate in rad/s",
                ));
            },
        },
        MotionSpec::Vibrate {
            direction: d,
            amplitude,
            frequency,
            phase,
        } => {
            wave(*amplitude, *frequency, *phase)?;
            Path::Vibrate {
                direction: direction(key.key("direction"), *d)?,
                amplitude: *amplitude,
                frequency: *frequency,
                phase: *phase,
            }
        }
        MotionSpec::Twist {
            axis,
            amplitude,
            frequency,
            phase,
        } => {
            wave(*amplitude, *frequency, *phase)?;
            Path::Twist {
                axis: direction(key.key("axis"), *axis)?,
                amplitude: *amplitude,
                frequency: *frequency,
                phase: *phase,
            }
        }
        MotionSpec::Samples { times, offsets } => {
            if times.is_empty() || times.len() != offsets.len() {
                return Err(Invalid::at(
                    key.clone(),
                    format!(
                        "times ({}) and offsets ({}) need the same, non-zero length",
                        times.len(),
                        offsets.len()
                    ),
                ));
            }
            if let Some(i) = times.windows(2).position(|w| w[1] <= w[0] || w[1].is_nan()) {
                return Err(Invalid::new(
                    key.key("times").index(i + 1),
                    times[i + 1],
                    "allowed: strictly increasing times",
                ));
            }
            let offsets = offsets
                .iter()
                .enumerate()
                .map(|(i, o)| finite(key.key("offsets").index(i), *o))
                .collect::<Checked<Vec<_>>>()?;
            Path::Samples {
                times: times.clone(),
                offsets,
            }
        }
        MotionSpec::Sum { parts } => Path::Sum(
            parts
                .iter()
                .enumerate()
                .map(|(i, p)| path(&key.key("parts").index(i), p))
                .collect::<Checked<Vec<_>>>()?,
        ),
        MotionSpec::Static | MotionSpec::Servo { .. } | MotionSpec::RigidBody { .. } => {
            return Err(Invalid::at(
                key.key("kind"),
                "allowed in a sum: translate, rotate, vibrate, twist, samples, sum",
            ))
        }
    })
}
