//! The tamping cycle as a state machine: lift → insertion → squeeze → hold →
//! release → withdrawal → sleeper lowered. The sleeper's phase is the cycle's;
//! from insertion on, each tine keeps its own phase, since the squeeze is
//! force-controlled per tine (non-synchronous: each stops when it reaches its
//! force, or at the squeezing limit). Vibration is superposed throughout.
//!
//! The squeeze servo answers to the ballast's push averaged over one
//! vibration period, and a tine has reached its force when that mean is
//! within 2 % of it.
//!
//! The machine is pure: each step it reads the contact force on each tine
//! from the last step and gives the pose each tine and the sleeper must reach
//! at the end of the next one.

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::vibration::Vibration;

/// Phases of the cycle, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Phase {
    /// Sleeper raised by the lift height.
    Lift,
    /// Tines driven down at constant velocity.
    Insertion,
    /// Tines pushed towards the sleeper under force control.
    Squeeze,
    /// Tines held where the squeeze left them.
    Hold,
    /// Tines moved back horizontally.
    Release,
    /// Tines pulled up.
    Withdrawal,
    /// Sleeper let go onto the ballast.
    Lowering,
    /// Over.
    Done,
}

impl Phase {
    /// Lower-case name (history and phase table).
    pub fn name(self) -> &'static str {
        match self {
            Phase::Lift => "lift",
            Phase::Insertion => "insertion",
            Phase::Squeeze => "squeeze",
            Phase::Hold => "hold",
            Phase::Release => "release",
            Phase::Withdrawal => "withdrawal",
            Phase::Lowering => "lowering",
            Phase::Done => "done",
        }
    }
}

/// How the squeeze moves a tine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum SqueezeMotion {
    /// Straight towards the sleeper.
    Parallel,
    /// About a horizontal axis along the sleeper through a pivot this high
    /// above the tine's tip at the start of the squeeze, m.
    Pivot {
        /// Height of the pivot above the tip, m.
        height: f64,
    },
}

/// The tamping inputs, checked, in SI units.
#[derive(Debug, Clone)]
pub struct CycleInputs {
    /// 1: sleeper lift, m.
    pub lift: f64,
    /// Speed the sleeper is lifted at, m/s.
    pub lift_velocity: f64,
    /// 3: squeeze as parallel travel or rotation about a remote pivot.
    pub squeeze_motion: SqueezeMotion,
    /// 4: vibration trajectory.
    pub vibration: Vibration,
    /// 5: Hz.
    pub frequency: f64,
    /// 6: m (rad when torsional).
    pub amplitude: f64,
    /// 7: m/s.
    pub insertion_velocity: f64,
    /// 8: top edge of the blades below the sleeper bottom at the end of insertion, m.
    pub insertion_depth: f64,
    /// 9: squeeze force per tine, N.
    pub squeeze_force: f64,
    /// 11: s.
    pub hold_time: f64,
    /// 12: m/s.
    pub release_velocity: f64,
    /// 13: m/s.
    pub withdrawal_velocity: f64,
    /// Fastest squeeze, m/s.
    pub squeeze_velocity: f64,
    /// Servo gain of the squeeze (fraction of the force error closed per step
    /// were the bed as stiff as the tine's contacts).
    pub squeeze_gain: f64,
    /// Time the lowered sleeper is given to settle, s.
    pub lowering_time: f64,
}

/// Where a tine sits before the cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TinePlacement {
    /// The tine's origin (tip height, on the shaft axis), world, m.
    pub origin: DVec3,
    /// Tine frame → world (a back tine is turned half round about z).
    pub frame: DQuat,
    /// Height of the blade's top edge above the tip, m.
    pub blade_height: f64,
    /// Plane the squeeze may not take the tip past: its x (world), m.
    pub limit_x: f64,
    /// Height of the sleeper's bottom as built, m (its wall's pose adds how
    /// far it has settled or been lifted since).
    pub sleeper_bottom: f64,
}

impl TinePlacement {
    /// Horizontal unit direction the tine squeezes in (its frame's +x).
    pub fn toward(&self) -> DVec3 {
        self.frame * DVec3::X
    }
}

/// A squeeze has reached its force when the period mean is this close below it.
pub const SQUEEZE_REACHED: f64 = 0.02;

/// The ballast's resistance and contact stiffness on a tine averaged over the
/// last vibration period: the squeeze cylinder answers to the mean push, not
/// to each blow of the vibration.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PeriodMean {
    /// [resistance N, stiffness N/m] of the last steps, a ring once full.
    samples: Vec<[f64; 2]>,
    /// Slot the next sample replaces once full.
    next: usize,
    /// Running sums of the samples held.
    sum: [f64; 2],
}

