//! A step's clump passes, run in parallel: each clump's kicks, rotation and
//! force sum read only that clump and its members, and each member sphere
//! is placed from its own clump alone, so the results are the same bits
//! whatever the number of threads.
//!
//! The members are placed and spun here, a run of consecutive clumps and
//! their members to a work item, not in the spheres' kick passes: each
//! member is then written from its clump's state in registers, where a
//! member kicked among the spheres looked up its owner, its arm and its
//! clump's state, each from memory, twice a step. The passes are memory
//! bound (a bed of stones is tens of member spheres per stone), so a
//! member's arm is turned again from its offset wherever it is needed
//! rather than kept, and inside a run of steps its velocity is written
//! only in the first half, the one the contacts read.

use std::ops::Range;

use glam::{DMat3, DQuat, DVec3};
use rayon::prelude::*;

use super::rigid::{spin, ClumpMotion, Clumps};
use crate::dem::domain::Domain;
use crate::dem::integrate::{sum_is_finite, DriftCheck, Drifted, KickInputs, VerletCheck};

/// Clumps per parallel work item of the rigid-body passes: a clump's five
/// rotations cost about as much as a dozen sphere kicks.
const CLUMPS_PER_TASK: usize = 64;
/// Clumps per parallel work item of the member passes: 16 stones of the
/// library are about 600 member spheres.
const CLUMPS_PER_RUN: usize = 16;

/// A step's working state for the clumps; never part of the saved state.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClumpScratch {
    /// The clumps' motion after this step, while the world's stays the last
    /// good state.
    pub motion: ClumpMotion,
    /// Per clump: world angular velocity.
    spin: Vec<DVec3>,
    /// The work items of this step's member passes, made in the first half
    /// and used again in the second.
    runs: Vec<MemberRun>,
}

/// What the members' placement reads besides the clumps: where the members
/// were (a member may sit one or more periods from its clump, wrapped at a
/// rebuild), the domain's periods, and the lists' displacement check.
pub struct MemberFrame<'a> {
    /// Positions at the start of the step.
    pub position: &'a [DVec3],
    /// The periods of the domain.
    pub domain: &'a Domain,
    /// The check of the new positions against the neighbour lists.
    pub verlet: &'a VerletCheck<'a>,
}

impl ClumpScratch {
    /// First half of a step for the clumps and their members: the half kick
    /// and drift of each clump from `clumps`' motion, then each member
    /// placed, moving and spinning with it, into `members` (the spheres'
    /// scratch arrays; free spheres untouched). Returns what the drift
    /// found of the members, as the spheres' drift pass does of the rest.
    pub fn first_half(
        &mut self,
        clumps: &Clumps,
        (loads, dt): (&KickInputs, f64),
        members: Drifted,
        frame: &MemberFrame,
    ) -> DriftCheck {
        self.kick_and_turn(clumps, loads, dt);
        self.runs = member_runs(clumps);
        let domain = frame.domain;
        match domain.any_periodic() {
            true => {
                let image = KeptImage {
                    before: frame.position,
                    size: domain.size(),
                    periodic: domain.periodic,
                };
                self.place_members(clumps, members, frame.verlet, image)
            }
            // nothing wraps: the members' last positions need not be read
            false => self.place_members(clumps, members, frame.verlet, Unwrapped),
        }
    }

    /// Each member placed where its clump puts it (as `image` says, for a
    /// member that may sit periods from its clump), moving and spinning with
    /// it, into `members`; the new positions checked against `verlet`.
    fn place_members(
        &self,
        clumps: &Clumps,
        members: Drifted,
        verlet: &VerletCheck,
        image: impl Image,
    ) -> DriftCheck {
        let runs = &self.runs;
        let (motion, spin) = (&self.motion, &self.spin);
        runs.par_iter()
            .zip(split_by_runs(members.position, runs))
            .zip(split_by_runs(members.velocity, runs))
            .zip(split_by_runs(members.angular_velocity, runs))
            .map(|(((run, x), v), w)| {
                let mut found = DriftCheck::NOTHING;
                for c in run.clumps.clone() {
                    let turn = arm_turn(motion.orientation[c]);
                    let (centre, velocity) = (motion.position[c], motion.velocity[c]);
                    let omega = spin[c];
                    let members = clumps.members(c);
                    let first = members.start;
                    let local = local_range(members.clone(), run.spheres.start);
                    let to = x[local.clone()]
                        .iter_mut()
                        .zip(&mut v[local.clone()])
                        .zip(&mut w[local.clone()]);
                    let from = members.clone().zip(&clumps.offset[members]);
                    for (((x, v), w), (p, &offset)) in to.zip(from) {
                        let arm = turn * offset;
                        *x = image.place(p, centre + arm);
                        *v = velocity + omega.cross(arm);
                        *w = omega;
                    }
                    found = found.and(DriftCheck {
                        positions_finite: sum_is_finite(&x[local.clone()]),
                        moved: verlet.moved(&x[local], first),
                    });
                }
                found
            })
            .reduce(|| DriftCheck::NOTHING, DriftCheck::and)
    }

