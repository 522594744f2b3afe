//! Sphere–wall stage: planes and triangle meshes.
//!
//! Candidates (body, wall, nearby triangles) are listed when the Verlet list is
//! rebuilt. Each step a mesh candidate turns its touching triangles into
//! contacts so that one physical contact gives one force: closest points on
//! shared edges and vertices are merged, and an edge or vertex point is dropped
//! when a neighbouring triangle that contains it is closer elsewhere (the ghost
//! contacts of flat plates). A plate of many triangles therefore acts exactly
//! like a plane.

use arrayvec::ArrayVec;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::bond::{bond_step, BondStep};
use super::dispatch::KernelVisitor;
use super::law::{evaluate, BodyView, ContactForce, ContactGeom, Effects, NormalLaw};
use super::params::PairTable;
use crate::dem::mesh::{closest_point_on_triangle, Feature, TriMesh};
use crate::dem::wall::{Wall, WallShape};

/// Most simultaneous contacts one sphere keeps with one mesh.
pub const MAX_MESH_CONTACTS: usize = 4;

/// Most touching triangles examined per sphere and mesh in one step.
const MAX_TOUCHING_TRIANGLES: usize = 32;

/// A body near a wall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WallSlot {
    /// Body index.
    pub body: u32,
    /// Wall index.
    pub wall: u32,
    /// Candidate triangles `triangles[start..end]` (meshes only).
    pub start: u32,
    /// End of the candidate range.
    pub end: u32,
}

/// Contact histories of one slot, matched step to step by contact normal.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WallHistory {
    /// Number of live contacts.
    pub count: u8,
    /// Their normals (body towards wall).
    pub normal: [DVec3; MAX_MESH_CONTACTS],
    /// Their elastic tangential displacements ξ, m.
    pub shear: [DVec3; MAX_MESH_CONTACTS],
    /// Their rolling torques, N·m.
    pub rolling: [DVec3; MAX_MESH_CONTACTS],
    /// What each keeps for its dashpot's rate prediction (`law::rate_memory`), m/s.
    pub rate_memory: [f64; MAX_MESH_CONTACTS],
    /// Whether the body is bonded to the wall (at its closest point; the
    /// bond's shear displacement is `shear[0]`).
    pub bonded: bool,
}

impl WallHistory {
    /// Zeroes the contacts' tangential springs (friction switched off); a
    /// bond keeps its own shear.
    pub fn release_springs(&mut self) {
        let bond = usize::from(self.bonded);
        self.shear[bond..].fill(DVec3::ZERO);
    }
}

/// What one slot did this step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WallOutput {
    /// Force on the body, N.
    pub force: DVec3,
    /// Torque on the body, N·m.
    pub torque: DVec3,
    /// Moment on the wall about its current pivot, N·m.
    pub wall_moment: DVec3,
    /// Sum of normal stiffnesses, N/m.
    pub stiffness: f64,
    /// Deepest overlap, m.
    pub overlap: f64,
    /// Number of contacts.
    pub contacts: u8,
    /// Body centre to contact point, m: the mean over the slot's contacts
    /// weighted by force magnitude (exact for one contact), for stress sums.
    pub arm: DVec3,
}

/// Body–wall candidates with histories, sorted by (body, wall).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WallStore {
    /// Candidates.
    pub slots: Vec<WallSlot>,
    /// Candidate triangle indices of mesh slots.
    pub triangles: Vec<u32>,
    /// History per slot.
    pub history: Vec<WallHistory>,
    /// Output per slot.
    pub out: Vec<WallOutput>,
    /// Slots of body b: `body_start[b]..body_start[b + 1]`.
    body_start: Vec<u32>,
}

/// The wall slots of a run of bodies, cut to the run (as `store::PairSums`).
pub struct WallSums<'a> {
    /// The run's first body.
    base: usize,
    slots: &'a [WallSlot],
    out: &'a [WallOutput],
}

