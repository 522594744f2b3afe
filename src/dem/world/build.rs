//! [`WorldBuilder`]: what a world is made of, checked and built, and how
//! bodies are appended (at build, and by [`World::extend`]).

use glam::{DQuat, DVec3};

use super::config::{choose_time_step, WorldConfig};
use super::timestep::critical_time_step;
use super::{Scratch, World};
use crate::dem::clump::rigid::{ClumpSpec, Clumps, FREE};
use crate::dem::clump::surface::ClumpSurfaces;
use crate::dem::contact::active::ActiveEffects;
use crate::dem::contact::dispatch::LawSet;
use crate::dem::contact::near::PairLists;
use crate::dem::contact::params::{PairParams, PairTable};
use crate::dem::contact::walls::WallStore;
use crate::dem::error::DemError;
use crate::dem::material::{Interaction, Material};
use crate::dem::spheres::{SphereSpec, Spheres};
use crate::dem::timers::StepTimers;
use crate::dem::wall::Wall;

/// Collects materials, interactions, bodies and walls, then checks and builds a [`World`].
#[derive(Debug, Clone, Default)]
pub struct WorldBuilder {
    config: WorldConfig,
    materials: Vec<Material>,
    interactions: Vec<(usize, usize, Interaction)>,
    spheres: Vec<SphereSpec>,
    clumps: Vec<ClumpSpec>,
    walls: Vec<Wall>,
}

impl WorldBuilder {
    /// Starts a world with these settings.
    pub fn new(config: WorldConfig) -> Self {
        WorldBuilder {
            config,
            ..Default::default()
        }
    }

    /// Adds a material, returning its index.
    pub fn material(&mut self, m: Material) -> usize {
        self.materials.push(m);
        self.materials.len() - 1
    }

    /// Sets the interaction between materials `a` and `b` (symmetric).
    pub fn interaction(&mut self, a: usize, b: usize, law: Interaction) -> &mut Self {
        self.interactions.push((a, b, law));
        self
    }

    /// Adds a sphere, returning its body index.
    pub fn sphere(&mut self, spec: SphereSpec) -> usize {
        self.spheres.push(spec);
        self.spheres.len() - 1
    }

    /// Adds a rigid clump, returning its clump index. Its member spheres follow
    /// all free spheres in the world's sphere order.
    pub fn clump(&mut self, spec: ClumpSpec) -> usize {
        self.clumps.push(spec);
        self.clumps.len() - 1
    }

    /// Adds a wall, returning its index.
    pub fn wall(&mut self, wall: Wall) -> usize {
        self.walls.push(wall);
        self.walls.len() - 1
    }

    /// Validates everything and builds the world (initial forces included).
    pub fn build(self) -> Result<World, DemError> {
        let n_mat = self.materials.len();
        for m in &self.materials {
            m.validate()?;
        }
        let mut table = PairTable::new(n_mat);
        for (a, b, law) in &self.interactions {
            if *a >= n_mat || *b >= n_mat {
                return Err(bad_material("interaction material", (*a).max(*b), n_mat));
            }
            let between = format!(
                "'{}'–'{}'",
                self.materials[*a].name, self.materials[*b].name
            );
            law.validate(&between)?;
            table.set(
                *a,
                *b,
                PairParams::new(&self.materials[*a], &self.materials[*b], law),
            );
        }
        let mut bodies = Spheres::default();
        let mut clumps = Clumps::default();
        let mut surfaces = ClumpSurfaces::default();
        append_bodies(
            (&self.spheres, &self.clumps),
            &self.materials,
            &mut bodies,
            (&mut clumps, &mut surfaces),
        )?;
        check_walls(&self.walls, 0, &self.materials)?;
        check_interactions(&bodies, &self.walls, &self.materials, &table)?;
        let cfg = self.config;
        cfg.validate()?;
        if cfg.effects.bonds {
            if let Some(gap) = table
                .used()
                .filter_map(|p| p.bond)
                .map(|b| b.creation_gap)
                .find(|&g| g > cfg.skin)
            {
                return Err(DemError::InvalidParameter {
                    what: "bond creation_gap".into(),
                    key: "creation_gap",
                    value: gap,
                    allowed: format!("<= the neighbour skin ({} m)", cfg.skin),
                });
            }
        }
        let critical = critical_time_step(&bodies, &clumps, &self.materials, &table, &self.walls);
        let dt = choose_time_step(&cfg, &critical)?;
        let laws = LawSet::of(&table);
        let mut world = World {
            active: ActiveEffects::resolve(&cfg.effects, &table),
            config: cfg,
            materials: self.materials,
            table,
            laws,
            spheres: bodies,
            clumps,
            surfaces,
            walls: self.walls,
            dt,
            critical,
            time: 0.0,
            steps: 0,
            neighbours: PairLists::default(),
            wall_store: WallStore::default(),
            position_at_build: Vec::new(),
            needs_rebuild: true,
            members_behind: false,
            scratch: Scratch::default(),
            timers: StepTimers::default(),
        };
        for w in &mut world.walls {
            w.update_geometry();
        }
        world.initial_forces()?;
        Ok(world)
    }
}