    /// Each clump's first half kick, its free rotation and its drift.
    fn kick_and_turn(&mut self, clumps: &Clumps, loads: &KickInputs, dt: f64) {
        let n = clumps.len();
        let m = &mut self.motion;
        for v in [&mut m.position, &mut m.velocity, &mut m.momentum] {
            v.resize(n, DVec3::ZERO);
        }
        m.orientation.resize(n, DQuat::IDENTITY);
        self.spin.resize(n, DVec3::ZERO);
        let old = &clumps.motion;
        m.position
            .par_iter_mut()
            .zip(m.velocity.par_iter_mut())
            .zip(m.orientation.par_iter_mut())
            .zip(m.momentum.par_iter_mut())
            .zip(self.spin.par_iter_mut())
            .enumerate()
            .with_min_len(CLUMPS_PER_TASK)
            .for_each(|(c, ((((x, v), q), l), w))| {
                let (v_half, l_half) = clumps.half_kick(
                    c,
                    (old.force[c], old.torque[c]),
                    (old.velocity[c], old.momentum[c], old.orientation[c]),
                    loads,
                    dt,
                );
                (*q, *l) = clumps.rotate(c, old.orientation[c], l_half, dt);
                *v = v_half;
                *x = old.position[c] + v_half * dt;
                *w = spin(*q, *l, clumps.inertia[c]);
            });
    }

    /// Second half of a step for the clumps and their members: each clump
    /// sums its members' new forces and torques and takes its second half
    /// kick, then its members take its new velocity and spin, written into
    /// `velocities` (the spheres' scratch arrays) in the same work item,
    /// while the clump's members are still in cache. Returns whether every
    /// member's new velocity is certainly finite.
    ///
    /// Unless `members_read`, only the members of a clump whose new motion
    /// is not finite are written (so that the step's guard finds them): the
    /// next step's first half writes every member again before anything
    /// reads them, and [`place_member_velocities`] writes them where a run
    /// of steps ends.
    pub fn second_half(
        &mut self,
        clumps: &Clumps,
        (loads, dt): (&KickInputs, f64),
        (force, torque): (&[DVec3], &[DVec3]),
        (velocity, angular_velocity): (&mut [DVec3], &mut [DVec3]),
        members_read: bool,
    ) -> bool {
        let runs = &self.runs;
        let ClumpMotion {
            velocity: centre,
            orientation,
            momentum,
            force: clump_force,
            torque: clump_torque,
            ..
        } = &mut self.motion;
        let n = clumps.len();
        clump_force.resize(n, DVec3::ZERO);
        clump_torque.resize(n, DVec3::ZERO);
        let kicked = KickedRun::split([centre, momentum, clump_force, clump_torque]);
        runs.par_iter()
            .zip(kicked)
            .zip(split_by_runs(velocity, runs))
            .zip(split_by_runs(angular_velocity, runs))
            .map(|(((run, kicked), v), w)| {
                let mut finite = true;
                for (k, c) in run.clumps.clone().enumerate() {
                    let q = orientation[c];
                    let turn = arm_turn(q);
                    let arm = |p: usize| turn * clumps.offset[p];
                    let (f, t) = clumps.member_sum(c, arm, force, torque);
                    let before = (kicked.velocity[k], kicked.momentum[k], q);
                    let (centre_velocity, l) = clumps.half_kick(c, (f, t), before, loads, dt);
                    let omega = spin(q, l, clumps.inertia[c]);
                    (kicked.force[k], kicked.torque[k]) = (f, t);
                    (kicked.velocity[k], kicked.momentum[k]) = (centre_velocity, l);
                    let moving = centre_velocity.is_finite() && omega.is_finite();
                    if members_read || !moving {
                        let local = local_range(clumps.members(c), run.spheres.start);
                        let members = (&mut v[local.clone()], &mut w[local.clone()]);
                        move_members(clumps, c, (turn, centre_velocity, omega), members);
                        // every member spins as its clump does
                        finite &= sum_is_finite(&v[local]) & omega.is_finite();
                    }
                }
                finite
            })
            .reduce(|| true, |a, b| a & b)
    }
}

