//! The scene's `[tamping]` table: the sleeper, the tines and the 13 tamping
//! inputs of `TAMPING.md`, with units and allowed ranges, built into the walls
//! and the cycle that drives them.
//!
//! Axes: x along the track (the squeeze), y along the sleeper, z up. Each tine
//! pair sits at one y across the sleeper: the front tine on the −x side faces
//! +x, the back tine is its twin turned half round.

use glam::{DQuat, DVec3};

use super::check::{self, direction, finite, non_negative, positive, within, Checked};
use super::error::Invalid;
use super::key::KeyPath;
use super::model::tamping::{SqueezeSpec, TampingSpec, VibrationSpec};
use super::rigid::{self, axes};
use super::source::SceneSource;
use crate::dem::{Motion, RigidWall, TriMesh, Wall, WallShape};
use crate::tamping::span::{cycle_span, Span};
use crate::tamping::{
    tine, CycleInputs, CycleState, SqueezeMotion, Tamping, TinePlacement, Vibration,
};

/// The tamping walls and the cycle that drives them.
pub struct BuiltTamping {
    /// The sleeper.
    pub sleeper: Wall,
    /// The tines, in tine order (to add after one another).
    pub tines: Vec<Wall>,
    /// The cycle, its walls not yet placed among the world's.
    tamping: Tamping,
}

impl BuiltTamping {
    /// The cycle's inputs, checked (what the app plots the trajectory from).
    pub fn inputs(&self) -> &CycleInputs {
        &self.tamping.inputs
    }

    /// How long the cycle lasts from the start of its stage (or of the run),
    /// known before it runs.
    pub fn span(&self) -> Span {
        let t = &self.tamping;
        Span::exactly(t.start_time) + cycle_span(&t.inputs, &t.tines)
    }

    /// The cycle, with the sleeper at engine wall `sleeper` and the tines at
    /// `first_tine..`, starting `start_time` later than the scene says (the
    /// time its stage begins at).
    pub fn placed_at(self, sleeper: usize, first_tine: usize, start_time: f64) -> Tamping {
        let start_time = self.tamping.start_time + start_time;
        Tamping {
            sleeper,
            first_tine,
            start_time,
            state: CycleState::new(start_time, self.tamping.tines.len()),
            ..self.tamping
        }
    }
}

/// The sleeper of `spec` (key `tamping.sleeper`) as a free rigid-body wall,
/// and its body.
pub fn sleeper(spec: &TampingSpec, names: &[String]) -> Checked<(Wall, RigidWall)> {
    let s = &spec.sleeper;
    let sk = KeyPath::root("tamping").key("sleeper");
    let (lo, hi) = sleeper_box(spec)?;
    let mass = positive(sk.key("mass"), s.mass, "kg")?;
    let material = check::material(sk.key("material"), &s.material, names)?;
    let mesh = TriMesh::from_soup(&tine::cuboid(lo, hi), 1e-9)
        .map_err(|e| check::from_engine(sk.clone(), e))?;
    let mut body = RigidWall {
        free_rotation: axes(s.free_rotation),
        ..RigidWall::translating(mass, DVec3::ZERO, axes(s.free_axes))
    };
    let shape = WallShape::Mesh(mesh);
    let mut pivot = DVec3::from_array(s.bottom_center);
    if body.rotates() {
        (body, pivot) = rigid::turning((&sk, &sk), body, None, &shape, None)?;
    }
    let wall = Wall::new(shape, material)
        .with_pivot(pivot)
        .with_motion(Motion::RigidBody(body));
    Ok((wall, body))
}