impl PeriodMean {
    /// Adds a sample to a window of `capacity` steps; returns the mean and
    /// whether the window covers a whole period.
    fn push(&mut self, capacity: usize, sample: [f64; 2]) -> ([f64; 2], bool) {
        let gone = if self.samples.len() < capacity {
            self.samples.push(sample);
            [0.0, 0.0]
        } else {
            let old = std::mem::replace(&mut self.samples[self.next], sample);
            self.next = (self.next + 1) % capacity;
            old
        };
        for i in 0..2 {
            self.sum[i] += sample[i] - gone[i];
        }
        let n = self.samples.len() as f64;
        (
            [self.sum[0] / n, self.sum[1] / n],
            self.samples.len() >= capacity,
        )
    }
}

/// A tine's own progress through the cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TineState {
    /// Its phase (lift while the sleeper rises).
    pub phase: Phase,
    /// Translation of its unvibrated pose from the placement, m.
    pub travel: DVec3,
    /// Squeeze rotation about the remote pivot, rad (pivot squeeze only).
    pub angle: f64,
    /// Remote pivot in the placement frame, world axes (pivot squeeze only;
    /// the tine's travel carries it along).
    pub pivot: DVec3,
    /// Distance its tip has moved towards the sleeper in the squeeze, m.
    pub squeezed: f64,
    /// When its current phase started, s since the cycle started.
    pub since: f64,
    /// What the squeeze feels (filled during the squeeze).
    pub resistance: PeriodMean,
}

/// A phase of the sleeper (tine `None`) or of a tine, with its times.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhaseRecord {
    /// Tine index, or `None` for the sleeper.
    pub tine: Option<usize>,
    /// Phase.
    pub phase: Phase,
    /// Start, s of simulated time.
    pub start: f64,
    /// End, s.
    pub end: f64,
}

/// Everything of the cycle that changes: saved with checkpoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleState {
    /// The sleeper's (the cycle's) phase.
    pub phase: Phase,
    /// Simulated time the cycle started at, s.
    pub start_time: f64,
    /// When the sleeper's phase started, s since the cycle started.
    pub since: f64,
    /// How far the sleeper has been lifted, m.
    pub lifted: f64,
    /// Each tine.
    pub tines: Vec<TineState>,
    /// Finished phases.
    pub record: Vec<PhaseRecord>,
}

/// What the sleeper does in a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SleeperCommand {
    /// Move at this velocity (lift, then held still).
    Velocity(DVec3),
    /// Move freely as the rigid body it is.
    Free,
}

/// Pose a tine must have at the end of a step (wall pose about its origin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TinePose {
    /// Translation of the origin, m.
    pub offset: DVec3,
    /// Rotation about the origin.
    pub rotation: DQuat,
}

impl CycleState {
    /// A cycle starting at simulated time `time` with `tines` tines.
    pub fn new(time: f64, tines: usize) -> Self {
        CycleState {
            phase: Phase::Lift,
            start_time: time,
            since: 0.0,
            lifted: 0.0,
            tines: vec![
                TineState {
                    phase: Phase::Lift,
                    travel: DVec3::ZERO,
                    angle: 0.0,
                    pivot: DVec3::ZERO,
                    squeezed: 0.0,
                    since: 0.0,
                    resistance: PeriodMean::default(),
                };
                tines
            ],
            record: Vec::new(),
        }
    }

    /// Whether the cycle is over.
    pub fn done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// Advances the cycle over the step ending at simulated time `t_end` (of
    /// length `dt`), given each tine's contact force and contact stiffness of
    /// the last step and how far the sleeper has moved up since it was built
    /// (`sleeper_rise`, m). Returns what the sleeper does during the step.
    pub fn advance(
        &mut self,
        inputs: &CycleInputs,
        tines: &[TinePlacement],
        measured: &[(DVec3, f64)],
        sleeper_rise: f64,
        t_end: f64,
        dt: f64,
    ) -> SleeperCommand {
        let now = t_end - dt - self.start_time;
        let end = now + dt;
        match self.phase {
            Phase::Lift => {
                let rise = (inputs.lift - self.lifted).min(inputs.lift_velocity * dt);
                self.lifted += rise;
                if self.lifted >= inputs.lift {
                    self.sleeper_to(Phase::Insertion, end);
                    for k in 0..self.tines.len() {
                        self.tine_to(k, Phase::Insertion, end);
                    }
                }
                SleeperCommand::Velocity(DVec3::Z * (rise / dt))
            }
            Phase::Insertion
            | Phase::Squeeze
            | Phase::Hold
            | Phase::Release
            | Phase::Withdrawal => {
                for k in 0..self.tines.len() {
                    let bottom = tines[k].sleeper_bottom + sleeper_rise;
                    let reading = Reading {
                        force: measured[k].0,
                        stiffness: measured[k].1,
                        sleeper_bottom: bottom,
                    };
                    if let Some(p) =
                        advance_tine(&mut self.tines[k], inputs, &tines[k], reading, end, dt)
                    {
                        self.tine_to(k, p, end);
                    }
                }
                if self.tines.iter().all(|t| t.phase == Phase::Lowering) {
                    self.sleeper_to(Phase::Lowering, end);
                } else if let Some(p) = self.tines.iter().map(|t| t.phase).min() {
                    if p > self.phase {
                        self.phase = p;
                    }
                }
                SleeperCommand::Velocity(DVec3::ZERO)
            }
            Phase::Lowering => {
                if end - self.since >= inputs.lowering_time {
                    self.sleeper_to(Phase::Done, end);
                }
                SleeperCommand::Free
            }
            Phase::Done => SleeperCommand::Free,
        }
    }

