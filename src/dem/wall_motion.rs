//! How a wall moves through a step (velocity Verlet, like the bodies):
//! prescribed poses exactly, set velocities and servos by their velocity,
//! rigid-body walls by half kicks from their contact force and moment.

use glam::{DQuat, DVec3};

use super::wall::{Motion, Pose, RigidWall, Wall};

impl Wall {
    /// Moves the wall to time `t_new`: prescribed poses exactly, other
    /// motions by their velocity over the first half of a velocity Verlet
    /// step.
    pub fn move_first_half(&mut self, t_new: f64, dt: f64, gravity: DVec3) {
        match &self.motion {
            Motion::Static | Motion::Withdrawn => return,
            Motion::Prescribed {
                path,
                start_time,
                start_pose,
            } => {
                let at = path.at(t_new - start_time);
                // rates at mid-step, consistent with the bodies' half-step velocities
                let mid = path.at(t_new - 0.5 * dt - start_time);
                self.pose = Pose {
                    offset: start_pose.offset + at.pose.offset,
                    rotation: (at.pose.rotation * start_pose.rotation).normalize(),
                };
                self.velocity = mid.velocity;
                self.angular_velocity = mid.angular_velocity;
            }
            Motion::Velocity { linear, angular } => {
                self.velocity = *linear;
                self.angular_velocity = *angular;
                self.pose.offset += *linear * dt;
                let turn = *angular * dt;
                if turn != DVec3::ZERO {
                    self.pose.rotation =
                        (DQuat::from_scaled_axis(turn) * self.pose.rotation).normalize();
                }
            }
            Motion::Servo(servo) => {
                let reaction = -self.force.dot(servo.direction);
                let speed = if self.stiffness > 0.0 && dt > 0.0 {
                    servo.gain * (servo.target - reaction) / (self.stiffness * dt)
                } else {
                    servo.max_speed
                };
                self.velocity = servo.direction * speed.clamp(-servo.max_speed, servo.max_speed);
                self.pose.offset += self.velocity * dt;
            }
            Motion::RigidBody(body) => {
                let body = *body;
                self.kick_rigid(&body, dt, gravity);
                self.pose.offset += self.velocity * dt;
                if body.rotates() && self.angular_velocity != DVec3::ZERO {
                    let turn = DQuat::from_scaled_axis(self.angular_velocity * dt);
                    self.pose.rotation = (turn * self.pose.rotation).normalize();
                }
            }
        }
        self.update_geometry();
    }

    /// The second half kick of a rigid-body wall from the new contact force.
    pub fn move_second_half(&mut self, dt: f64, gravity: DVec3) {
        if let Motion::RigidBody(body) = self.motion {
            self.kick_rigid(&body, dt, gravity);
        }
    }

    /// Half kick of a rigid-body wall: its velocity under the force, and its
    /// angular velocity under the moment about its pivot on the free rotation
    /// axes (zero on the others, whatever motion it had before).
    fn kick_rigid(&mut self, body: &RigidWall, dt: f64, gravity: DVec3) {
        self.velocity += body.acceleration(self.force, gravity) * (0.5 * dt);
        self.angular_velocity = if body.rotates() {
            let alpha =
                body.angular_acceleration(self.moment, self.angular_velocity, self.pose.rotation);
            (self.angular_velocity + alpha * (0.5 * dt)) * body.free_rotation
        } else {
            DVec3::ZERO
        };
    }
}