/// Writes every clump member's velocity and spin from its clump's motion as
/// it stands, as a step's second half writes them: what a run of steps
/// that left them to the next step's first half does where it ends.
pub fn place_member_velocities(
    clumps: &Clumps,
    (velocity, angular_velocity): (&mut [DVec3], &mut [DVec3]),
) {
    let runs = member_runs(clumps);
    let motion = &clumps.motion;
    runs.par_iter()
        .zip(split_by_runs(velocity, &runs))
        .zip(split_by_runs(angular_velocity, &runs))
        .for_each(|((run, v), w)| {
            for c in run.clumps.clone() {
                let q = motion.orientation[c];
                let omega = spin(q, motion.momentum[c], clumps.inertia[c]);
                let local = local_range(clumps.members(c), run.spheres.start);
                let clump = (arm_turn(q), motion.velocity[c], omega);
                move_members(clumps, c, clump, (&mut v[local.clone()], &mut w[local]));
            }
        });
}

/// Clump `c`'s members' velocities and spins, into `v` and `w` (the
/// members' own parts of the spheres' arrays), from the clump's `turn`
/// (see [`arm_turn`]), centre velocity and world spin.
#[inline(always)]
fn move_members(
    clumps: &Clumps,
    c: usize,
    (turn, centre_velocity, omega): (DMat3, DVec3, DVec3),
    (v, w): (&mut [DVec3], &mut [DVec3]),
) {
    let offsets = &clumps.offset[clumps.members(c)];
    for ((v, w), &offset) in v.iter_mut().zip(w.iter_mut()).zip(offsets) {
        *v = centre_velocity + omega.cross(turn * offset);
        *w = omega;
    }
}

/// What the second half writes of one member run's clumps, a slice per
/// quantity over the run's clumps.
struct KickedRun<'a> {
    velocity: &'a mut [DVec3],
    momentum: &'a mut [DVec3],
    force: &'a mut [DVec3],
    torque: &'a mut [DVec3],
}

impl<'a> KickedRun<'a> {
    /// The parts of the clumps' velocity, momentum, force and torque that
    /// each member run's clumps own ([`member_runs`] makes runs of
    /// [`CLUMPS_PER_RUN`] clumps in order).
    fn split([velocity, momentum, force, torque]: [&'a mut [DVec3]; 4]) -> Vec<Self> {
        let chunks = |values: &'a mut [DVec3]| values.chunks_mut(CLUMPS_PER_RUN);
        chunks(velocity)
            .zip(chunks(momentum))
            .zip(chunks(force))
            .zip(chunks(torque))
            .map(|(((velocity, momentum), force), torque)| KickedRun {
                velocity,
                momentum,
                force,
                torque,
            })
            .collect()
    }
}

/// The matrix that turns a clump's member offsets into arms from its
/// centre: it turns a stone's dozens of offsets in fewer operations than its
/// quaternion does, and both halves of a step take it from the same
/// orientation, so the arms they make are the same bits.
#[inline(always)]
fn arm_turn(orientation: DQuat) -> DMat3 {
    DMat3::from_quat(orientation)
}

/// Where a member goes, from where its clump puts it.
trait Image: Sync {
    /// Member sphere `p`'s position, placed at `rigid` by its clump.
    fn place(&self, p: usize, rigid: DVec3) -> DVec3;
}

/// A domain without periodic axes: a member is where its clump puts it.
struct Unwrapped;

impl Image for Unwrapped {
    #[inline(always)]
    fn place(&self, _: usize, rigid: DVec3) -> DVec3 {
        // the zero image the periodic form adds on no axis, so that a
        // coordinate of −0.0 reads as it always has
        rigid + DVec3::ZERO
    }
}

/// A domain with periodic axes: a member stays the image it was at the
/// step's start (`before`), whole periods from where its clump puts it.
struct KeptImage<'a> {
    before: &'a [DVec3],
    size: DVec3,
    periodic: [bool; 3],
}

impl Image for KeptImage<'_> {
    #[inline(always)]
    fn place(&self, p: usize, rigid: DVec3) -> DVec3 {
        rigid + image(self.before[p] - rigid, self.size, self.periodic)
    }
}

/// The periods to add to a member placed at `rigid` by its clump so that it
/// stays the image it was, `offset` from `rigid` (whole periods, wrapped at
/// a rebuild).
#[inline(always)]
fn image(offset: DVec3, size: DVec3, periodic: [bool; 3]) -> DVec3 {
    let mut image = DVec3::ZERO;
    for a in 0..3 {
        if periodic[a] {
            // nearly every member is in its clump's period, which a
            // comparison finds without the division: `round(offset / size)`
            // is then a zero of the offset's sign
            image[a] = match offset[a].abs() < 0.5 * size[a] {
                true => 0.0f64.copysign(offset[a]),
                false => size[a] * whole_periods(offset[a] / size[a]),
            };
        }
    }
    image
}

