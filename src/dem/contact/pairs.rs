//! Sphere–sphere stage: evaluates every Verlet pair in parallel into its own slot.

use fearless_simd::{dispatch, Level, Simd};
use glam::DVec3;
use rayon::prelude::*;

use super::bond::{bond_step, BondStep};
use super::dispatch::KernelVisitor;
use super::lanes::{evaluate_group, ChunkHistory, Group, LANES};
use super::law::{evaluate, BodyView, ContactGeom, Effects, NormalLaw};
use super::params::{PairParams, PairTable};
use super::sift::{sift, Sifted};
use super::store::{PairOutput, PairState};
use crate::dem::grid::Periodicity;

/// Pairs per parallel work item (fixed: results never depend on thread count).
pub(super) const CHUNK: usize = 1024;

/// Read-only inputs of the pair stage.
pub struct PairInputs<'a> {
    /// The bodies.
    pub bodies: BodyView<'a>,
    /// Pair parameters.
    pub table: &'a PairTable,
    /// Minimum image.
    pub period: Periodicity,
    /// Time step, s.
    pub dt: f64,
    /// The SIMD instructions this processor has.
    pub simd: Level,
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
pub struct PairPass<'a, 'b> {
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
struct PairResult {
    output: PairOutput,
    shear: DVec3,
    rolling: DVec3,
    rate_memory: f64,
    bonded: bool,
}

/// Minimum-image separation of bodies i and j, from i to j, and whether they overlap.
#[inline(always)]
pub(super) fn separation(inp: &PairInputs, i: usize, j: usize) -> (DVec3, bool) {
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
) -> Option<PairResult> {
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
) -> Option<PairResult> {
    let b = &inp.bodies.same_length();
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
    let params = inp.table.params(b.material[i], b.material[j]);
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
    Some(PairResult {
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
    /// The same buffers, reborrowed, each one the effects `E` use cut to the
    /// length of `out`, so that storing a pair checks its index once, not
    /// once per buffer (as [`BodyView::same_length`]). Call it inside the
    /// loop's function: lengths read through a reference are not known equal.
    #[inline(always)]
    fn same_length<E: Effects>(&mut self) -> ChunkBuffers<'_> {
        let n = self.out.len();
        fn cut<T>(v: &mut [T], n: usize, used: bool) -> &mut [T] {
            if used {
                &mut v[..n]
            } else {
                v
            }
        }
        ChunkBuffers {
            touching: &mut self.touching[..n],
            shear: cut(self.shear, n, E::FRICTION || E::BONDS),
            rolling: cut(self.rolling, n, E::ROLLING),
            torque: cut(self.torque, n, E::ROLLING),
            bonded: cut(self.bonded, n, E::BONDS),
            memory: cut(self.memory, n, E::DAMPING),
            out: self.out,
        }
    }

    /// Stores what pair `k` of the chunk produced.
    #[inline(always)]
    fn store<E: Effects>(&mut self, k: usize, t: PairResult) {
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

/// Where a chunk's pairs are sorted into those that touch and those that do
/// not. Its contents are never read before the chunk writes them, so each
/// thread makes one, once ([`SIFT_SCRATCH`]); a chunk forks no parallel
/// work, so no other chunk runs on its thread while it holds the scratch.
struct SiftScratch {
    hits: Box<[u16; CHUNK]>,
    seps: Box<[DVec3; CHUNK]>,
    misses: Box<[u16; CHUNK]>,
}

impl SiftScratch {
    fn new() -> Self {
        SiftScratch {
            hits: Box::new([0; CHUNK]),
            seps: Box::new([DVec3::ZERO; CHUNK]),
            misses: Box::new([0; CHUNK]),
        }
    }
}

thread_local! {
    /// This thread's sift scratch (28 KiB). Made per rayon job instead, it
    /// would be zero-filled for every piece the job is split into.
    static SIFT_SCRATCH: std::cell::RefCell<SiftScratch> =
        std::cell::RefCell::new(SiftScratch::new());
}

/// The pairs of one chunk, `base` the slot of its first; returns how many
/// touch (the sift's count: as a bond can hold apart pairs, with bonds every
/// pair is counted).
#[inline(always)]
fn chunk<L: NormalLaw, E: Effects>(
    inp: &PairInputs,
    old: &PairState,
    pairs: &[[u32; 2]],
    base: usize,
    mut buf: ChunkBuffers,
    scratch: &mut SiftScratch,
) -> usize {
    let buf = &mut buf.same_length::<E>();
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
        return n;
    }
    // Sort out the pairs that touch first, without a branch on it (it goes
    // either way at random, and a mispredicted branch per pair cost more than
    // the sort), then evaluate those.
    let SiftScratch { hits, seps, misses } = scratch;
    let sifted = Sifted { hits, seps, misses };
    let (n_hits, n_misses) = dispatch!(inp.simd, simd => sift(simd, inp, here, sifted));
    for &k in &misses[..n_misses] {
        buf.release::<E>(k as usize, was[k as usize]);
    }
    let touching = ChunkPairs {
        inp,
        old,
        pairs: here,
        base,
        was,
    };
    let (hits, seps) = (&hits[..n_hits], &seps[..n_hits]);
    // rolling resistance and a zero step stay with the scalar code
    let grouped = if !E::ROLLING && inp.dt > 0.0 {
        dispatch!(inp.simd, simd => in_lanes::<_, L, E>(simd, &touching, hits, seps, buf))
    } else {
        0
    };
    for (&k, &d) in hits[grouped..].iter().zip(&seps[grouped..]) {
        touching.one::<L, E>(k as usize, d, buf);
    }
    n_hits
}

/// What evaluating the touching pairs of a chunk reads.
struct ChunkPairs<'c, 'a> {
    inp: &'c PairInputs<'a>,
    old: &'c PairState,
    /// The chunk's pairs.
    pairs: &'c [[u32; 2]],
    /// Slot of the chunk's first pair.
    base: usize,
    /// Whether each of the chunk's pairs touched last step.
    was: &'c [bool],
}

impl ChunkPairs<'_, '_> {
    /// Evaluates the chunk's pair `k`, separation `d`, with the scalar code.
    #[inline(always)]
    fn one<L: NormalLaw, E: Effects>(&self, k: usize, d: DVec3, buf: &mut ChunkBuffers) {
        let [i, j] = self.pairs[k];
        let at = (self.base + k, i as usize, j as usize);
        match contact::<L, E>(self.inp, self.old, at, d, false) {
            Some(t) => buf.store::<E>(k, t),
            None => buf.release::<E>(k, self.was[k]),
        }
    }
}

/// The parameters a group's pairs (bodies `body`) share; `None` when their
/// material pairs differ. A scene of one material (most are) skips the look
/// at the bodies' materials.
#[inline(always)]
fn shared_params<'t>(
    table: &'t PairTable,
    material: &[u16],
    body: &[[usize; 2]; LANES],
) -> Option<&'t PairParams> {
    if table.n_materials() == 1 {
        return Some(table.params(0, 0));
    }
    let m = body.map(|[i, j]| (material[i], material[j]));
    m.iter()
        .all(|&x| x == m[0])
        .then(|| table.params(m[0].0, m[0].1))
}

/// Evaluates the touching pairs (chunk indices `hits`, separations `seps`)
/// in groups of [`LANES`], handing the lanes off the common path to the
/// scalar code; returns how many it took (the rest make no whole group).
#[inline(always)]
fn in_lanes<S: Simd, L: NormalLaw, E: Effects>(
    simd: S,
    t: &ChunkPairs,
    hits: &[u16],
    seps: &[DVec3],
    buf: &mut ChunkBuffers,
) -> usize {
    let buf = &mut buf.same_length::<E>();
    let old = ChunkHistory::of::<E>(t.old, t.base, t.was.len());
    let b = &t.inp.bodies;
    let groups = hits.len() / LANES;
    for (ks, ds) in hits.chunks_exact(LANES).zip(seps.chunks_exact(LANES)) {
        let ks: [usize; LANES] = std::array::from_fn(|l| ks[l] as usize);
        let body = ks.map(|k| t.pairs[k].map(|b| b as usize));
        let Some(params) = shared_params(t.inp.table, b.material, &body) else {
            for (&k, &d) in ks.iter().zip(ds) {
                t.one::<L, E>(k, d, buf);
            }
            continue;
        };
        let group = Group {
            index: ks,
            body,
            separation: std::array::from_fn(|l| ds[l]),
            params,
        };
        let r = evaluate_group::<S, L, E>(simd, t.inp, &old, &group);
        for (l, (&k, &d)) in ks.iter().zip(ds).enumerate() {
            // a pair that did not touch last step starts with no history
            if r.redo & (1 << l) != 0 || !t.was[k] {
                t.one::<L, E>(k, d, buf);
            } else {
                let touch = PairResult {
                    output: r.output[l],
                    shear: r.shear[l],
                    rolling: DVec3::ZERO,
                    rate_memory: r.rate_memory[l],
                    bonded: false,
                };
                buf.store::<E>(k, touch);
            }
        }
    }
    groups * LANES
}

impl KernelVisitor for PairPass<'_, '_> {
    /// About how many pairs touch ([`chunk`]'s counts summed).
    type Output = usize;

