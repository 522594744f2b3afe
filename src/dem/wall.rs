//! Walls: infinite planes and triangle meshes, and how they move.
//!
//! A wall has a reference geometry and a pose: world point = pivot + offset +
//! rotation·(reference − pivot). Its motion is one of: static, a prescribed path
//! of time, a velocity set through the API (how `tamping` drives tines), a servo
//! holding a target force, or a rigid body with mass moving and turning under
//! gravity, contacts and an applied force (the sleeper).

use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::mesh::TriMesh;

/// Reference geometry of a wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum WallShape {
    /// Infinite plane through `point` with unit `normal` pointing towards the bodies.
    Plane {
        /// A point on the plane, m.
        point: DVec3,
        /// Unit normal towards the bodies.
        normal: DVec3,
    },
    /// Triangle mesh (both sides are solid to a sphere's centre).
    Mesh(TriMesh),
}

/// Position and orientation of a wall relative to its reference geometry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Translation, m.
    pub offset: DVec3,
    /// Rotation about the wall's pivot.
    pub rotation: DQuat,
}

impl Default for Pose {
    fn default() -> Self {
        Pose {
            offset: DVec3::ZERO,
            rotation: DQuat::IDENTITY,
        }
    }
}

/// A motion given as a function of time, relative to the pose it started from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Path {
    /// Constant velocity, m/s.
    Translate {
        /// Velocity, m/s.
        velocity: DVec3,
    },
    /// Constant rotation about the pivot.
    Rotate {
        /// Unit axis.
        axis: DVec3,
        /// Angular speed, rad/s.
        rate: f64,
    },
    /// Sinusoidal translation x(t) = A sin(2π f t + φ) along `direction`.
    Vibrate {
        /// Unit direction.
        direction: DVec3,
        /// Amplitude, m.
        amplitude: f64,
        /// Frequency, Hz.
        frequency: f64,
        /// Phase, rad.
        phase: f64,
    },
    /// Sinusoidal rotation θ(t) = A sin(2π f t + φ) about `axis` through the pivot.
    Twist {
        /// Unit axis.
        axis: DVec3,
        /// Amplitude, rad.
        amplitude: f64,
        /// Frequency, Hz.
        frequency: f64,
        /// Phase, rad.
        phase: f64,
    },
    /// Any translation as a function of time, sampled: piecewise linear through
    /// `(time, offset)` points, held at the ends.
    Samples {
        /// Sample times, s, increasing.
        times: Vec<f64>,
        /// Offsets at those times, m.
        offsets: Vec<DVec3>,
    },
    /// Several paths superposed (offsets add, rotations compose in order).
    Sum(Vec<Path>),
}

/// Pose and rates of a path at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathState {
    /// Pose relative to the start pose.
    pub pose: Pose,
    /// Linear velocity of the pivot, m/s.
    pub velocity: DVec3,
    /// Angular velocity, rad/s.
    pub angular_velocity: DVec3,
}

