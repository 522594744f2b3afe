//! Sphere–sphere stage: evaluates every Verlet pair in parallel into its own slot.

use glam::DVec3;
use rayon::prelude::*;

use super::bond::{bond_step, BondStep};
use super::law::{evaluate, BodyView, ContactGeom, Effects, KernelVisitor, NormalLaw, PairTable};
use super::store::{PairOutput, PairState};
use crate::dem::grid::Periodicity;

/// Pairs per parallel work item (fixed: results never depend on thread count).
const CHUNK: usize = 1024;

/// Read-only inputs of the pair stage.
pub struct PairInputs<'a> {
    /// The bodies.
    pub bodies: BodyView<'a>,
    /// Pair parameters.
    pub table: PairTable<'a>,
    /// Minimum image.
    pub period: Periodicity,
    /// Time step, s.
    pub dt: f64,
}

/// History the stage reads (previous step) and writes (this step).
pub struct PairHistory<'a> {
    /// Pairs.
    pub pairs: &'a [[u32; 2]],
    /// Committed state of the previous step.
    pub old: &'a PairState,
    /// This step's state.
    pub new: &'a mut PairState,
    /// Output per pair (zero where the pair does not touch).
    pub out: &'a mut [PairOutput],
    /// Rolling torque on the first body per pair (empty without rolling).
    pub rolling_out: &'a mut [DVec3],
}

/// The pair stage as a kernel visitor, so `dispatch` compiles one loop per effect set.
pub struct PairStage<'a, 'b> {
    /// Inputs.
    pub inputs: &'b PairInputs<'a>,
    /// Histories and outputs.
    pub history: PairHistory<'b>,
}

/// Splits an optional per-pair buffer into fixed chunks (empty chunks when unused).
fn chunks_of<T>(v: &mut [T], used: bool, n_chunks: usize) -> Vec<&mut [T]> {
    let mut out: Vec<&mut [T]> = if used {
        v.chunks_mut(CHUNK).collect()
    } else {
        Vec::new()
    };
    out.resize_with(n_chunks, || &mut []);
    out
}

/// What a touching (or bonded) pair produced this step.
struct Touch {
    output: PairOutput,
    shear: DVec3,
    rolling: DVec3,
    rate_memory: f64,
    bonded: bool,
}

/// Minimum-image separation of bodies i and j, from i to j, and whether they overlap.
#[inline(always)]
fn separation(inp: &PairInputs, i: usize, j: usize) -> (DVec3, bool) {
    let b = &inp.bodies;
    let d = inp.period.min_image(b.position[j] - b.position[i]);
    let reach = b.radius[i] + b.radius[j];
    (d, d.length_squared() < reach * reach)
}

/// Evaluates pair (i, j) at slot `p` on its own (the path of scenes with
/// bonds); `None` when it neither touches nor holds a bond.
#[inline(always)]
fn pair<L: NormalLaw, E: Effects>(
    inp: &PairInputs,
    old: &PairState,
    p: usize,
    i: usize,
    j: usize,
) -> Option<Touch> {
    let (d, touches) = separation(inp, i, j);
    let bonded = E::BONDS && old.bonded[p];
    if !touches && !bonded {
        return None;
    }
    contact::<L, E>(inp, old, (p, i, j), d, bonded)
}

/// Evaluates pair (i, j) at slot `p`, touching or bonded, from its minimum-image
/// separation `d`; `None` when a bond broke while stretched.
#[inline(always)]
fn contact<L: NormalLaw, E: Effects>(
    inp: &PairInputs,
    old: &PairState,
    (p, i, j): (usize, usize, usize),
    d: DVec3,
    bonded: bool,
) -> Option<Touch> {
    let b = &inp.bodies;
    let (ri, rj) = (b.radius[i], b.radius[j]);
    let reach = ri + rj;
    let dist = d.length_squared().sqrt();
    let normal = d * (1.0 / dist);
    let inv_reach = 1.0 / reach;
    let lever_i = dist * ri * inv_reach;
    let lever_j = dist - lever_i;
    let (wi, wj) = (b.angular_velocity[i], b.angular_velocity[j]);
    let v_i = b.velocity[i] + wi.cross(normal * lever_i);
    let v_j = b.velocity[j] - wj.cross(normal * lever_j);
    let geom = ContactGeom {
        normal,
        overlap: reach - dist,
        rel_vel: v_j - v_i,
        rel_omega: wi - wj,
        r_star: ri * rj * inv_reach,
        m_star: 1.0 / (b.inv_mass[i] + b.inv_mass[j]),
    };
    let params = inp.table.get(b.material[i], b.material[j]);
    let was = old.touching[p];
    let mut shear = if (E::FRICTION || E::BONDS) && was {
        old.shear[p]
    } else {
        DVec3::ZERO
    };
    let mut rolling = if E::ROLLING && was {
        old.rolling[p]
    } else {
        DVec3::ZERO
    };
    let memory = (E::DAMPING && was).then(|| old.rate_memory[p]);
    let mut still_bonded = bonded;
    let held = match params.bond.as_ref().filter(|_| bonded) {
        Some(strength) => match bond_step::<E>(params, strength, &geom, &mut shear, inp.dt) {
            BondStep::Intact(f) => Some(f),
            BondStep::Broken => {
                still_bonded = false;
                None
            }
        },
        None => None,
    };
    let force = match held {
        Some(f) => f,
        // a bond that broke while stretched leaves no contact
        None if geom.overlap <= 0.0 => return None,
        None => evaluate::<L, E>(params, &geom, &mut shear, &mut rolling, memory, inp.dt),
    };
    Some(Touch {
        output: PairOutput {
            force: force.force,
            arm: normal.cross(force.force) * (dist * inv_reach),
        },
        shear,
        rolling: force.rolling,
        rate_memory: force.rate_memory,
        bonded: still_bonded,
    })
}

