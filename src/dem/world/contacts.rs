//! The contact stage: every listed pair and sphere–wall contact through its
//! law, then the per-body sums of forces and torques, and the walls' totals.

use fearless_simd::{Level, Simd};
use glam::DVec3;
use rayon::prelude::*;

use super::guards::non_finite_unless;
use super::World;
use crate::dem::contact::active::ActiveEffects;
use crate::dem::contact::dispatch::{dispatch, LawSet};
use crate::dem::contact::law::BodyView;
use crate::dem::contact::pairs::{PairHistory, PairInputs, PairPass};
use crate::dem::contact::params::PairTable;
use crate::dem::contact::store::{PairState, PairStore, PairSums};
use crate::dem::contact::walls::{WallHistory, WallInputs, WallPass, WallStore};
use crate::dem::error::DemError;
use crate::dem::grid::Periodicity;
use crate::dem::integrate::{sum_is_finite, Moved};
use crate::dem::timers::StepPart;
use crate::dem::wall::Wall;

/// The gather skips the pairs that do not touch when fewer than one listed
/// pair in this many touches (a falling or loose bed; a settled packing
/// touches in about six of ten).
const SPARSE_BELOW: usize = 4;

impl World {
    /// Neighbour check and rebuild, then pair and wall contacts into scratch;
    /// returns whether every force and torque is certainly finite
    /// ([`sum_is_finite`]). `displaced` is the drift pass's
    /// [`VerletCheck`] of the bodies, if it made one.
    pub(super) fn contact_stage(
        &mut self,
        dt: f64,
        displaced: Option<Moved>,
    ) -> Result<bool, DemError> {
        let started = std::time::Instant::now();
        let rebuild = self.rebuild_if_needed(displaced);
        self.timers.add(StepPart::Neighbour, started.elapsed());
        let rebuild = rebuild?;
        if rebuild {
            self.timers.rebuilds += 1;
        }
        let ctx = LawContext {
            table: &self.table,
            active: self.active,
            laws: self.laws,
            dt,
        };
        let s = &mut self.scratch;
        let bodies = &self.spheres;
        let view = BodyView {
            position: &s.position,
            velocity: &s.velocity,
            angular_velocity: &s.angular_velocity,
            radius: &bodies.radius,
            inv_mass: &bodies.inv_mass,
            material: &bodies.material,
        };
        let period = Periodicity::of(&self.config.domain);
        let touching = self.timers.time(StepPart::Contacts, || {
            pair_stage(&ctx, view, period, &mut self.neighbours.store, &mut s.pairs)
        });
        if !self.walls.is_empty() {
            self.timers.time(StepPart::Walls, || {
                wall_stage(
                    &ctx,
                    view,
                    &self.walls,
                    &mut self.wall_store,
                    &mut s.wall_history,
                );
            });
        }
        // skipping the pairs that do not touch costs a look at a flag each,
        // and a mispredicted branch wherever touching and not mix
        let sparse = touching < self.neighbours.store.pairs.len() / SPARSE_BELOW;
        let forces_finite = self.timers.time(StepPart::Contacts, || {
            gather(
                &self.neighbours.store,
                sparse.then_some(&s.pairs.touching[..]),
                &self.wall_store,
                &bodies.radius,
                &mut s.force,
                &mut s.torque,
            )
        });
        self.timers.time(StepPart::Walls, || {
            for w in &mut self.walls {
                w.force = DVec3::ZERO;
                w.moment = DVec3::ZERO;
                w.stiffness = 0.0;
            }
            for (slot, o) in self.wall_store.slots.iter().zip(&self.wall_store.out) {
                let w = &mut self.walls[slot.wall as usize];
                w.force -= o.force;
                w.moment += o.wall_moment;
                w.stiffness += o.stiffness;
            }
        });
        Ok(forces_finite)
    }

    /// Contact forces of the initial state, histories frozen (as LAMMPS' setup does).
    pub(super) fn initial_forces(&mut self) -> Result<(), DemError> {
        self.start_forces(true)
    }

    pub(super) fn start_forces(&mut self, make_bonds: bool) -> Result<(), DemError> {
        let s = &mut self.scratch;
        s.position.clone_from(&self.spheres.position);
        s.velocity.clone_from(&self.spheres.velocity);
        s.angular_velocity
            .clone_from(&self.spheres.angular_velocity);
        s.force.resize(self.spheres.len(), DVec3::ZERO);
        s.torque.resize(self.spheres.len(), DVec3::ZERO);
        self.rebuild_if_needed(None)?;
        if make_bonds && self.active.bonds {
            self.create_bonds();
        }
        let forces_finite = self.contact_stage(0.0, None)?;
        let s = &mut self.scratch;
        if let Some(i) = non_finite_unless(forces_finite, &[&s.force, &s.torque]) {
            return Err(self.blow_up(0, i, "initial contact force is not finite"));
        }
        // with dt = 0 no history advanced; the touching flags and wall
        // contacts of the initial state are real state
        let s = &mut self.scratch;
        std::mem::swap(&mut self.spheres.position, &mut s.position);
        std::mem::swap(&mut self.spheres.force, &mut s.force);
        std::mem::swap(&mut self.spheres.torque, &mut s.torque);
        std::mem::swap(&mut self.neighbours.store.state, &mut s.pairs);
        std::mem::swap(&mut self.wall_store.history, &mut s.wall_history);
        self.clumps
            .gather(&self.spheres.force, &self.spheres.torque);
        Ok(())
    }
}