impl Path {
    /// Pose and rates at time `t` since the path started.
    pub fn at(&self, t: f64) -> PathState {
        let still = PathState {
            pose: Pose::default(),
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
        };
        match self {
            Path::Translate { velocity } => PathState {
                pose: Pose {
                    offset: *velocity * t,
                    ..Pose::default()
                },
                velocity: *velocity,
                ..still
            },
            Path::Rotate { axis, rate } => PathState {
                pose: Pose {
                    rotation: DQuat::from_axis_angle(*axis, rate * t),
                    ..Pose::default()
                },
                angular_velocity: *axis * *rate,
                ..still
            },
            Path::Vibrate {
                direction,
                amplitude,
                frequency,
                phase,
            } => {
                let (value, rate) = sine(*amplitude, *frequency, *phase, t);
                PathState {
                    pose: Pose {
                        offset: *direction * value,
                        ..Pose::default()
                    },
                    velocity: *direction * rate,
                    ..still
                }
            }
            Path::Twist {
                axis,
                amplitude,
                frequency,
                phase,
            } => {
                let (value, rate) = sine(*amplitude, *frequency, *phase, t);
                PathState {
                    pose: Pose {
                        rotation: DQuat::from_axis_angle(*axis, value),
                        ..Pose::default()
                    },
                    angular_velocity: *axis * rate,
                    ..still
                }
            }
            Path::Samples { times, offsets } => {
                let k = times.partition_point(|&s| s <= t);
                if k == 0 || k == times.len() {
                    let at = if k == 0 {
                        offsets.first()
                    } else {
                        offsets.last()
                    };
                    PathState {
                        pose: Pose {
                            offset: at.copied().unwrap_or(DVec3::ZERO),
                            ..Pose::default()
                        },
                        ..still
                    }
                } else {
                    let (t0, t1) = (times[k - 1], times[k]);
                    let (p0, p1) = (offsets[k - 1], offsets[k]);
                    let velocity = (p1 - p0) / (t1 - t0);
                    PathState {
                        pose: Pose {
                            offset: p0 + velocity * (t - t0),
                            ..Pose::default()
                        },
                        velocity,
                        ..still
                    }
                }
            }
            Path::Sum(parts) => parts.iter().fold(still, |acc, part| {
                let s = part.at(t);
                PathState {
                    pose: Pose {
                        offset: acc.pose.offset + s.pose.offset,
                        rotation: (acc.pose.rotation * s.pose.rotation).normalize(),
                    },
                    velocity: acc.velocity + s.velocity,
                    angular_velocity: acc.angular_velocity + acc.pose.rotation * s.angular_velocity,
                }
            }),
        }
    }

    /// An upper bound of the speed of any point within `reach` of the pivot, m/s.
    pub fn max_speed(&self, reach: f64) -> f64 {
        use std::f64::consts::TAU;
        match self {
            Path::Translate { velocity } => velocity.length(),
            Path::Rotate { rate, .. } => rate.abs() * reach,
            Path::Vibrate {
                amplitude,
                frequency,
                ..
            } => (amplitude * TAU * frequency).abs(),
            Path::Twist {
                amplitude,
                frequency,
                ..
            } => (amplitude * TAU * frequency).abs() * reach,
            Path::Samples { times, offsets } => times
                .windows(2)
                .zip(offsets.windows(2))
                .map(|(t, p)| (p[1] - p[0]).length() / (t[1] - t[0]))
                .fold(0.0, f64::max),
            Path::Sum(parts) => parts.iter().map(|p| p.max_speed(reach)).sum(),
        }
    }
}

/// A sin(2π f t + φ) and its time derivative.
fn sine(amplitude: f64, frequency: f64, phase: f64, t: f64) -> (f64, f64) {
    let arg = std::f64::consts::TAU * frequency * t + phase;
    (
        amplitude * arg.sin(),
        amplitude * std::f64::consts::TAU * frequency * arg.cos(),
    )
}

/// A force-controlled wall: moves along `direction` until the bodies push back
/// with `target` newtons.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Servo {
    /// Unit direction the wall pushes in.
    pub direction: DVec3,
    /// Target reaction force, N.
    pub target: f64,
    /// Fraction of the force error closed per step if the bed were as stiff as
    /// the wall's own contacts, in (0, 1]. The bed behind them is softer and
    /// answers with a delay, so larger gains oscillate: 0.02 holds a Hertz bed
    /// within about 1 %, 0.05 already does not.
    pub gain: f64,
    /// Speed cap, m/s.
    pub max_speed: f64,
}