impl WallSums<'_> {
    /// Adds to each of the run's bodies that has wall slots the sum of their
    /// forces and torques, in slot order, into `force` and `torque` (indexed
    /// from the run's first body), which hold its pair sums: the same
    /// additions, in the same order, as adding the wall sum body by body.
    ///
    /// Why it walks the slots rather than the bodies: few bodies lie near a
    /// wall, so the slots are far fewer than the bodies, whose ranges, most
    /// of them empty, would cost a look each.
    #[inline]
    pub fn add_to(&self, force: &mut [DVec3], torque: &mut [DVec3]) {
        let mut outs = self.out;
        for run in self.slots.chunk_by(|a, b| a.body == b.body) {
            let (this, rest) = outs.split_at(run.len());
            outs = rest;
            let (f, t) = this.iter().fold((DVec3::ZERO, DVec3::ZERO), |(f, t), o| {
                (f + o.force, t + o.torque)
            });
            let k = run[0].body as usize - self.base;
            force[k] += f;
            torque[k] += t;
        }
    }
}

impl WallStore {
    /// Lists candidates within `skin` of each wall and carries histories over.
    pub fn rebuild(&mut self, position: &[DVec3], radius: &[f64], walls: &[Wall], skin: f64) {
        const CHUNK: usize = 512;
        let n = position.len();
        let bounds: Vec<Option<(DVec3, DVec3)>> = walls
            .iter()
            .map(|w| match &w.shape {
                WallShape::Mesh(m) => Some(m.world_bounds()),
                WallShape::Plane { .. } => None,
            })
            .collect();
        let boxes: Vec<Vec<TriangleBox>> = walls
            .iter()
            .map(|w| match &w.shape {
                WallShape::Mesh(m) if !w.is_withdrawn() => triangle_boxes(m),
                _ => Vec::new(),
            })
            .collect();
        let pieces: Vec<(Vec<WallSlot>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut slots = Vec::new();
                let mut tris = Vec::new();
                for b in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    let (x, reach) = (position[b], radius[b] + skin);
                    for (w, wall) in walls.iter().enumerate() {
                        if wall.is_withdrawn() {
                            continue;
                        }
                        match &wall.shape {
                            WallShape::Plane { .. } => {
                                let (p, nrm) = wall.plane().expect("plane");
                                if (x - p).dot(nrm) < reach {
                                    slots.push(WallSlot {
                                        body: b as u32,
                                        wall: w as u32,
                                        start: 0,
                                        end: 0,
                                    });
                                }
                            }
                            WallShape::Mesh(mesh) => {
                                let (lo, hi) = bounds[w].expect("mesh bounds");
                                if (x.clamp(lo, hi) - x).length_squared() >= reach * reach {
                                    continue;
                                }
                                let start = tris.len() as u32;
                                near_triangles(mesh, &boxes[w], x, reach, &mut tris);
                                if tris.len() as u32 > start {
                                    slots.push(WallSlot {
                                        body: b as u32,
                                        wall: w as u32,
                                        start,
                                        end: tris.len() as u32,
                                    });
                                }
                            }
                        }
                    }
                }
                (slots, tris)
            })
            .collect();
        let mut slots = Vec::new();
        let mut triangles = Vec::new();
        for (mut s, t) in pieces {
            let offset = triangles.len() as u32;
            for slot in &mut s {
                if slot.end > slot.start {
                    slot.start += offset;
                    slot.end += offset;
                }
            }
            slots.extend(s);
            triangles.extend(t);
        }
        self.keep_bonded(&mut slots, &mut triangles, position, (walls, &boxes), skin);
        let mut history = vec![WallHistory::default(); slots.len()];
        let mut k = 0;
        for (h, s) in history.iter_mut().zip(&slots) {
            let key = (s.body, s.wall);
            while k < self.slots.len() && (self.slots[k].body, self.slots[k].wall) < key {
                k += 1;
            }
            if k < self.slots.len() && (self.slots[k].body, self.slots[k].wall) == key {
                *h = self.history[k];
            }
        }
        self.body_start = vec![0; n + 1];
        for s in &slots {
            self.body_start[s.body as usize + 1] += 1;
        }
        for b in 0..n {
            self.body_start[b + 1] += self.body_start[b];
        }
        self.out = vec![WallOutput::default(); slots.len()];
        self.slots = slots;
        self.triangles = triangles;
        self.history = history;
    }

    /// Adds the bonded slots of the old list that the new one lacks (a
    /// bond stretched beyond the skin), so a bond is never lost to a
    /// rebuild (only to its wall's withdrawal); a mesh slot's candidates
    /// are then the triangles within the skin of the closest one.
    fn keep_bonded(
        &self,
        slots: &mut Vec<WallSlot>,
        triangles: &mut Vec<u32>,
        position: &[DVec3],
        (walls, boxes): (&[Wall], &[Vec<TriangleBox>]),
        skin: f64,
    ) {
        let listed = |key: (u32, u32)| {
            slots
                .binary_search_by(|s| (s.body, s.wall).cmp(&key))
                .is_ok()
        };
        let lost: Vec<WallSlot> = self
            .slots
            .iter()
            .zip(&self.history)
            .filter(|(s, h)| {
                h.bonded && !listed((s.body, s.wall)) && !walls[s.wall as usize].is_withdrawn()
            })
            .map(|(s, _)| *s)
            .collect();
        if lost.is_empty() {
            return;
        }
        for old in lost {
            let x = position[old.body as usize];
            let (start, end) = match &walls[old.wall as usize].shape {
                WallShape::Plane { .. } => (0, 0),
                WallShape::Mesh(mesh) => {
                    let start = triangles.len() as u32;
                    let boxes = &boxes[old.wall as usize];
                    near_triangles(mesh, boxes, x, mesh.distance(x) + skin, triangles);
                    (start, triangles.len() as u32)
                }
            };
            slots.push(WallSlot { start, end, ..old });
        }
        slots.sort_by_key(|s| (s.body, s.wall));
    }

    /// Bonds every listed body to a wall where their interaction has a bond
    /// and the gap between the body and the wall's closest point is below
    /// its creation gap (the list holds every body within the skin).
    pub fn create_bonds(
        &mut self,
        position: &[DVec3],
        radius: &[f64],
        material: &[u16],
        walls: &[Wall],
        table: &PairTable,
    ) {
        for (slot, h) in self.slots.iter().zip(&mut self.history) {
            let (b, wall) = (slot.body as usize, &walls[slot.wall as usize]);
            let params = table.get(material[b] as usize, wall.material as usize);
            let Some(bond) = params.and_then(|p| p.bond) else {
                continue;
            };
            let candidates = &self.triangles[slot.start as usize..slot.end as usize];
            let touch = closest_touch(PosedWall::of(wall), candidates, position[b]);
            if touch.lever - radius[b] < bond.creation_gap {
                *h = WallHistory {
                    count: 1,
                    normal: [touch.normal; MAX_MESH_CONTACTS],
                    bonded: true,
                    ..WallHistory::default()
                };
            }
        }
    }

    /// The wall sums of the `n` bodies from `base`.
    #[inline]
    pub fn sums(&self, base: usize, n: usize) -> WallSums<'_> {
        let slots = self.body_start[base] as usize..self.body_start[base + n] as usize;
        WallSums {
            base,
            slots: &self.slots[slots.clone()],
            out: &self.out[slots],
        }
    }

    /// Heap bytes held (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.slots.capacity() * std::mem::size_of::<WallSlot>()
            + self.triangles.capacity() * 4
            + self.history.capacity() * std::mem::size_of::<WallHistory>()
            + self.out.capacity() * std::mem::size_of::<WallOutput>()
            + self.body_start.capacity() * 4
    }
}