/// Pair parameters, effects and step shared by the contact stages.
struct LawContext<'a> {
    table: &'a PairTable,
    active: ActiveEffects,
    laws: LawSet,
    dt: f64,
}

/// Runs the pair stage into `new`; returns about how many pairs touch.
fn pair_stage(
    ctx: &LawContext,
    bodies: BodyView,
    period: Periodicity,
    store: &mut PairStore,
    new: &mut PairState,
) -> usize {
    let PairStore {
        pairs,
        state: old,
        out,
        rolling_out,
        ..
    } = store;
    new.resize(pairs.len(), old.histories());
    let inputs = PairInputs {
        bodies,
        table: ctx.table,
        period,
        dt: ctx.dt,
        simd: fearless_simd::Level::new(),
    };
    let stage = PairPass {
        inputs: &inputs,
        history: PairHistory {
            pairs,
            old,
            new,
            out,
            rolling_out,
        },
    };
    dispatch(ctx.laws, &ctx.active, stage)
}

fn wall_stage(
    ctx: &LawContext,
    bodies: BodyView,
    walls: &[Wall],
    store: &mut WallStore,
    history_new: &mut Vec<WallHistory>,
) {
    history_new.resize(store.history.len(), WallHistory::default());
    let inputs = WallInputs {
        bodies,
        walls,
        table: ctx.table,
        dt: ctx.dt,
    };
    let WallStore {
        slots,
        triangles,
        history,
        out,
        ..
    } = store;
    let stage = WallPass {
        inputs: &inputs,
        slots,
        triangles,
        history_old: history,
        history_new,
        out,
    };
    dispatch(ctx.laws, &ctx.active, stage);
}

/// Per-body sums of pair and wall contributions, in a fixed order, reading
/// only the pairs that touch when given this step's flags (walking them,
/// [`PairStore::sums_of_touching`], unless rolling torques are summed too);
/// returns whether every force and torque is certainly finite
/// ([`sum_is_finite`]).
fn gather(
    pairs: &PairStore,
    touching: Option<&[bool]>,
    walls: &WallStore,
    radius: &[f64],
    force: &mut [DVec3],
    torque: &mut [DVec3],
) -> bool {
    const CHUNK: usize = 1024;
    let walked = touching.filter(|_| pairs.rolling_out.is_empty());
    if let Some(touching) = walked {
        pairs.sums_of_touching(touching, force, torque);
    }
    let level = Level::new();
    force
        .par_chunks_mut(CHUNK)
        .zip(torque.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (f, t))| {
            let (base, n) = (c * CHUNK, f.len());
            let radius = &radius[base..base + n];
            if walked.is_some() {
                // the walk left each body's pair torque before its radius factor
                for (t, r) in t.iter_mut().zip(radius) {
                    *t *= *r;
                }
            } else {
                let sums = BodySums {
                    pairs: pairs.sums(base, n),
                    touching,
                    radius,
                };
                fearless_simd::dispatch!(level, simd => sums.write(simd, f, t));
            }
            if !walls.out.is_empty() {
                walls.sums(base, n).add_to(f, t);
            }
            sum_is_finite(f) & sum_is_finite(t)
        })
        .reduce(|| true, |a, b| a & b)
}

/// The pair sums of a run of bodies.
struct BodySums<'a> {
    pairs: PairSums<'a>,
    /// This step's flag per pair, when the pair sums read only the pairs that touch.
    touching: Option<&'a [bool]>,
    radius: &'a [f64],
}

impl BodySums<'_> {
    /// Writes the run's forces and torques into `force` and `torque`. A
    /// method, not a closure, so that the pair sums inline into `simd`'s
    /// target features.
    #[inline(always)]
    fn write<S: Simd>(&self, simd: S, force: &mut [DVec3], torque: &mut [DVec3]) {
        // chosen once per run of bodies, so each choice compiles to a loop of its own
        match self.touching {
            None => self.write_counting(simd, force, torque, |_| true),
            Some(touching) => self.write_counting(simd, force, torque, |p| touching[p]),
        }
    }

    /// [`Self::write`], the pair sums over the pairs that `counts`.
    #[inline(always)]
    fn write_counting<S: Simd>(
        &self,
        simd: S,
        force: &mut [DVec3],
        torque: &mut [DVec3],
        counts: impl Fn(usize) -> bool + Copy,
    ) {
        let n = self.radius.len();
        let (force, torque) = (&mut force[..n], &mut torque[..n]);
        for k in 0..n {
            (force[k], torque[k]) = self.pairs.of(simd, k, self.radius[k], counts);
        }
    }
}