/// Engine error for a material index out of range.
fn bad_material(what: &str, i: usize, n_mat: usize) -> DemError {
    DemError::InvalidParameter {
        what: what.into(),
        key: "material",
        value: i as f64,
        allowed: format!("a material index below {n_mat}"),
    }
}

/// Checks and appends free spheres, then clumps (and their surfaces), after
/// the bodies already in `spheres` and `clumps`: a world grows only at its
/// end, so every index (contacts, histories, outputs) of what was there
/// stays valid.
pub(super) fn append_bodies(
    specs: (&[SphereSpec], &[ClumpSpec]),
    materials: &[Material],
    spheres: &mut Spheres,
    (clumps, surfaces): (&mut Clumps, &mut ClumpSurfaces),
) -> Result<(), DemError> {
    let (free, clump_specs) = specs;
    append_spheres(free, materials, spheres)?;
    if clump_specs.is_empty() && clumps.is_empty() {
        return Ok(());
    }
    // with clumps in the world, every sphere says whether it belongs to one
    clumps.owner.resize(spheres.len(), FREE);
    clumps.offset.resize(spheres.len(), DVec3::ZERO);
    let first_clump = clumps.len();
    let mut surfaces_seen = Vec::new();
    for (n, spec) in clump_specs.iter().enumerate() {
        let k = first_clump + n;
        let orientation = check_clump(k, spec, materials.len())?;
        append_members(k, spec, orientation, materials, spheres, clumps)?;
        let c = &mut *clumps;
        c.motion.position.push(spec.position);
        c.motion.velocity.push(spec.velocity);
        c.motion.orientation.push(orientation);
        c.motion
            .momentum
            .push(spec.inertia * (orientation.inverse() * spec.angular_velocity));
        c.motion.force.push(DVec3::ZERO);
        c.motion.torque.push(DVec3::ZERO);
        c.mass.push(spec.mass);
        c.inertia.push(spec.inertia);
        surfaces.push(spec.surface.as_ref(), &mut surfaces_seen);
    }
    Ok(())
}

/// Checks and appends free spheres.
fn append_spheres(
    free: &[SphereSpec],
    materials: &[Material],
    spheres: &mut Spheres,
) -> Result<(), DemError> {
    let n_mat = materials.len();
    let first = spheres.len();
    for (n, s) in free.iter().enumerate() {
        let i = first + n;
        if s.material >= n_mat {
            return Err(bad_material(
                &format!("body {i} material"),
                s.material,
                n_mat,
            ));
        }
        if !(s.radius > 0.0 && s.radius.is_finite()) {
            return Err(DemError::InvalidParameter {
                what: format!("body {i} radius"),
                key: "radius",
                value: s.radius,
                allowed: "> 0 m".into(),
            });
        }
        if !(s.position.is_finite() && s.velocity.is_finite() && s.angular_velocity.is_finite()) {
            return Err(DemError::InvalidParameter {
                what: format!("body {i} position/velocity"),
                key: "position",
                value: f64::NAN,
                allowed: "finite values".into(),
            });
        }
        spheres.push_sphere(s, materials[s.material].density);
    }
    Ok(())
}

/// The error for clump `k`'s `key`.
fn bad_clump(k: usize, key: &'static str, value: f64, allowed: &str) -> DemError {
    DemError::InvalidParameter {
        what: format!("clump {k} {key}"),
        key,
        value,
        allowed: allowed.into(),
    }
}