/// Measurement spheres of a tamping scene that lists none: one under the
/// sleeper's middle at each tine pair, of radius 0.4 × the sleeper width
/// (at most 0.45 × the height of its bottom), its top 0.2 radius below the
/// sleeper bottom.
pub fn default_measures(spec: &TampingSpec) -> Vec<crate::measure::MeasureSphere> {
    let [x, _, z] = spec.sleeper.bottom_center;
    let radius = (0.4 * spec.sleeper.size[0]).min(0.45 * z);
    spec.tines
        .pairs
        .iter()
        .filter(|_| radius > 0.0)
        .map(|&y| crate::measure::MeasureSphere {
            center: DVec3::new(x, y, z - 1.2 * radius),
            radius,
        })
        .collect()
}

/// Corners of the sleeper box, checked.
fn sleeper_box(spec: &TampingSpec) -> Checked<(DVec3, DVec3)> {
    let s = &spec.sleeper;
    let sk = KeyPath::root("tamping").key("sleeper");
    let bottom = finite(sk.key("bottom_center"), s.bottom_center)?;
    let size = finite(sk.key("size"), s.size)?;
    if size.min_element() <= 0.0 {
        return Err(Invalid::new(
            sk.key("size"),
            format!("{:?}", s.size),
            "allowed: > 0 m each",
        ));
    }
    let lo = bottom - DVec3::new(0.5 * size.x, 0.5 * size.y, 0.0);
    let hi = bottom + DVec3::new(0.5 * size.x, 0.5 * size.y, size.z);
    Ok((lo, hi))
}

/// Builds `spec` (key `tamping`): the sleeper's and the tines' walls, and the cycle.
pub fn build(spec: &TampingSpec, names: &[String], source: &SceneSource) -> Checked<BuiltTamping> {
    let key = KeyPath::root("tamping");
    let inputs = inputs(&key, spec)?;
    let (sleeper, sleeper_body) = self::sleeper(spec, names)?;
    let (lo, hi) = sleeper_box(spec)?;
    let (bottom, size) = (DVec3::from_array(spec.sleeper.bottom_center), hi - lo);
    let mut walls = Vec::new();
    let t = &spec.tines;
    let tk = key.key("tines");
    let material = check::material(tk.key("material"), &t.material, names)?;
    let scale = check::stl_scale(tk.key("scale"), Some(t.scale))?;
    let blade_height = positive(tk.key("blade_height"), t.blade_height, "m")?;
    let opening = positive(tk.key("opening"), t.opening, "m")?;
    let tip_start = match t.tip_start {
        Some(z) => within(
            tk.key("tip_start"),
            z,
            bottom.z,
            f64::MAX,
            "m (at or above the sleeper bottom)",
        )?,
        None => hi.z + 0.02,
    };
    if t.pairs.is_empty() {
        return Err(Invalid::at(
            tk.key("pairs"),
            "allowed: at least one y position",
        ));
    }
    let limit = match spec.squeeze_limit {
        Some(l) => positive(key.key("squeeze_limit"), l, "m")?,
        None => size.x,
    };
    let reach_limit = size.x + 2.0 * opening;
    if limit >= reach_limit {
        return Err(Invalid::new(
            key.key("squeeze_limit"),
            limit,
            format!("allowed: below the opening distance between opposing tines, {reach_limit} m"),
        ));
    }
    // the squeeze stops where the vibrating tip comes no closer than the limit
    let excursion = tip_excursion(&inputs);
    let mut tines = Vec::new();
    for (i, &y) in t.pairs.iter().enumerate() {
        let y = within(
            tk.key("pairs").index(i),
            y,
            lo.y,
            hi.y,
            "m (along the sleeper)",
        )?;
        for side in [-1.0, 1.0] {
            let origin = DVec3::new(bottom.x + side * (0.5 * size.x + opening), y, tip_start);
            let frame = if side < 0.0 {
                DQuat::IDENTITY
            } else {
                DQuat::from_rotation_z(std::f64::consts::PI)
            };
            tines.push(TinePlacement {
                origin,
                frame,
                blade_height,
                limit_x: bottom.x + side * (0.5 * limit + excursion),
                sleeper_bottom: bottom.z,
            });
        }
    }
    let speed = [
        inputs.insertion_velocity,
        inputs.withdrawal_velocity,
        inputs.release_velocity,
        inputs.squeeze_velocity,
    ]
    .into_iter()
    .fold(0.0, f64::max);
    let tilt = DQuat::from_rotation_y(
        within(tk.key("tilt"), t.tilt, -45.0, 45.0, "degrees")?.to_radians(),
    );
    for place in &tines {
        let bad = |e: String| Invalid::new(tk.key("stl"), format!("\"{}\"", t.stl), e);
        let (soup, size) = source
            .read_stl(&t.stl, scale, place.frame * tilt, place.origin)
            .map_err(bad)?;
        let mesh = TriMesh::from_soup(&soup, 1e-9 * size).map_err(|e| bad(e.to_string()))?;
        let reach = mesh.reach_from(place.origin);
        let fastest = speed
            + inputs
                .vibration
                .max_speed(inputs.frequency, inputs.amplitude, reach)
            + inputs.squeeze_velocity * reach / pivot_height(inputs.squeeze_motion);
        // the first motion carries the cycle's top speed, so the time step allows for it
        walls.push(
            Wall::new(WallShape::Mesh(mesh), material)
                .with_pivot(place.origin)
                .with_motion(Motion::Velocity {
                    linear: DVec3::Z * fastest,
                    angular: DVec3::ZERO,
                }),
        );
    }
    let start_time = non_negative(key.key("start_time"), spec.start_time, "s")?;
    let state = CycleState::new(start_time, tines.len());
    Ok(BuiltTamping {
        sleeper,
        tines: walls,
        tamping: Tamping {
            inputs,
            tines,
            sleeper: 0,
            first_tine: 0,
            sleeper_body,
            start_time,
            state,
        },
    })
}