/// `periods` rounded, a call of its own: `round` is a library call, which
/// the compiler otherwise makes for every member and then selects the
/// quick answer.
#[cold]
#[inline(never)]
fn whole_periods(periods: f64) -> f64 {
    periods.round()
}

/// Consecutive clumps that are one work item of a member pass, and the
/// spheres from the first one's first member to the last one's last (free
/// spheres added between them included, and left alone).
#[derive(Debug, Clone, PartialEq)]
struct MemberRun {
    clumps: Range<usize>,
    spheres: Range<usize>,
}

/// The clumps in runs of [`CLUMPS_PER_RUN`]. A world grows only at its end,
/// so each clump's members follow the last one's.
fn member_runs(clumps: &Clumps) -> Vec<MemberRun> {
    (0..clumps.len())
        .step_by(CLUMPS_PER_RUN)
        .map(|start| {
            let end = (start + CLUMPS_PER_RUN).min(clumps.len());
            MemberRun {
                clumps: start..end,
                spheres: clumps.members(start).start..clumps.members(end - 1).end,
            }
        })
        .collect()
}

/// `spheres` counted from sphere `base`.
fn local_range(spheres: Range<usize>, base: usize) -> Range<usize> {
    spheres.start - base..spheres.end - base
}

/// The parts of `values` that `runs` span, in order.
fn split_by_runs<'a, T>(mut values: &'a mut [T], runs: &[MemberRun]) -> Vec<&'a mut [T]> {
    let mut at = 0;
    runs.iter()
        .map(|run| {
            let (_, from_start) = std::mem::take(&mut values).split_at_mut(run.spheres.start - at);
            let (part, rest) = from_start.split_at_mut(run.spheres.len());
            values = rest;
            at = run.spheres.end;
            part
        })
        .collect()
}

/// The runs of free spheres among `n` spheres, between the clumps' members.
pub fn free_runs(clumps: &Clumps, n: usize) -> impl Iterator<Item = Range<usize>> + '_ {
    let mut from = 0;
    let mut next_clump = 0;
    std::iter::from_fn(move || {
        while from < n {
            let members = (next_clump < clumps.len()).then(|| clumps.members(next_clump));
            let until = members.as_ref().map_or(n, |m| m.start);
            let free = from..until;
            if let Some(m) = members {
                from = m.end;
                next_clump += 1;
            } else {
                from = n;
            }
            if !free.is_empty() {
                return Some(free);
            }
        }
        None
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Clumps of `counts` members, each after `gap` free spheres; the
    /// world then ends with `tail` more.
    fn laid_out(counts: &[u32], gap: u32, tail: u32) -> (Clumps, usize) {
        let mut clumps = Clumps::default();
        let mut n = 0;
        for &count in counts {
            n += gap;
            clumps.first.push(n);
            clumps.count.push(count);
            clumps.mass.push(1.0);
            n += count;
        }
        (clumps, (n + tail) as usize)
    }

    #[test]
    fn the_free_runs_are_the_spheres_between_and_after_the_clumps() {
        let (clumps, n) = laid_out(&[3, 2], 2, 4);
        assert_eq!(
            free_runs(&clumps, n).collect::<Vec<_>>(),
            [0..2, 5..7, 9..13]
        );
        let (adjacent, n) = laid_out(&[3, 2], 0, 0);
        assert_eq!(free_runs(&adjacent, n).count(), 0);
        let (none, _) = laid_out(&[], 0, 0);
        let all: Vec<Range<usize>> = free_runs(&none, 6).collect();
        assert_eq!(all, vec![Range { start: 0, end: 6 }]);
    }

    #[test]
    fn member_runs_cover_every_clump_once_and_split_the_spheres_they_span() {
        let counts: Vec<u32> = (0..CLUMPS_PER_RUN as u32 * 2 + 3)
            .map(|c| 1 + c % 4)
            .collect();
        let (clumps, n) = laid_out(&counts, 1, 2);
        let runs = member_runs(&clumps);
        assert_eq!(runs.len(), 3);
        let covered: Vec<usize> = runs.iter().flat_map(|r| r.clumps.clone()).collect();
        assert_eq!(covered, (0..counts.len()).collect::<Vec<_>>());
        let mut values: Vec<usize> = (0..n).collect();
        for (run, part) in runs.iter().zip(split_by_runs(&mut values, &runs)) {
            assert_eq!(part.first(), Some(&run.spheres.start));
            assert_eq!(part.len(), run.spheres.len());
            let last = run.clumps.end - 1;
            assert_eq!(run.spheres.end, clumps.members(last).end);
        }
    }
}