/// A triangle's bounding box: its lowest and highest corner.
type TriangleBox = (DVec3, DVec3);

/// Each triangle's bounding box at the mesh's current pose, for
/// [`near_triangles`].
fn triangle_boxes(mesh: &TriMesh) -> Vec<TriangleBox> {
    (0..mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            (a.min(b).min(c), a.max(b).max(c))
        })
        .collect()
}

/// Appends the triangles of `mesh` closer than `reach` to `x`, `boxes`
/// their [`triangle_boxes`]. A triangle is no nearer than its box, so a box
/// out of reach spares the closest-point search, which would otherwise run
/// for every triangle and every body inside the mesh's bounds: all of a
/// container's triangles for all the bodies it holds.
fn near_triangles(mesh: &TriMesh, boxes: &[TriangleBox], x: DVec3, reach: f64, out: &mut Vec<u32>) {
    for (t, &(lo, hi)) in boxes.iter().enumerate() {
        if (x.clamp(lo, hi) - x).length_squared() >= reach * reach {
            continue;
        }
        let [a, b, c] = mesh.corners(t);
        let (q, _) = closest_point_on_triangle(x, a, b, c);
        if (q - x).length_squared() < reach * reach {
            out.push(t as u32);
        }
    }
}

/// A touching point between a sphere and a wall, before the law.
#[derive(Debug, Clone, Copy)]
struct ContactPoint {
    point: DVec3,
    normal: DVec3,
    lever: f64,
    triangle: u32,
    face: bool,
}