/// A wall that is a rigid body with mass: it translates along its free axes
/// and, where `free_rotation` frees an axis, turns about its pivot, which is
/// then its centre of mass (the moment of gravity and of the applied force
/// about it is zero).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RigidWall {
    /// Mass, kg.
    pub mass: f64,
    /// External force applied at the centre of mass besides gravity and contacts, N.
    pub applied_force: DVec3,
    /// Which axes it may move along (1 = free, 0 = fixed).
    pub free_axes: DVec3,
    /// Inertia tensor about the pivot in the reference pose, kg m² (read only
    /// where a rotation is free).
    pub inertia: DMat3,
    /// Which world axes it may turn about (1 = free, 0 = fixed); zero for a
    /// body that only translates.
    pub free_rotation: DVec3,
}

impl RigidWall {
    /// A body that only translates, along `free_axes`.
    pub fn translating(mass: f64, applied_force: DVec3, free_axes: DVec3) -> Self {
        RigidWall {
            mass,
            applied_force,
            free_axes,
            inertia: DMat3::ZERO,
            free_rotation: DVec3::ZERO,
        }
    }

    /// Acceleration under the bodies' force `contact`, gravity and the applied
    /// force, on the free axes only.
    pub fn acceleration(&self, contact: DVec3, gravity: DVec3) -> DVec3 {
        (contact + self.applied_force + gravity * self.mass) / self.mass * self.free_axes
    }

    /// Whether any rotation is free.
    pub fn rotates(&self) -> bool {
        self.free_rotation != DVec3::ZERO
    }

    /// Angular acceleration under the bodies' `moment` about the centre of
    /// mass, at angular velocity `omega` and orientation `rotation`, from
    /// Euler's equations restricted to the free axes: with P the projection on
    /// them, (P I P) α = P (M − ω × I ω), where I is the world inertia
    /// R I₀ Rᵀ. The fixed axes take whatever reaction holds them, so a body
    /// free about one axis only turns with the moment of inertia about that
    /// axis, as a hinge does.
    pub fn angular_acceleration(&self, moment: DVec3, omega: DVec3, rotation: DQuat) -> DVec3 {
        let inertia = self.world_inertia(rotation);
        let torque = (moment - omega.cross(inertia * omega)) * self.free_rotation;
        self.reduced_inertia(inertia).inverse() * torque * self.free_rotation
    }

    /// The inertia about the pivot at orientation `rotation`, R I₀ Rᵀ.
    fn world_inertia(&self, rotation: DQuat) -> DMat3 {
        let turn = DMat3::from_quat(rotation);
        turn * self.inertia * turn.transpose()
    }

    /// P I P on the free rotation axes and the identity on the fixed ones,
    /// for world inertia `inertia`: the invertible matrix whose inverse maps
    /// a moment on the free axes to the angular acceleration it causes.
    fn reduced_inertia(&self, inertia: DMat3) -> DMat3 {
        let free = DMat3::from_diagonal(self.free_rotation);
        free * inertia * free + (DMat3::IDENTITY - free)
    }
}

/// Squared distance of the farthest of `levers` (points relative to a
/// centre) from the line through that centre along unit `axis`, m².
fn farthest_from_axis(axis: DVec3, levers: impl Iterator<Item = DVec3>) -> f64 {
    levers
        .map(|r| (r - axis * r.dot(axis)).length_squared())
        .fold(0.0, f64::max)
}

/// How a wall moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Motion {
    /// Does not move.
    Static,
    /// Follows a path of time, from the pose and time at which it was assigned.
    Prescribed {
        /// The path.
        path: Path,
        /// Simulated time at which the path starts, s.
        start_time: f64,
        /// Pose at the start.
        start_pose: Pose,
    },
    /// Moves at a velocity the caller sets (and may change every step).
    Velocity {
        /// Linear velocity, m/s.
        linear: DVec3,
        /// Angular velocity about the pivot, rad/s.
        angular: DVec3,
    },
    /// Force-controlled.
    Servo(Servo),
    /// Rigid body with mass.
    RigidBody(RigidWall),
    /// Taken out of the world (a stage lifted it off): it neither moves nor
    /// touches anything from the next step on. It keeps its place in the
    /// wall list, so the walls after it keep their indices (outputs and
    /// stages refer to walls by index). Last of the variants, so that
    /// checkpoints written before it existed still read.
    Withdrawn,
}