    fn visit<L: NormalLaw, E: Effects>(self) -> usize {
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
            .map(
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
                    SIFT_SCRATCH.with_borrow_mut(|scratch| {
                        chunk::<L, E>(inp, old, pairs, c * CHUNK, buf, scratch)
                    })
                },
            )
            .sum()
    }
}

#[cfg(test)]
mod tests {
    //! The lanes must give every bit the scalar code gives, on every SIMD
    //! level this processor has, for every path a contact can take.
    use super::*;
    use crate::dem::contact::dispatch::With;
    use crate::dem::contact::hertz::HertzLaw;
    use crate::dem::contact::lanes::levels;
    use crate::dem::contact::law::MixedLaw;
    use crate::dem::contact::linear::LinearLaw;
    use crate::dem::contact::store::Histories;
    use crate::dem::domain::Domain;
    use crate::dem::material::{Interaction, Material};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The heap's cell: periodic along x, so that pairs across it fold.
    fn cell() -> Periodicity {
        let domain = Domain::new(DVec3::splat(-0.06), DVec3::splat(0.06));
        Periodicity::of(&domain.with_periodic([true, false, false]))
    }

    /// A random heap of overlapping spheres with random histories.
    struct Heap {
        position: Vec<DVec3>,
        velocity: Vec<DVec3>,
        angular_velocity: Vec<DVec3>,
        radius: Vec<f64>,
        inv_mass: Vec<f64>,
        material: Vec<u16>,
        pairs: Vec<[u32; 2]>,
        old: PairState,
    }