/// The contacts of sphere (x, r) with the candidate triangles of a mesh, one per
/// physical contact, deepest first.
fn mesh_touches(
    mesh: &TriMesh,
    candidates: &[u32],
    x: DVec3,
    r: f64,
) -> ArrayVec<ContactPoint, MAX_MESH_CONTACTS> {
    // Fixed storage, neither allocated nor filled in advance (a zeroed array
    // of them was a 2 KiB memset per mesh slot per step). More touching
    // triangles than this (a fan around one vertex) share few distinct
    // points anyway.
    let mut found = ArrayVec::<ContactPoint, MAX_TOUCHING_TRIANGLES>::new();
    for &t in candidates {
        if found.is_full() {
            break;
        }
        let [a, b, c] = mesh.corners(t as usize);
        let (q, feature) = closest_point_on_triangle(x, a, b, c);
        let d = q - x;
        let dist2 = d.length_squared();
        if dist2 >= r * r {
            continue;
        }
        let dist = dist2.sqrt();
        let normal = if dist > 0.0 {
            d / dist
        } else {
            let n = (b - a).cross(c - a).normalize();
            -n
        };
        found.push(ContactPoint {
            point: q,
            normal,
            lever: dist,
            triangle: t,
            face: feature == Feature::Face,
        });
    }
    // Faces first, then deeper first; ties by triangle index keep it deterministic.
    found.sort_unstable_by(|p, q| {
        q.face
            .cmp(&p.face)
            .then(p.lever.total_cmp(&q.lever))
            .then(p.triangle.cmp(&q.triangle))
    });
    let tol = 1e-9 * r.max(1e-300);
    let mut kept = ArrayVec::new();
    for &t in &found {
        if kept.is_full() {
            break;
        }
        let same_point = kept
            .iter()
            .any(|k: &ContactPoint| k.point.distance_squared(t.point) <= tol * tol);
        // An edge or vertex point is a ghost when another touching triangle
        // contains it but has a closer point of its own: the sphere then faces
        // that triangle's interior, not the feature. Every triangle containing
        // the point is within reach of the sphere, so it is among `found`.
        let ghost = !t.face
            && found.iter().any(|o| {
                o.triangle != t.triangle && o.point.distance_squared(t.point) > tol * tol && {
                    let [a, b, c] = mesh.corners(o.triangle as usize);
                    closest_point_on_triangle(t.point, a, b, c)
                        .0
                        .distance_squared(t.point)
                        <= tol * tol
                }
            });
        if !same_point && !ghost {
            kept.push(t);
        }
    }
    kept
}