/// Farthest the vibration takes a tine's tip towards the sleeper, m (sampled
/// over one period, with a 0.01 % margin for the peak between samples).
fn tip_excursion(inputs: &CycleInputs) -> f64 {
    const SAMPLES: usize = 1000;
    let period = 1.0 / inputs.frequency;
    (0..SAMPLES)
        .map(|k| {
            let s = inputs.vibration.at(
                period * k as f64 / SAMPLES as f64,
                inputs.frequency,
                inputs.amplitude,
            );
            (s.pivot - s.rotation * s.pivot + s.offset).x
        })
        .fold(0.0, f64::max)
        * 1.0001
}

fn pivot_height(m: SqueezeMotion) -> f64 {
    match m {
        SqueezeMotion::Parallel => f64::INFINITY,
        SqueezeMotion::Pivot { height } => height,
    }
}

/// The 13 inputs and their companions, checked.
fn inputs(key: &KeyPath, s: &TampingSpec) -> Checked<CycleInputs> {
    let k = |name: &str| key.key(name);
    let frequency = within(k("frequency"), s.frequency, 1.0, 200.0, "Hz")?;
    let vibration = vibration(&k("vibration"), &s.vibration, frequency, s.amplitude)?;
    let amplitude = match s.vibration {
        VibrationSpec::Torsional { .. } => within(k("amplitude"), s.amplitude, 0.0, 0.5, "rad")?,
        _ => within(k("amplitude"), s.amplitude, 0.0, 0.05, "m")?,
    };
    Ok(CycleInputs {
        lift: within(k("lift"), s.lift, 0.0, 0.1, "m")?,
        lift_velocity: positive(k("lift_velocity"), s.lift_velocity, "m/s")?,
        squeeze_motion: match s.squeeze {
            SqueezeSpec::Parallel => SqueezeMotion::Parallel,
            SqueezeSpec::Pivot { pivot_height } => SqueezeMotion::Pivot {
                height: positive(k("squeeze").key("pivot_height"), pivot_height, "m")?,
            },
        },
        vibration,
        frequency,
        amplitude,
        insertion_velocity: within(
            k("insertion_velocity"),
            s.insertion_velocity,
            1e-3,
            5.0,
            "m/s",
        )?,
        insertion_depth: within(k("insertion_depth"), s.insertion_depth, 0.0, 0.2, "m")?,
        squeeze_force: positive(k("squeeze_force"), s.squeeze_force, "N")?,
        hold_time: non_negative(k("hold_time"), s.hold_time, "s")?,
        release_velocity: within(k("release_velocity"), s.release_velocity, 1e-3, 5.0, "m/s")?,
        withdrawal_velocity: within(
            k("withdrawal_velocity"),
            s.withdrawal_velocity,
            1e-3,
            5.0,
            "m/s",
        )?,
        squeeze_velocity: within(k("squeeze_velocity"), s.squeeze_velocity, 1e-3, 5.0, "m/s")?,
        squeeze_gain: within(k("squeeze_gain"), s.squeeze_gain, 1e-6, 1.0, "")?,
        lowering_time: non_negative(k("lowering_time"), s.lowering_time, "s")?,
    })
}