/// The moving part of a wall's state, saved before a step so that a failed
/// step can be undone.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct WallMotionState {
    motion: Motion,
    pose: Pose,
    velocity: DVec3,
    angular_velocity: DVec3,
    force: DVec3,
    moment: DVec3,
    stiffness: f64,
}

/// A wall with its current state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Reference geometry.
    pub shape: WallShape,
    /// Material index.
    pub material: u16,
    /// Point the rotation acts about, reference frame, m.
    pub pivot: DVec3,
    /// How it moves.
    pub motion: Motion,
    /// Current pose.
    pub pose: Pose,
    /// Current linear velocity of the pivot, m/s.
    pub velocity: DVec3,
    /// Current angular velocity, rad/s.
    pub angular_velocity: DVec3,
    /// Total force the bodies exert on the wall at the last step, N.
    pub force: DVec3,
    /// Total moment of those forces about the current pivot, N·m.
    pub moment: DVec3,
    /// Sum of normal contact stiffnesses on the wall at the last step, N/m.
    pub stiffness: f64,
    /// Pose when the neighbour lists were last built.
    pub(crate) pose_at_build: Pose,
}

impl Wall {
    /// A static wall of the given shape and material.
    pub fn new(shape: WallShape, material: usize) -> Self {
        Wall {
            shape,
            material: material as u16,
            pivot: DVec3::ZERO,
            motion: Motion::Static,
            pose: Pose::default(),
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            force: DVec3::ZERO,
            moment: DVec3::ZERO,
            stiffness: 0.0,
            pose_at_build: Pose::default(),
        }
    }

    /// Same wall with another motion.
    pub fn with_motion(mut self, motion: Motion) -> Self {
        self.motion = motion;
        self
    }

    /// Same wall rotating about another pivot (reference frame).
    pub fn with_pivot(mut self, pivot: DVec3) -> Self {
        self.pivot = pivot;
        self
    }

    /// A reference point mapped to the current pose.
    #[inline]
    pub fn to_world(&self, reference: DVec3) -> DVec3 {
        self.pivot + self.pose.offset + self.pose.rotation * (reference - self.pivot)
    }

    /// Velocity of the wall material at world point `x`.
    #[inline]
    pub fn velocity_at(&self, x: DVec3) -> DVec3 {
        self.velocity
            + self
                .angular_velocity
                .cross(x - (self.pivot + self.pose.offset))
    }

    /// How much a unit force at `point` along unit `normal` accelerates that
    /// point of the wall along it, 1/kg: zero for a wall whose motion is
    /// imposed, and for a rigid body n·(P n)/M + u·(P I P)⁻¹ u with u the
    /// free part of (point − centre of mass) × n. A contact's effective mass
    /// is then 1/(1/m + this), so a light lid or sleeper is not treated as
    /// immovable.
    pub fn compliance_at(&self, point: DVec3, normal: DVec3) -> f64 {
        let Motion::RigidBody(body) = &self.motion else {
            return 0.0;
        };
        let translation = normal.dot(normal * body.free_axes) / body.mass;
        if !body.rotates() {
            return translation;
        }
        let lever = (point - (self.pivot + self.pose.offset)).cross(normal) * body.free_rotation;
        let reduced = body.reduced_inertia(body.world_inertia(self.pose.rotation));
        translation + lever.dot(reduced.inverse() * lever)
    }

    /// Triangles of its mesh (none for a plane): what posing it and finding
    /// its candidates cost grows with.
    pub fn triangle_count(&self) -> usize {
        match &self.shape {
            WallShape::Mesh(mesh) => mesh.triangles.len(),
            WallShape::Plane { .. } => 0,
        }
    }