/// A wall with its plane's world point and normal worked out once per step
/// instead of once per slot (a plane's pose is one quaternion rotation of
/// its point and normal; the floor of a packing has hundreds of slots).
#[derive(Clone, Copy)]
struct PosedWall<'w> {
    wall: &'w Wall,
    /// [`Wall::plane`], for a plane wall.
    plane: Option<(DVec3, DVec3)>,
}

impl<'w> PosedWall<'w> {
    fn of(wall: &'w Wall) -> Self {
        PosedWall {
            wall,
            plane: wall.plane(),
        }
    }
}

/// The point of the wall closest to the centre `x` of a body (a plane's
/// foot, or the closest point of the candidate triangles of a mesh), as a
/// touch whether or not the body reaches it.
fn closest_touch(placed: PosedWall, candidates: &[u32], x: DVec3) -> ContactPoint {
    match &placed.wall.shape {
        WallShape::Plane { .. } => {
            let (p, n) = placed.plane.expect("plane");
            let h = (x - p).dot(n);
            ContactPoint {
                point: x - n * h,
                normal: -n,
                lever: h,
                triangle: 0,
                face: true,
            }
        }
        WallShape::Mesh(mesh) => {
            let (dist2, point, triangle) = candidates
                .iter()
                .map(|&t| {
                    let [a, b, c] = mesh.corners(t as usize);
                    let q = closest_point_on_triangle(x, a, b, c).0;
                    (q.distance_squared(x), q, t)
                })
                .min_by(|p, q| p.0.total_cmp(&q.0).then(p.2.cmp(&q.2)))
                .expect("a mesh slot lists at least one triangle");
            let lever = dist2.sqrt();
            let normal = if lever > 0.0 {
                (point - x) / lever
            } else {
                let [a, b, c] = mesh.corners(triangle as usize);
                -(b - a).cross(c - a).normalize()
            };
            ContactPoint {
                point,
                normal,
                lever,
                triangle,
                face: true,
            }
        }
    }
}

/// Read-only inputs of the wall stage.
pub struct WallInputs<'a> {
    /// The bodies.
    pub bodies: BodyView<'a>,
    /// Walls at their new pose.
    pub walls: &'a [Wall],
    /// Pair parameters.
    pub table: &'a PairTable,
    /// Time step, s.
    pub dt: f64,
}

/// The wall stage as a kernel visitor.
pub struct WallPass<'a, 'b> {
    /// Inputs.
    pub inputs: &'b WallInputs<'a>,
    /// Candidates.
    pub slots: &'b [WallSlot],
    /// Candidate triangles.
    pub triangles: &'b [u32],
    /// Previous histories.
    pub history_old: &'b [WallHistory],
    /// New histories.
    pub history_new: &'b mut [WallHistory],
    /// Outputs.
    pub out: &'b mut [WallOutput],
}

impl KernelVisitor for WallPass<'_, '_> {
    type Output = ();

