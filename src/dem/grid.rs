//! Broad phase: a uniform cell grid that lists every pair of spheres closer than
//! their contact distance plus a skin (the Verlet list).
//!
//! The grid is sized from where the bodies actually are, so a body that wandered
//! outside the domain on a non-periodic axis is still binned, never dropped.
//! Neighbour cells are found per axis (with wrap-around on periodic axes, each
//! distinct cell once), never by linear index offsets, so non-cubic and very
//! flat grids are handled exactly.

use glam::DVec3;
use rayon::prelude::*;

use super::buffers::reserve_tight;
use super::domain::Domain;
use super::error::DemError;

/// Bodies per parallel work item; fixed so the output never depends on thread count.
const CHUNK: usize = 512;

/// The minimum image as two compares per axis: half the period on periodic
/// axes, infinity elsewhere. Positions are wrapped at every neighbour rebuild
/// and move less than half a skin between rebuilds, so a separation is never
/// more than one period off; `round()` would be a library call per axis on
/// baseline x86-64.
#[derive(Debug, Clone, Copy)]
pub struct Periodicity {
    size: DVec3,
    half: DVec3,
}

impl Periodicity {
    /// Periodicity of a domain.
    pub fn of(domain: &Domain) -> Self {
        let size = domain.size();
        let mut half = DVec3::splat(f64::INFINITY);
        for axis in 0..3 {
            if domain.periodic[axis] {
                half[axis] = 0.5 * size[axis];
            }
        }
        Periodicity { size, half }
    }

    /// The period on each axis and half of it (infinity where the axis is
    /// not periodic), for code that folds separations itself.
    pub fn size_and_half(&self) -> (DVec3, DVec3) {
        (self.size, self.half)
    }

    /// Minimum-image separation (for separations within 1.5 periods).
    #[inline(always)]
    pub fn min_image(&self, d: DVec3) -> DVec3 {
        let fold = |d: f64, l: f64, h: f64| {
            if d > h {
                d - l
            } else if d < -h {
                d + l
            } else {
                d
            }
        };
        DVec3::new(
            fold(d.x, self.size.x, self.half.x),
            fold(d.y, self.size.y, self.half.y),
            fold(d.z, self.size.z, self.half.z),
        )
    }
}

/// Lists all pairs (i < j) with centre distance below R_i + R_j + skin, sorted by (i, j).
///
/// Positions must already be wrapped into the domain on periodic axes.
pub fn build_pairs(
    positions: &[DVec3],
    radii: &[f64],
    domain: &Domain,
    skin: f64,
) -> Result<Vec<[u32; 2]>, DemError> {
    let mut builder = PairBuilder::default();
    builder.build(positions, radii, domain, skin)?;
    Ok(builder.pairs().collect())
}

/// Builds Verlet pair lists into buffers kept from one rebuild to the next, so
/// a running world stops allocating (and its resident memory stops growing)
/// once the lists have reached their size. The list stays in its per-chunk
/// pieces: the contact store reads it from there, so no contiguous copy of
/// it is ever held besides the store's own.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PairBuilder {
    /// Pairs found per chunk of bodies; the first `chunks` are this build's.
    pieces: Vec<Vec<[u32; 2]>>,
    /// Chunks of the last build.
    chunks: usize,
    /// Neighbours of one body, per chunk.
    rows: Vec<Vec<u32>>,
}

impl PairBuilder {
    /// Heap bytes held (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.pieces.iter().map(|p| p.capacity() * 8).sum::<usize>()
            + self.rows.iter().map(|r| r.capacity() * 4).sum::<usize>()
    }

    /// Finds all pairs (i < j) with centre distance below R_i + R_j + skin,
    /// read afterwards from [`Self::pairs`]. Positions must already be
    /// wrapped into the domain on periodic axes.
    pub fn build(
        &mut self,
        positions: &[DVec3],
        radii: &[f64],
        domain: &Domain,
        skin: f64,
    ) -> Result<(), DemError> {
        self.chunks = 0;
        let n = positions.len();
        if n < 2 {
            return Ok(());
        }
        let r_max = radii.iter().copied().fold(0.0, f64::max);
        let range = 2.0 * r_max + skin;
        for axis in 0..3 {
            let length = domain.size()[axis];
            if domain.periodic[axis] && length < 2.0 * range {
                return Err(DemError::PeriodTooShort {
                    axis,
                    length,
                    range,
                });
            }
        }
        let grid = Grid::new(positions, domain, range);
        let (cell_start, cell_bodies) = grid.bin(positions);
        let period = Periodicity::of(domain);
        let chunks = n.div_ceil(CHUNK);
        self.pieces.resize_with(chunks, Vec::new);
        self.rows.resize_with(chunks, Vec::new);
        self.pieces[..chunks]
            .par_iter_mut()
            .zip(self.rows[..chunks].par_iter_mut())
            .enumerate()
            .for_each(|(c, (piece, row))| {
                piece.clear();
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    row.clear();
                    let pi = positions[i];
                    let ri = radii[i];
                    let around = grid.neighbour_cells(grid.cell_of(pi));
                    for &ix in around[0].as_slice() {
                        for &iy in around[1].as_slice() {
                            for &iz in around[2].as_slice() {
                                let k = grid.flat([ix, iy, iz]);
                                for &j in
                                    &cell_bodies[cell_start[k] as usize..cell_start[k + 1] as usize]
                                {
                                    if (j as usize) <= i {
                                        continue;
                                    }
                                    let d = period.min_image(positions[j as usize] - pi);
                                    let reach = ri + radii[j as usize] + skin;
                                    if d.length_squared() < reach * reach {
                                        row.push(j);
                                    }
                                }
                            }
                        }
                    }
                    row.sort_unstable();
                    reserve_tight(piece, piece.len() + row.len());
                    piece.extend(row.iter().map(|&j| [i as u32, j]));
                }
            });
        self.chunks = chunks;
        Ok(())
    }

    /// The pairs of the last build, sorted by (i, j).
    pub fn pairs(&self) -> impl Iterator<Item = [u32; 2]> + Clone + '_ {
        self.pieces[..self.chunks].iter().flatten().copied()
    }

    /// The pairs of the last build in their per-chunk pieces, each sorted
    /// by (i, j) and every piece's before the next's.
    pub fn pieces(&self) -> &[Vec<[u32; 2]>] {
        &self.pieces[..self.chunks]
    }

    /// Drops the pairs of the last build that `keep` rejects.
    pub fn retain(&mut self, keep: impl Fn(&[u32; 2]) -> bool) {
        for piece in &mut self.pieces[..self.chunks] {
            piece.retain(&keep);
        }
    }
}