    /// The box its mesh fills at its current pose (none for a plane).
    pub fn mesh_bounds(&self) -> Option<(DVec3, DVec3)> {
        match &self.shape {
            WallShape::Mesh(mesh) => Some(mesh.world_bounds()),
            WallShape::Plane { .. } => None,
        }
    }

    /// Whether the wall has been taken out of the world ([`Motion::Withdrawn`]).
    pub fn is_withdrawn(&self) -> bool {
        matches!(self.motion, Motion::Withdrawn)
    }

    /// Current plane (point, normal) for a plane wall.
    pub fn plane(&self) -> Option<(DVec3, DVec3)> {
        match &self.shape {
            WallShape::Plane { point, normal } => {
                Some((self.to_world(*point), self.pose.rotation * *normal))
            }
            WallShape::Mesh(_) => None,
        }
    }

    /// Distance from `p` to the wall at its current pose, m: signed for a plane
    /// (negative behind it) and for a closed mesh (negative inside the solid
    /// it bounds), unsigned for an open mesh. Placing bodies uses it.
    pub fn distance_to(&self, p: DVec3) -> f64 {
        match &self.shape {
            WallShape::Plane { .. } => {
                let (point, normal) = self.plane().expect("a plane wall");
                (p - point).dot(normal)
            }
            WallShape::Mesh(mesh) => {
                let d = mesh.distance(p);
                if mesh.contains(p) {
                    -d
                } else {
                    d
                }
            }
        }
    }

    /// Upper bound of how far any point of the wall moved since the last build, m.
    /// For planes only motion along the normal counts; rotation of a plane is
    /// measured at `reach` from the pivot.
    pub(crate) fn moved_since_build(&self, reach: f64) -> f64 {
        let d = self.pose.offset - self.pose_at_build.offset;
        let turn = (self.pose.rotation * self.pose_at_build.rotation.inverse()).normalize();
        let angle = 2.0 * turn.xyz().length().min(1.0).asin();
        match &self.shape {
            WallShape::Plane { normal, .. } => {
                let n = self.pose.rotation * *normal;
                d.dot(n).abs() + angle * reach
            }
            WallShape::Mesh(mesh) => d.length() + angle * mesh.reach_from(self.pivot),
        }
    }

    /// Everything that changes as the wall moves (not its geometry).
    pub(crate) fn motion_state(&self) -> WallMotionState {
        WallMotionState {
            motion: self.motion.clone(),
            pose: self.pose,
            velocity: self.velocity,
            angular_velocity: self.angular_velocity,
            force: self.force,
            moment: self.moment,
            stiffness: self.stiffness,
        }
    }

    /// Puts back a state saved by [`Wall::motion_state`].
    pub(crate) fn restore_motion(&mut self, saved: &WallMotionState) {
        self.motion = saved.motion.clone();
        self.pose = saved.pose;
        self.velocity = saved.velocity;
        self.angular_velocity = saved.angular_velocity;
        self.force = saved.force;
        self.moment = saved.moment;
        self.stiffness = saved.stiffness;
        self.update_geometry();
    }

    /// Recomputes mesh world vertices from the pose.
    pub(crate) fn update_geometry(&mut self) {
        let (pivot, pose) = (self.pivot, self.pose);
        if let WallShape::Mesh(mesh) = &mut self.shape {
            for (w, v) in mesh.world.iter_mut().zip(&mesh.vertices) {
                *w = pivot + pose.offset + pose.rotation * (*v - pivot);
            }
        }
    }