    fn visit<L: NormalLaw, E: Effects>(self) {
        let inp = self.inputs;
        let (slots, triangles, old) = (self.slots, self.triangles, self.history_old);
        let placed: Vec<PosedWall> = inp.walls.iter().map(PosedWall::of).collect();
        self.out
            .par_iter_mut()
            .zip(self.history_new.par_iter_mut())
            .enumerate()
            // a slot costs about 0.1 µs: the few hundred of a packing's floor
            // still make a share for each thread
            .with_min_len(64)
            .for_each(|(s, (out, hist))| {
                let slot = slots[s];
                let at = placed[slot.wall as usize];
                let (b, wall) = (slot.body as usize, at.wall);
                let bodies = &inp.bodies;
                let (x, r) = (bodies.position[b], bodies.radius[b]);
                let candidates = &triangles[slot.start as usize..slot.end as usize];
                let params = inp.table.params(bodies.material[b], wall.material);
                let prev = &old[s];
                // written in place: a history is a few hundred bytes
                *hist = WallHistory::default();
                let next = hist;
                let mut o = WallOutput::default();
                let mut weight = 0.0;
                let (v, w) = (bodies.velocity[b], bodies.angular_velocity[b]);
                let pivot = wall.pivot + wall.pose.offset;
                let geometry = |t: &ContactPoint| ContactGeom {
                    normal: t.normal,
                    overlap: r - t.lever,
                    rel_vel: wall.velocity_at(t.point) - (v + w.cross(t.normal * t.lever)),
                    rel_omega: w - wall.angular_velocity,
                    r_star: r,
                    m_star: 1.0 / (bodies.inv_mass[b] + wall.compliance_at(t.point, t.normal)),
                };
                let mut add = |o: &mut WallOutput, t: &ContactPoint, f: &ContactForce| {
                    o.force += f.force;
                    o.torque += (t.normal * t.lever).cross(f.force) + f.rolling;
                    o.wall_moment += (t.point - pivot).cross(-f.force) - f.rolling;
                    o.stiffness += f.normal_stiffness;
                    o.overlap = o.overlap.max(r - t.lever);
                    o.contacts += 1;
                    let magnitude = f.force.length();
                    o.arm += t.normal * t.lever * magnitude;
                    weight += magnitude;
                };
                if let Some(strength) = params.bond.as_ref().filter(|_| E::BONDS && prev.bonded) {
                    let t = closest_touch(at, candidates, x);
                    let mut shear = prev.shear[0];
                    if let BondStep::Intact(f) =
                        bond_step::<E>(params, strength, &geometry(&t), &mut shear, inp.dt)
                    {
                        // while it holds, the bond is the body's one interaction with the wall
                        next.count = 1;
                        next.normal[0] = t.normal;
                        next.shear[0] = shear;
                        next.rate_memory[0] = f.rate_memory;
                        next.bonded = true;
                        add(&mut o, &t, &f);
                        o.arm = t.normal * t.lever;
                        *out = o;
                        return;
                    }
                    // broken for good: its shear passes to the contact that takes over
                }
                let touches = match &wall.shape {
                    WallShape::Plane { .. } => {
                        let t = closest_touch(at, candidates, x);
                        (t.lever < r).then_some(t).into_iter().collect()
                    }
                    WallShape::Mesh(mesh) => mesh_touches(mesh, candidates, x, r),
                };
                let mut used = [false; MAX_MESH_CONTACTS];
                for t in &touches {
                    let mut shear = DVec3::ZERO;
                    let mut rolling = DVec3::ZERO;
                    let mut memory = None;
                    if E::FRICTION || E::ROLLING || E::DAMPING {
                        let matched = (0..prev.count as usize)
                            .filter(|&k| !used[k])
                            .max_by(|&a, &c| {
                                t.normal
                                    .dot(prev.normal[a])
                                    .total_cmp(&t.normal.dot(prev.normal[c]))
                            })
                            .filter(|&k| t.normal.dot(prev.normal[k]) > 0.9);
                        if let Some(k) = matched {
                            used[k] = true;
                            shear = prev.shear[k];
                            rolling = prev.rolling[k];
                            memory = E::DAMPING.then(|| prev.rate_memory[k]);
                        }
                    }
                    let f = evaluate::<L, E>(
                        params,
                        &geometry(t),
                        &mut shear,
                        &mut rolling,
                        memory,
                        inp.dt,
                    );
                    let c = next.count as usize;
                    next.normal[c] = t.normal;
                    next.shear[c] = shear;
                    next.rolling[c] = rolling;
                    next.rate_memory[c] = f.rate_memory;
                    next.count += 1;
                    add(&mut o, t, &f);
                }
                if weight > 0.0 {
                    o.arm /= weight;
                }
                *out = o;
            });
    }
}