fn vibration(
    key: &KeyPath,
    s: &VibrationSpec,
    frequency: f64,
    amplitude: f64,
) -> Checked<Vibration> {
    let v = match s {
        VibrationSpec::Linear { axis } => Vibration::Linear {
            axis: direction(key.key("axis"), *axis)?,
        },
        VibrationSpec::Elliptical {
            axes,
            amplitudes,
            phase,
        } => Vibration::Elliptical {
            axes: [
                direction(key.key("axes").index(0), axes[0])?,
                direction(key.key("axes").index(1), axes[1])?,
            ],
            amplitudes: [
                within(
                    key.key("amplitudes").index(0),
                    amplitudes[0],
                    0.0,
                    0.05,
                    "m",
                )?,
                within(
                    key.key("amplitudes").index(1),
                    amplitudes[1],
                    0.0,
                    0.05,
                    "m",
                )?,
            ],
            phase: finite(key.key("phase"), [*phase, 0.0, 0.0])?.x,
        },
        VibrationSpec::Torsional { axis, pivot } => Vibration::Torsional {
            axis: direction(key.key("axis"), *axis)?,
            pivot: finite(key.key("pivot"), *pivot)?,
        },
        VibrationSpec::Expression {
            x,
            y,
            z,
            angle,
            axis,
            pivot,
        } => {
            let parse = |name: &str, text: &Option<String>| -> Checked<_> {
                let text = text.as_deref().unwrap_or("0");
                Vibration::parse(text)
                    .map_err(|e| Invalid::new(key.key(name), format!("\"{text}\""), e))
            };
            match angle {
                Some(_) if x.is_some() || y.is_some() || z.is_some() => {
                    return Err(Invalid::at(
                        key.key("angle"),
                        "give either offsets x, y, z or an angle, not both",
                    ))
                }
                Some(_) => Vibration::Angle {
                    angle: Box::new(parse("angle", angle)?),
                    axis: direction(key.key("axis"), *axis)?,
                    pivot: finite(key.key("pivot"), *pivot)?,
                },
                None if x.is_none() && y.is_none() && z.is_none() => {
                    return Err(Invalid::at(
                        key.key("x"),
                        "missing; give x, y, z (m) or angle (rad) as expressions of t",
                    ))
                }
                None => {
                    Vibration::Offsets(Box::new([parse("x", x)?, parse("y", y)?, parse("z", z)?]))
                }
            }
        }
    };
    // an expression must give finite values all through a period
    let period = 1.0 / frequency;
    for i in 0..=100 {
        let shake = v.at(period * i as f64 / 100.0, frequency, amplitude);
        if !(shake.offset.is_finite() && shake.rotation.is_finite()) {
            return Err(Invalid::at(
                key.clone(),
                "the trajectory is not finite at every time of a period",
            ));
        }
    }
    Ok(v)
}