    /// For a rigid-body wall (`body`), the most a unit force anywhere on its
    /// surface accelerates the point it acts at, along any direction, 1/kg:
    /// 1/M where it may translate, plus the share of rotation. About one free
    /// axis k that share is exactly ρ_k² / I_kk, ρ_k the farthest surface point
    /// from that axis through the centre of mass; about more, it is bounded by
    /// Σ_j ρ_j² / λ_j over the principal axes j of the whole inertia, since
    /// holding some axes fixed only ever adds effective mass (Bertrand). A
    /// plane does not turn (a scene refuses it), so only its mass counts.
    pub(crate) fn contact_compliance(&self, body: &RigidWall) -> f64 {
        let translation = if body.free_axes == DVec3::ZERO {
            0.0
        } else {
            1.0 / body.mass
        };
        let WallShape::Mesh(mesh) = &self.shape else {
            return translation;
        };
        if !body.rotates() {
            return translation;
        }
        let mut free = [DVec3::X, DVec3::Y, DVec3::Z]
            .into_iter()
            .filter(|a| a.dot(body.free_rotation) != 0.0);
        let rotation = match (free.next(), free.next()) {
            (Some(axis), None) => {
                let turn = DMat3::from_quat(self.pose.rotation);
                let inertia = body.world_inertia(self.pose.rotation);
                let levers = mesh.vertices.iter().map(|v| turn * (*v - self.pivot));
                farthest_from_axis(axis, levers) / axis.dot(inertia * axis)
            }
            _ => {
                let (moments, axes) = super::eigen::symmetric_eigen(body.inertia);
                (0..3)
                    .map(|j| {
                        let levers = mesh.vertices.iter().map(|v| *v - self.pivot);
                        farthest_from_axis(axes.col(j), levers) / moments[j]
                    })
                    .sum()
            }
        };
        translation + rotation
    }

    /// Fastest speed of any point of this wall under its motion (∞-free bound), m/s.
    pub(crate) fn speed_bound(&self) -> f64 {
        let reach = match &self.shape {
            WallShape::Mesh(m) => m.reach_from(self.pivot),
            WallShape::Plane { .. } => 0.0,
        };
        match &self.motion {
            Motion::Static | Motion::RigidBody(_) | Motion::Withdrawn => 0.0,
            Motion::Prescribed { path, .. } => path.max_speed(reach),
            Motion::Velocity { linear, angular } => linear.length() + angular.length() * reach,
            Motion::Servo(s) => s.max_speed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every path's rates are the time derivative of its pose (central differences, 1e-6).
    #[test]
    fn path_rates_are_derivatives_of_poses() {
        let paths = [
            Path::Vibrate {
                direction: DVec3::X,
                amplitude: 0.004,
                frequency: 45.0,
                phase: 0.3,
            },
            Path::Twist {
                axis: DVec3::Z,
                amplitude: 0.05,
                frequency: 35.0,
                phase: 0.0,
            },
            Path::Sum(vec![
                Path::Translate {
                    velocity: DVec3::new(0.0, 0.0, -0.5),
                },
                Path::Vibrate {
                    direction: DVec3::Y,
                    amplitude: 0.003,
                    frequency: 50.0,
                    phase: 0.0,
                },
            ]),
            Path::Samples {
                times: vec![0.0, 0.1, 0.3],
                offsets: vec![DVec3::ZERO, DVec3::X * 0.01, DVec3::X * 0.03],
            },
        ];
        let h = 1e-7;
        for path in &paths {
            for t in [0.013, 0.05, 0.2] {
                let (a, b, mid) = (path.at(t - h), path.at(t + h), path.at(t));
                let v = (b.pose.offset - a.pose.offset) / (2.0 * h);
                assert!(
                    (v - mid.velocity).length() < 1e-6 * (1.0 + v.length()),
                    "{path:?} at {t}"
                );
                let turn =
                    (b.pose.rotation * a.pose.rotation.inverse()).to_scaled_axis() / (2.0 * h);
                assert!(
                    (turn - mid.angular_velocity).length() < 1e-5 * (1.0 + turn.length()),
                    "{path:?} at {t}"
                );
                assert!(path.max_speed(0.0) + 1e-12 >= mid.velocity.length());
            }
        }
    }
}