/// Checks clump `k` as a whole; returns its orientation, normalised.
fn check_clump(k: usize, spec: &ClumpSpec, n_mat: usize) -> Result<DQuat, DemError> {
    let bad = |key, value, allowed| bad_clump(k, key, value, allowed);
    if spec.material >= n_mat {
        return Err(bad("material", spec.material as f64, "a material index"));
    }
    if !(spec.mass > 0.0 && spec.mass.is_finite()) {
        return Err(bad("mass", spec.mass, "> 0 kg"));
    }
    if !(spec.inertia.min_element() > 0.0 && spec.inertia.is_finite()) {
        return Err(bad(
            "inertia",
            spec.inertia.min_element(),
            "> 0 kg m² on every axis",
        ));
    }
    if spec.members.is_empty() {
        return Err(bad("members", 0.0, "at least one sphere"));
    }
    if let Some(surface) = &spec.surface {
        if !(surface.scale > 0.0 && surface.scale.is_finite()) {
            return Err(bad("surface scale", surface.scale, "> 0"));
        }
    }
    let q = spec.orientation.normalize();
    if !(q.is_finite()
        && spec.position.is_finite()
        && spec.velocity.is_finite()
        && spec.angular_velocity.is_finite())
    {
        return Err(bad("position", f64::NAN, "finite pose and velocities"));
    }
    Ok(q)
}

/// Appends clump `k`'s member spheres, placed at its pose `q`, each checked.
fn append_members(
    k: usize,
    spec: &ClumpSpec,
    q: DQuat,
    materials: &[Material],
    spheres: &mut Spheres,
    clumps: &mut Clumps,
) -> Result<(), DemError> {
    clumps.first.push(spheres.len() as u32);
    clumps.count.push(spec.members.len() as u32);
    for &(offset, radius) in &spec.members {
        if !(radius > 0.0 && radius.is_finite() && offset.is_finite()) {
            return Err(bad_clump(
                k,
                "members",
                radius,
                "finite offsets and radii > 0 m",
            ));
        }
        let arm = q * offset;
        let member = SphereSpec {
            radius,
            material: spec.material,
            position: spec.position + arm,
            velocity: spec.velocity + spec.angular_velocity.cross(arm),
            angular_velocity: spec.angular_velocity,
        };
        // members carry no mass of their own (the clump does); their inverse
        // mass is the clump's, which is what a contact with them feels
        spheres.push_sphere(&member, materials[spec.material].density);
        let p = spheres.len() - 1;
        spheres.mass[p] = 0.0;
        spheres.inv_mass[p] = 1.0 / spec.mass;
        spheres.inv_inertia[p] = 0.0;
        clumps.owner.push(k as u32);
        clumps.offset.push(offset);
    }
    Ok(())
}

/// Checks the materials of `walls`, numbered from `first` in the world.
pub(super) fn check_walls(
    walls: &[Wall],
    first: usize,
    materials: &[Material],
) -> Result<(), DemError> {
    let n_mat = materials.len();
    for (w, wall) in walls.iter().enumerate() {
        if wall.material as usize >= n_mat {
            let what = format!("wall {} material", first + w);
            return Err(bad_material(&what, wall.material as usize, n_mat));
        }
    }
    Ok(())
}

/// Every material pair that can touch needs an interaction.
pub(super) fn check_interactions(
    bodies: &Spheres,
    walls: &[Wall],
    materials: &[Material],
    table: &PairTable,
) -> Result<(), DemError> {
    let n_mat = materials.len();
    let mut used = vec![false; n_mat];
    for &m in &bodies.material {
        used[m as usize] = true;
    }
    let wall_mats: Vec<usize> = walls.iter().map(|w| w.material as usize).collect();
    for a in (0..n_mat).filter(|&a| used[a]) {
        for b in (0..n_mat)
            .filter(|&b| used[b])
            .chain(wall_mats.iter().copied())
        {
            if table.get(a, b).is_none() {
                return Err(DemError::MissingInteraction {
                    a: materials[a].name.clone(),
                    b: materials[b].name.clone(),
                });
            }
        }
    }
    Ok(())
}