    /// The sleeper's own phases (lift, lowering) are recorded; in between the
    /// cycle's phase follows the slowest tine.
    fn sleeper_to(&mut self, phase: Phase, at: f64) {
        if matches!(self.phase, Phase::Lift | Phase::Lowering) {
            self.record.push(PhaseRecord {
                tine: None,
                phase: self.phase,
                start: self.start_time + self.since,
                end: self.start_time + at,
            });
        }
        self.phase = phase;
        self.since = at;
    }

    fn tine_to(&mut self, k: usize, phase: Phase, at: f64) {
        let t = &mut self.tines[k];
        if t.phase != Phase::Lift {
            self.record.push(PhaseRecord {
                tine: Some(k),
                phase: t.phase,
                start: self.start_time + t.since,
                end: self.start_time + at,
            });
        }
        t.phase = phase;
        t.since = at;
    }

    /// Pose tine `k` must have at simulated time `t`, vibration included.
    pub fn tine_pose(
        &self,
        k: usize,
        inputs: &CycleInputs,
        place: &TinePlacement,
        t: f64,
    ) -> TinePose {
        let s = &self.tines[k];
        let shake = inputs
            .vibration
            .at(t - self.start_time, inputs.frequency, inputs.amplitude);
        let q = place.frame;
        let rho = q * shake.rotation * q.inverse();
        let c = q * shake.pivot;
        let squeeze = squeeze_rotation(s, place);
        let o = place.origin;
        // vibration about the tine's own pivot, then the squeeze rotation about
        // the remote pivot, then the translation: offset and rotation of the
        // wall about its origin o
        let vibrated = c - rho * c + q * shake.offset;
        let offset = s.pivot + squeeze * (o - s.pivot) - o + squeeze * vibrated + s.travel;
        TinePose {
            offset,
            rotation: (squeeze * rho).normalize(),
        }
    }
}

/// What a tine feels before a step.
#[derive(Debug, Clone, Copy)]
struct Reading {
    /// Contact force of the last step, N.
    force: DVec3,
    /// Contact stiffness of the last step, N/m.
    stiffness: f64,
    /// Where the sleeper's bottom is now, m.
    sleeper_bottom: f64,
}

/// The insertion has arrived once the tip is this close above its end, m.
/// The last step leaves the tip at `origin + travel`, which rounding may put
/// an ulp above the end; every later step is then shorter than an ulp of the
/// travel, changes nothing, and the tines would insert for ever (a bed
/// whose sleeper sank far enough that the end lay just there did so).
const ARRIVED: f64 = 1e-9;

