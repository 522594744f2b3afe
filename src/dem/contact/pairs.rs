//! Sphere–sphere stage: evaluates every Verlet pair in parallel into its own slot.

use glam::DVec3;
use rayon::prelude::*;

use super::law::{evaluate, ContactGeom, Effects, KernelVisitor, NormalLaw};
use super::store::PairOutput;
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
    /// Masses, kg.
    pub mass: &'a [f64],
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
    /// Previous tangential displacements (empty without friction).
    pub shear_old: &'a [DVec3],
    /// Previous rolling torques (empty without rolling).
    pub rolling_old: &'a [DVec3],
    /// New tangential displacements.
    pub shear_new: &'a mut [DVec3],
    /// New rolling torques.
    pub rolling_new: &'a mut [DVec3],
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

impl KernelVisitor for PairStage<'_, '_> {
    type Output = ();

    fn visit<L: NormalLaw, E: Effects>(self) {
        let inp = self.inputs;
        let h = self.history;
        let pairs = h.pairs;
        let shear_old = h.shear_old;
        let rolling_old = h.rolling_old;
        let n = pairs.len();
        // Unused histories are empty; give the kernel a dummy slot instead of a branch.
        let mut shear_chunks: Vec<&mut [DVec3]> = if E::FRICTION {
            h.shear_new.chunks_mut(CHUNK).collect()
        } else {
            Vec::new()
        };
        let mut rolling_chunks: Vec<&mut [DVec3]> = if E::ROLLING {
            h.rolling_new.chunks_mut(CHUNK).collect()
        } else {
            Vec::new()
        };
        shear_chunks.resize_with(n.div_ceil(CHUNK), || &mut []);
        rolling_chunks.resize_with(n.div_ceil(CHUNK), || &mut []);
        h.out
            .par_chunks_mut(CHUNK)
            .zip(shear_chunks.into_par_iter())
            .zip(rolling_chunks.into_par_iter())
            .enumerate()
            .for_each(|(c, ((out, shear_new), rolling_new))| {
                let base = c * CHUNK;
                for (k, o) in out.iter_mut().enumerate() {
                    let p = base + k;
                    let [i, j] = pairs[p];
                    let (i, j) = (i as usize, j as usize);
                    let d = inp.period.min_image(inp.position[j] - inp.position[i]);
                    let (ri, rj) = (inp.radius[i], inp.radius[j]);
                    let reach = ri + rj;
                    let dist2 = d.length_squared();
                    if dist2 >= reach * reach {
                        *o = PairOutput::default();
                        if E::FRICTION {
                            shear_new[k] = DVec3::ZERO;
                        }
                        if E::ROLLING {
                            rolling_new[k] = DVec3::ZERO;
                        }
                        continue;
                    }
                    let dist = dist2.sqrt();
                    let normal = d / dist;
                    let lever_i = dist * ri / reach;
                    let lever_j = dist - lever_i;
                    let (wi, wj) = (inp.angular_velocity[i], inp.angular_velocity[j]);
                    let v_i = inp.velocity[i] + wi.cross(normal * lever_i);
                    let v_j = inp.velocity[j] - wj.cross(normal * lever_j);
                    let (mi, mj) = (inp.mass[i], inp.mass[j]);
                    let geom = ContactGeom {
                        normal,
                        overlap: reach - dist,
                        rel_vel: v_j - v_i,
                        rel_omega: wi - wj,
                        r_star: ri * rj / reach,
                        m_star: mi * mj / (mi + mj),
                    };
                    let params = inp.table
                        [inp.material[i] as usize * inp.n_materials + inp.material[j] as usize]
                        .as_ref()
                        .expect("pair table checked at build");
                    let mut shear = if E::FRICTION { shear_old[p] } else { DVec3::ZERO };
                    let mut rolling = if E::ROLLING { rolling_old[p] } else { DVec3::ZERO };
                    let r = evaluate::<L, E>(params, &geom, &mut shear, &mut rolling, inp.dt);
                    if E::FRICTION {
                        shear_new[k] = shear;
                    }
                    if E::ROLLING {
                        rolling_new[k] = rolling;
                    }
                    let arm = normal.cross(r.force);
                    *o = PairOutput {
                        force: r.force,
                        torque_first: arm * lever_i + r.rolling,
                        torque_second: arm * lever_j - r.rolling,
                        overlap: geom.overlap,
                    };
                }
            });
    }
}