/// Up to three distinct cell indices along one axis.
#[derive(Debug, Clone, Copy)]
struct AxisCells {
    idx: [usize; 3],
    len: usize,
}

impl AxisCells {
    fn as_slice(&self) -> &[usize] {
        &self.idx[..self.len]
    }
}

/// Cell geometry covering the periodic cell and every body on the other axes.
struct Grid {
    origin: DVec3,
    inv_cell: DVec3,
    dims: [usize; 3],
    periodic: [bool; 3],
}

impl Grid {
    fn new(positions: &[DVec3], domain: &Domain, range: f64) -> Self {
        let (lo, hi) = positions.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        // Never more cells than a few per body: a runaway body must not make the grid huge.
        let max_cells = (4 * positions.len()).max(64) as f64;
        let mut cell_min = range;
        loop {
            let mut origin = DVec3::ZERO;
            let mut cell = DVec3::ZERO;
            let mut dims = [1usize; 3];
            for axis in 0..3 {
                if domain.periodic[axis] {
                    let length = domain.size()[axis];
                    dims[axis] = ((length / cell_min).floor() as usize).max(1);
                    origin[axis] = domain.min[axis];
                    cell[axis] = length / dims[axis] as f64;
                } else {
                    let extent = hi[axis] - lo[axis];
                    dims[axis] = (extent / cell_min).floor() as usize + 1;
                    origin[axis] = lo[axis];
                    cell[axis] = cell_min;
                }
            }
            let total = dims.iter().map(|&d| d as f64).product::<f64>();
            if total <= max_cells {
                return Grid {
                    origin,
                    inv_cell: DVec3::ONE / cell,
                    dims,
                    periodic: domain.periodic,
                };
            }
            cell_min *= (total / max_cells).cbrt() * 1.01;
        }
    }

    fn cell_of(&self, p: DVec3) -> [usize; 3] {
        let rel = (p - self.origin) * self.inv_cell;
        let mut c = [0usize; 3];
        for axis in 0..3 {
            let k = rel[axis].floor();
            c[axis] = if k <= 0.0 {
                0
            } else {
                (k as usize).min(self.dims[axis] - 1)
            };
        }
        c
    }

    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    fn neighbour_cells(&self, c: [usize; 3]) -> [AxisCells; 3] {
        let mut out = [AxisCells {
            idx: [0; 3],
            len: 0,
        }; 3];
        for axis in 0..3 {
            let n = self.dims[axis];
            let cells = &mut out[axis];
            for offset in [-1i64, 0, 1] {
                let k = c[axis] as i64 + offset;
                let k = if self.periodic[axis] {
                    k.rem_euclid(n as i64)
                } else if k < 0 || k >= n as i64 {
                    continue;
                } else {
                    k
                } as usize;
                if !cells.as_slice().contains(&k) {
                    cells.idx[cells.len] = k;
                    cells.len += 1;
                }
            }
        }
        out
    }

    /// Counting sort of bodies into cells; within a cell bodies keep index order.
    fn bin(&self, positions: &[DVec3]) -> (Vec<u32>, Vec<u32>) {
        let n_cells = self.dims[0] * self.dims[1] * self.dims[2];
        let cells: Vec<usize> = positions
            .par_iter()
            .map(|p| self.flat(self.cell_of(*p)))
            .collect();
        let mut start = vec![0u32; n_cells + 1];
        for &k in &cells {
            start[k + 1] += 1;
        }
        for k in 0..n_cells {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut bodies = vec![0u32; positions.len()];
        for (i, &k) in cells.iter().enumerate() {
            bodies[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        (start, bodies)
    }
}