/// Moves one tine through the step ending at `end` (s since the cycle
/// started); returns the phase it enters, if it leaves its own.
fn advance_tine(
    t: &mut TineState,
    inputs: &CycleInputs,
    place: &TinePlacement,
    reading: Reading,
    end: f64,
    dt: f64,
) -> Option<Phase> {
    let Reading {
        force,
        stiffness,
        sleeper_bottom,
    } = reading;
    let toward = place.toward();
    let tip_end = sleeper_bottom - inputs.insertion_depth - place.blade_height;
    match t.phase {
        Phase::Insertion => {
            let tip = place.origin.z + t.travel.z;
            let down = (tip - tip_end).max(0.0).min(inputs.insertion_velocity * dt);
            t.travel.z -= down;
            (place.origin.z + t.travel.z <= tip_end + ARRIVED).then_some(Phase::Squeeze)
        }
        Phase::Squeeze => {
            if let SqueezeMotion::Pivot { height } = inputs.squeeze_motion {
                // about a point above the tip (placement frame; travel moves it along)
                t.pivot = place.origin + DVec3::Z * height;
            }
            // the ballast's resistance against the squeeze, over a vibration period
            let period = (1.0 / (inputs.frequency * dt)).round().max(1.0) as usize;
            let ([reaction, stiffness], whole) =
                t.resistance.push(period, [-force.dot(toward), stiffness]);
            let speed = if stiffness > 0.0 {
                inputs.squeeze_gain * (inputs.squeeze_force - reaction) / (stiffness * dt)
            } else {
                inputs.squeeze_velocity
            };
            let tip_x = tip_of(t, place).x;
            let room = (place.limit_x - tip_x) * toward.x.signum();
            let step = speed.clamp(0.0, inputs.squeeze_velocity) * dt;
            let step = step.min(room.max(0.0));
            move_towards(t, place, inputs.squeeze_motion, step);
            let reached = whole && reaction >= (1.0 - SQUEEZE_REACHED) * inputs.squeeze_force;
            (reached || step >= room).then_some(Phase::Hold)
        }
        Phase::Hold => (end - t.since >= inputs.hold_time).then_some(Phase::Release),
        Phase::Release => {
            let step = t.squeezed.min(inputs.release_velocity * dt);
            move_towards(t, place, inputs.squeeze_motion, -step);
            (t.squeezed <= 0.0).then_some(Phase::Withdrawal)
        }
        Phase::Withdrawal => {
            let up = (-t.travel.z).min(inputs.withdrawal_velocity * dt);
            t.travel.z += up;
            (t.travel.z >= 0.0).then_some(Phase::Lowering)
        }
        Phase::Lift | Phase::Lowering | Phase::Done => None,
    }
}

/// Squeeze rotation of a pivot-squeezing tine (identity for parallel travel).
fn squeeze_rotation(s: &TineState, place: &TinePlacement) -> DQuat {
    if s.angle == 0.0 {
        return DQuat::IDENTITY;
    }
    // turning the tip towards the sleeper: about the horizontal axis across the squeeze
    let axis = DVec3::Z.cross(place.toward());
    DQuat::from_axis_angle(-axis, s.angle)
}

/// The unvibrated tip, world.
fn tip_of(s: &TineState, place: &TinePlacement) -> DVec3 {
    let o = place.origin;
    s.pivot + squeeze_rotation(s, place) * (o - s.pivot) + s.travel
}

/// Moves a tine's tip `step` m towards the sleeper (negative: back).
fn move_towards(s: &mut TineState, place: &TinePlacement, motion: SqueezeMotion, step: f64) {
    s.squeezed += step;
    match motion {
        SqueezeMotion::Parallel => s.travel += place.toward() * step,
        SqueezeMotion::Pivot { height } => s.angle += step / height,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Insertions from many heights to many ends each arrive within the
    /// steps their distance takes, plus one: none is left an ulp short for ever.
    #[test]
    fn every_insertion_arrives_in_the_steps_its_distance_takes() {
        let (dt, velocity) = (1.4e-5, 1.0);
        let inputs = CycleInputs {
            lift: 0.005,
            lift_velocity: 0.1,
            squeeze_motion: SqueezeMotion::Parallel,
            vibration: Vibration::Linear { axis: DVec3::X },
            frequency: 35.0,
            amplitude: 0.004,
            insertion_velocity: velocity,
            insertion_depth: 0.005,
            squeeze_force: 150.0,
            hold_time: 0.03,
            release_velocity: 0.5,
            withdrawal_velocity: 1.0,
            squeeze_velocity: 0.3,
            squeeze_gain: 0.5,
            lowering_time: 0.02,
        };
        for k in 0..2000 {
            // tips from 0.2 to 0.3 m, sleeper bottoms 0.1 to 0.15 m lower, in uneven steps
            let origin = 0.2 + 0.1 * ((k as f64 * 0.618_034) % 1.0);
            let sleeper_bottom = origin - 0.1 - 0.05 * ((k as f64 * 0.414_214) % 1.0);
            let place = TinePlacement {
                origin: DVec3::new(0.0, 0.0, origin),
                frame: DQuat::IDENTITY,
                blade_height: 0.085,
                limit_x: 0.03,
                sleeper_bottom,
            };
            let reading = Reading {
                force: DVec3::ZERO,
                stiffness: 0.0,
                sleeper_bottom,
            };
            let mut tine = CycleState::new(0.0, 1).tines.remove(0);
            tine.phase = Phase::Insertion;
            let distance = origin - (sleeper_bottom - inputs.insertion_depth - place.blade_height);
            let steps = (distance / (velocity * dt)).ceil() as usize + 1;
            let arrived = (0..steps).position(|_| {
                advance_tine(&mut tine, &inputs, &place, reading, 0.0, dt) == Some(Phase::Squeeze)
            });
            assert!(
                arrived.is_some(),
                "tip {origin} to an end {distance} m lower never arrived"
            );
        }
    }
}