    fn heap(seed: u64) -> Heap {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = 400;
        let mut v = |s: f64| {
            DVec3::new(
                rng.random_range(-s..s),
                rng.random_range(-s..s),
                rng.random_range(-s..s),
            )
        };
        let position: Vec<DVec3> = (0..n).map(|_| v(0.06)).collect();
        let velocity = (0..n).map(|_| v(0.3)).collect();
        let angular_velocity = (0..n).map(|_| v(20.0)).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
        let radius: Vec<f64> = (0..n).map(|_| rng.random_range(0.008..0.012)).collect();
        let inv_mass = (0..n).map(|_| rng.random_range(50.0..300.0)).collect();
        // mostly one material, so that most groups share their parameters
        let material = (0..n).map(|_| u16::from(rng.random_bool(0.1))).collect();
        let mut pairs = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let reach = radius[i] + radius[j];
                let d = cell().min_image(position[j] - position[i]);
                if d.length() < 1.05 * reach {
                    pairs.push([i as u32, j as u32]);
                }
            }
        }
        let keep = Histories {
            shear: true,
            rolling: false,
            bonds: false,
            damping: true,
        };
        let mut old = PairState::default();
        old.resize(pairs.len(), keep);
        for p in 0..pairs.len() {
            // most touched last step; a few start now
            if rng.random_bool(0.9) {
                old.touching[p] = true;
                let s = 10f64.powf(rng.random_range(-9.0..-5.0));
                old.shear[p] = DVec3::new(
                    rng.random_range(-s..s),
                    rng.random_range(-s..s),
                    rng.random_range(-s..s),
                );
                old.rate_memory[p] = rng.random_range(-0.05..0.05);
            }
        }
        Heap {
            position,
            velocity,
            angular_velocity,
            radius,
            inv_mass,
            material,
            pairs,
            old,
        }
    }

    fn table(law: &Interaction) -> PairTable {
        let basalt = Material {
            name: "basalt".into(),
            density: 2750.0,
            youngs_modulus: 50e9,
            poisson: 0.2,
        };
        let granite = Material {
            name: "granite".into(),
            density: 2650.0,
            youngs_modulus: 40e9,
            poisson: 0.25,
        };
        let m = [&basalt, &granite];
        let mut table = PairTable::new(2);
        for (a, b) in [(0, 0), (0, 1), (1, 1)] {
            table.set(a, b, PairParams::new(m[a], m[b], law));
        }
        table
    }

    /// The pair stage's inputs over heap `h` at `level`.
    fn inputs<'h>(h: &'h Heap, table: &'h PairTable, level: Level) -> PairInputs<'h> {
        PairInputs {
            bodies: BodyView {
                position: &h.position,
                velocity: &h.velocity,
                angular_velocity: &h.angular_velocity,
                radius: &h.radius,
                inv_mass: &h.inv_mass,
                material: &h.material,
            },
            table,
            period: cell(),
            dt: 1e-5,
            simd: level,
        }
    }

    /// The pair stage at `level` against each pair evaluated by the scalar code.
    fn check<L: NormalLaw, E: Effects>(law: &Interaction, level: Level) -> usize {
        let h = heap(7);
        let table = table(law);
        let inputs = inputs(&h, &table, level);
        let mut new = PairState::default();
        new.resize(h.pairs.len(), h.old.histories());
        let mut out = vec![PairOutput::default(); h.pairs.len()];
        let stage = PairPass {
            inputs: &inputs,
            history: PairHistory {
                pairs: &h.pairs,
                old: &h.old,
                new: &mut new,
                out: &mut out,
                rolling_out: &mut [],
            },
        };
        stage.visit::<L, E>();
        let across =
            |&[i, j]: &[u32; 2]| (h.position[j as usize].x - h.position[i as usize].x).abs() > 0.06;
        assert!(h.pairs.iter().any(across), "no pair across the cell");
        let mut touching = 0;
        for (p, &[i, j]) in h.pairs.iter().enumerate() {
            let expected = pair::<L, E>(&inputs, &h.old, p, i as usize, j as usize);
            assert_eq!(new.touching[p], expected.is_some(), "pair {p}");
            if let Some(t) = expected {
                touching += 1;
                assert_eq!(out[p], t.output, "pair {p} output");
                if E::FRICTION {
                    assert_eq!(new.shear[p], t.shear, "pair {p} shear");
                }
                if E::DAMPING {
                    assert_eq!(
                        new.rate_memory[p].to_bits(),
                        t.rate_memory.to_bits(),
                        "pair {p} memory"
                    );
                }
            }
        }
        touching
    }

    #[test]
    fn the_sift_gives_the_scalar_separations_and_verdicts_on_every_level() {
        let h = heap(11);
        let table = table(&Interaction::hertz(0.5, 0.3));
        for level in levels() {
            let inputs = inputs(&h, &table, level);
            // an odd length, so that the last pairs take the scalar path
            let here = &h.pairs[..h.pairs.len().min(CHUNK) / 4 * 4 - 1];
            let (mut hits, mut seps, mut misses) = ([0; CHUNK], [DVec3::ZERO; CHUNK], [0; CHUNK]);
            let out = Sifted {
                hits: &mut hits,
                seps: &mut seps,
                misses: &mut misses,
            };
            let (n_hits, n_misses) = dispatch!(level, simd => sift(simd, &inputs, here, out));
            let expected: Vec<_> = here
                .iter()
                .map(|&[i, j]| separation(&inputs, i as usize, j as usize))
                .collect();
            let touching: Vec<usize> = (0..here.len()).filter(|&k| expected[k].1).collect();
            let apart: Vec<usize> = (0..here.len()).filter(|&k| !expected[k].1).collect();
            assert!(
                touching.len() > 50 && apart.len() > 20,
                "{touching:?} {apart:?}"
            );
            let as_usize = |v: &[u16]| v.iter().map(|&k| usize::from(k)).collect::<Vec<_>>();
            assert_eq!(as_usize(&hits[..n_hits]), touching, "{level:?}");
            assert_eq!(as_usize(&misses[..n_misses]), apart, "{level:?}");
            for (&k, d) in touching.iter().zip(&seps) {
                let bits = |v: DVec3| v.to_array().map(f64::to_bits);
                assert_eq!(bits(*d), bits(expected[k].0), "pair {k} at {level:?}");
            }
        }
    }

    #[test]
    fn lanes_give_the_scalar_bits_for_every_law_and_effect_set() {
        let hertz = Interaction::hertz(0.5, 0.3);
        let linear = Interaction::linear(2e6, 1.5e6, 0.5, 0.3);
        for level in levels() {
            let touching = check::<HertzLaw, With<true, false, true, false>>(&hertz, level);
            assert!(touching > 200, "only {touching} touching pairs");
            check::<HertzLaw, With<false, false, true, false>>(&hertz, level);
            check::<HertzLaw, With<true, false, false, false>>(&hertz, level);
            check::<HertzLaw, With<false, false, false, false>>(&hertz, level);
            check::<LinearLaw, With<true, false, true, false>>(&linear, level);
            check::<MixedLaw, With<true, false, true, false>>(&hertz, level);
        }
    }
}
