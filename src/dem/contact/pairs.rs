//! Sphere–sphere stage: evaluates every Verlet pair in parallel into its own slot.

use glam::DVec3;
use rayon::prelude::*;

use super::bond::{bond_step, BondStep};
use super::law::{evaluate, ContactGeom, Effects, KernelVisitor, NormalLaw};
use super::store::{PairOutput, PairState};
use crate::dem::grid::Periodicity;
use crate::dem::material::PairParams;

/// Pairs per parallel work item (fixed: results never depend on thread count).
const CHUNK: usize = 1024;

/// Read-only inputs of the pair stage.
pub struct PairInputs<'a> {
    /// Body centres, m.
    pub position: &'a [DVec3],
    /// Body velocities (half step), m/s.
    pub velocity: &'a [DVec3],
    /// Body angular velocities (half step), rad/s.
    pub angular_velocity: &'a [DVec3],
    /// Radii, m.
    pub radius: &'a [f64],
    /// 1 / mass, 1/kg.
    pub inv_mass: &'a [f64],
    /// Material indices.
    pub material: &'a [u16],
    /// Pair parameters, `n_materials²`, row-major.
    pub table: &'a [Option<PairParams>],
    /// Number of materials.
    pub n_materials: usize,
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
    /// Output per pair.
    pub out: &'a mut [PairOutput],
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
        h.out
            .par_chunks_mut(CHUNK)
            .zip(h.new.touching.par_chunks_mut(CHUNK))
            .zip(shear_chunks.into_par_iter())
            .zip(rolling_chunks.into_par_iter())
            .zip(bond_chunks.into_par_iter())
            .enumerate()
            .for_each(
                |(c, ((((out, touching), shear_new), rolling_new), bonded_new))| {
                    let base = c * CHUNK;
                    for (k, o) in out.iter_mut().enumerate() {
                        let p = base + k;
                        let [i, j] = pairs[p];
                        let (i, j) = (i as usize, j as usize);
                        let d = inp.period.min_image(inp.position[j] - inp.position[i]);
                        let (ri, rj) = (inp.radius[i], inp.radius[j]);
                        let reach = ri + rj;
                        let dist2 = d.length_squared();
                        let bonded = E::BONDS && old.bonded[p];
                        if E::BONDS {
                            bonded_new[k] = bonded;
                        }
                        if dist2 >= reach * reach && !bonded {
                            touching[k] = false;
                            continue;
                        }
                        let dist = dist2.sqrt();
                        let normal = d * (1.0 / dist);
                        let inv_reach = 1.0 / reach;
                        let lever_i = dist * ri * inv_reach;
                        let lever_j = dist - lever_i;
                        let (wi, wj) = (inp.angular_velocity[i], inp.angular_velocity[j]);
                        let v_i = inp.velocity[i] + wi.cross(normal * lever_i);
                        let v_j = inp.velocity[j] - wj.cross(normal * lever_j);
                        let geom = ContactGeom {
                            normal,
                            overlap: reach - dist,
                            rel_vel: v_j - v_i,
                            rel_omega: wi - wj,
                            r_star: ri * rj * inv_reach,
                            m_star: 1.0 / (inp.inv_mass[i] + inp.inv_mass[j]),
                        };
                        let params = inp.table
                            [inp.material[i] as usize * inp.n_materials + inp.material[j] as usize]
                            .as_ref()
                            .expect("pair table checked at build");
                        let was = old.touching[p];
                        let mut shear = if keeps_shear && was {
                            old.shear[p]
                        } else {
                            DVec3::ZERO
                        };
                        let mut rolling = if E::ROLLING && was {
                            old.rolling[p]
                        } else {
                            DVec3::ZERO
                        };
                        let held = match params.bond.as_ref().filter(|_| bonded) {
                            Some(strength) => {
                                match bond_step::<E>(params, strength, &geom, &mut shear, inp.dt) {
                                    BondStep::Intact(f) => Some(f),
                                    BondStep::Broken => {
                                        bonded_new[k] = false;
                                        None
                                    }
                                }
                            }
                            None => None,
                        };
                        let r = match held {
                            Some(f) => f,
                            None if geom.overlap > 0.0 => {
                                evaluate::<L, E>(params, &geom, &mut shear, &mut rolling, inp.dt)
                            }
                            None => {
                                // a bond that broke while stretched leaves no contact
                                touching[k] = false;
                                continue;
                            }
                        };
                        touching[k] = true;
                        if keeps_shear {
                            shear_new[k] = shear;
                        }
                        if E::ROLLING {
                            rolling_new[k] = rolling;
                        }
                        *o = PairOutput {
                            force: r.force,
                            arm: normal.cross(r.force) * (dist * inv_reach),
                        };
                    }
                },
            );
    }
}