/// One chunk's share of the step's per-pair buffers (optional ones empty when unused).
struct ChunkBuffers<'c> {
    out: &'c mut [PairOutput],
    touching: &'c mut [bool],
    shear: &'c mut [DVec3],
    rolling: &'c mut [DVec3],
    bonded: &'c mut [bool],
    torque: &'c mut [DVec3],
    memory: &'c mut [f64],
}

impl ChunkBuffers<'_> {
    /// Stores what pair `k` of the chunk produced.
    #[inline(always)]
    fn store<E: Effects>(&mut self, k: usize, t: Touch) {
        self.touching[k] = true;
        self.out[k] = t.output;
        if E::FRICTION || E::BONDS {
            self.shear[k] = t.shear;
        }
        if E::ROLLING {
            self.rolling[k] = t.rolling;
            self.torque[k] = t.rolling;
        }
        if E::BONDS {
            self.bonded[k] = t.bonded;
        }
        if E::DAMPING {
            self.memory[k] = t.rate_memory;
        }
    }

    /// Marks pair `k` of the chunk as not touching; `was` says whether it touched last step.
    #[inline(always)]
    fn release<E: Effects>(&mut self, k: usize, was: bool) {
        // this buffer holds histories only where its flag is set (it last held
        // the step before the previous one), so a snapshot carries no
        // leftovers of pairs that let go
        if self.touching[k] {
            if E::FRICTION || E::BONDS {
                self.shear[k] = DVec3::ZERO;
            }
            if E::ROLLING {
                self.rolling[k] = DVec3::ZERO;
            }
            if E::DAMPING {
                self.memory[k] = 0.0;
            }
        }
        self.touching[k] = false;
        if E::BONDS {
            self.bonded[k] = false;
        }
        // outputs of pairs that do not touch are zero, so the gather needs no
        // flags; only a pair that just let go needs clearing
        if was {
            self.out[k] = PairOutput::default();
            if E::ROLLING {
                self.torque[k] = DVec3::ZERO;
            }
        }
    }
}

/// The pairs of one chunk, `base` the slot of its first.
#[inline(always)]
fn chunk<L: NormalLaw, E: Effects>(
    inp: &PairInputs,
    old: &PairState,
    pairs: &[[u32; 2]],
    base: usize,
    mut buf: ChunkBuffers,
) {
    let n = buf.out.len();
    let here = &pairs[base..base + n];
    let was = &old.touching[base..base + n];
    if E::BONDS {
        // a bond can hold apart pairs: each pair on its own
        for k in 0..n {
            let [i, j] = here[k];
            match pair::<L, E>(inp, old, base + k, i as usize, j as usize) {
                Some(t) => buf.store::<E>(k, t),
                None => buf.release::<E>(k, was[k]),
            }
        }
        return;
    }
    // Sort out the pairs that touch first, without a branch on it (it goes
    // either way at random, and a mispredicted branch per pair cost more than
    // the sort), then evaluate those.
    let mut hits = [0u16; CHUNK];
    let mut seps = [DVec3::ZERO; CHUNK];
    let mut misses = [0u16; CHUNK];
    let (mut n_hits, mut n_misses) = (0, 0);
    for (k, &[i, j]) in here.iter().enumerate() {
        let (d, touches) = separation(inp, i as usize, j as usize);
        hits[n_hits] = k as u16;
        seps[n_hits] = d;
        misses[n_misses] = k as u16;
        n_hits += usize::from(touches);
        n_misses += usize::from(!touches);
    }
    for &k in &misses[..n_misses] {
        buf.release::<E>(k as usize, was[k as usize]);
    }
    for (&k, &d) in hits[..n_hits].iter().zip(&seps[..n_hits]) {
        let k = k as usize;
        let [i, j] = here[k];
        match contact::<L, E>(inp, old, (base + k, i as usize, j as usize), d, false) {
            Some(t) => buf.store::<E>(k, t),
            None => buf.release::<E>(k, was[k]),
        }
    }
}

impl KernelVisitor for PairStage<'_, '_> {
    type Output = ();

    fn visit<L: NormalLaw, E: Effects>(self) {
        let inp = self.inputs;
        let h = self.history;
        let (pairs, old) = (h.pairs, h.old);
        let n_chunks = pairs.len().div_ceil(CHUNK);
        let keeps_shear = E::FRICTION || E::BONDS;
        let shear_chunks = chunks_of(&mut h.new.shear, keeps_shear, n_chunks);
        let rolling_chunks = chunks_of(&mut h.new.rolling, E::ROLLING, n_chunks);
        let bond_chunks = chunks_of(&mut h.new.bonded, E::BONDS, n_chunks);
        let memory_chunks = chunks_of(&mut h.new.rate_memory, E::DAMPING, n_chunks);
        let torque_chunks = chunks_of(h.rolling_out, E::ROLLING, n_chunks);
        h.out
            .par_chunks_mut(CHUNK)
            .zip(h.new.touching.par_chunks_mut(CHUNK))
            .zip(shear_chunks.into_par_iter())
            .zip(rolling_chunks.into_par_iter())
            .zip(bond_chunks.into_par_iter())
            .zip(torque_chunks.into_par_iter())
            .zip(memory_chunks.into_par_iter())
            .enumerate()
            .for_each(
                |(c, ((((((out, touching), shear), rolling), bonded), torque), memory))| {
                    let buf = ChunkBuffers {
                        out,
                        touching,
                        shear,
                        rolling,
                        bonded,
                        torque,
                        memory,
                    };
                    chunk::<L, E>(inp, old, pairs, c * CHUNK, buf);
                },
            );
    }
}
