//! The scene file's data model (serde). Key names follow `DESIGN.md`; every
//! table refuses keys it does not know, so a typo is an error, not a default.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

pub mod stage;
pub mod tamping;

/// A whole scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Clock, gravity, seed.
    #[serde(default)]
    pub simulation: Simulation,
    /// Which effects are simulated.
    #[serde(default)]
    pub effects: Effects,
    /// Simulation box and periodic axes.
    pub domain: DomainSpec,
    /// Materials bodies and walls are made of.
    pub materials: Vec<MaterialSpec>,
    /// Contact laws per material pair.
    #[serde(default)]
    pub interactions: Vec<InteractionSpec>,
    /// Explicit bodies.
    #[serde(default)]
    pub bodies: Vec<BodySpec>,
    /// Generated bodies.
    #[serde(default)]
    pub fills: Vec<FillSpec>,
    /// Walls.
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// Measurement spheres.
    #[serde(default)]
    pub measure: Vec<MeasureSpec>,
    /// What is written and how often.
    #[serde(default)]
    pub output: OutputSpec,
    /// The tamping cycle: sleeper, tines and the 13 inputs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tamping: Option<tamping::TampingSpec>,
    /// Stages run in order, each ending in a checkpoint (none: one run to
    /// `simulation.duration`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stages: Vec<stage::StageSpec>,
}

impl Scene {
    /// Material names in scene order: what `material = "..."` keys refer to.
    pub fn material_names(&self) -> Vec<String> {
        self.materials.iter().map(|m| m.name.clone()).collect()
    }
}

/// Time step: automatic or given in seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Dt {
    /// Safety × critical estimate.
    #[default]
    Auto,
    /// Seconds.
    Seconds(f64),
}

impl Serialize for Dt {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Dt::Auto => s.serialize_str("auto"),
            Dt::Seconds(v) => s.serialize_f64(*v),
        }
    }
}

impl<'de> Deserialize<'de> for Dt {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Dt;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"auto\" or a time step in seconds")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Dt, E> {
                match v {
                    "auto" => Ok(Dt::Auto),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(v), &self)),
                }
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Dt, E> {
                Ok(Dt::Seconds(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Dt, E> {
                Ok(Dt::Seconds(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}

/// `[simulation]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Simulation {
    /// `"auto"` or seconds.
    pub dt: Dt,
    /// Safety factor on the critical step, (0, 1].
    pub dt_safety: f64,
    /// Use `dt` even above the critical estimate.
    pub force_dt: bool,
    /// Simulated time to run, s.
    pub duration: f64,
    /// m/s².
    pub gravity: [f64; 3],
    /// Seed of every random choice (fills).
    pub seed: u64,
    /// Verlet skin, m.
    pub skin: f64,
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation {
            dt: Dt::Auto,
            dt_safety: 0.2,
            force_dt: false,
            duration: 1.0,
            gravity: [0.0, 0.0, -9.81],
            seed: 1,
            skin: 0.005,
        }
    }
}

/// `[effects]`: only what is on is simulated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Effects {
    /// Coulomb friction with tangential history.
    pub friction: bool,
    /// Rolling resistance (needs `rolling_friction` on an interaction).
    pub rolling_resistance: bool,
    /// Linear contact bonds (needs `bond` on an interaction).
    pub bonds: bool,
    /// Viscous dashpots.
    pub viscous_damping: bool,
    /// Local (Cundall) damping coefficient, [0, 1).
    pub local_damping: f64,
}

impl Default for Effects {
    fn default() -> Self {
        Effects {
            friction: true,
            rolling_resistance: false,
            bonds: false,
            viscous_damping: true,
            local_damping: 0.0,
        }
    }
}

/// `[domain]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// Lower corner, m.
    pub min: [f64; 3],
    /// Upper corner, m.
    pub max: [f64; 3],
    /// Periodic axes.
    #[serde(default)]
    pub periodic: [bool; 3],
}

/// `[[materials]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Name interactions and bodies refer to.
    pub name: String,
    /// kg/m³.
    pub density: f64,
    /// Pa.
    pub youngs_modulus: f64,
    /// [0, 0.5).
    pub poisson: f64,
}

/// Contact law names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelName {
    /// Hertz–Mindlin.
    #[default]
    Hertz,
    /// Linear spring–dashpot.
    Linear,
}

/// Hertz stiffness conventions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StiffnessName {
    /// Textbook E*, G*.
    #[default]
    Textbook,
    /// PFC3D's averaging.
    Pfc,
}

/// `bond = { ... }` of an interaction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BondSpec {
    /// Tensile strength, N.
    pub tensile: f64,
    /// Shear strength, N.
    pub shear: f64,
    /// Bodies closer than this at the start are bonded, m.
    #[serde(default)]
    pub creation_gap: f64,
}

/// `[[interactions]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteractionSpec {
    /// The two material names (order does not matter).
    pub between: [String; 2],
    /// Contact law.
    #[serde(default)]
    pub model: ModelName,
    /// Hertz only: stiffness convention.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<StiffnessName>,
    /// Linear only: k_n, N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_stiffness: Option<f64>,
    /// Linear only: k_s, N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear_stiffness: Option<f64>,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Coefficient of restitution (or give the damping ratios).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// Normal critical damping ratio β.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_normal: Option<f64>,
    /// Shear critical damping ratio β.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_shear: Option<f64>,
    /// Rolling friction coefficient μ_r.
    #[serde(default)]
    pub rolling_friction: f64,
    /// Linear contact bond.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bond: Option<BondSpec>,
}

/// Body shapes a scene can list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyShape {
    /// A sphere.
    Sphere,
    /// A rigid clump of spheres packed into a closed STL.
    Clump,
}

/// `[[bodies]]`: one table for both shapes; each says which keys it takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Shape.
    pub shape: BodyShape,
    /// Sphere: radius, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Material name.
    pub material: String,
    /// Centre (of mass, for a clump), m.
    pub position: [f64; 3],
    /// m/s.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// World frame, rad/s.
    #[serde(default)]
    pub angular_velocity: [f64; 3],
    /// Clump: closed STL of the stone, relative to the scene file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stl: Option<String>,
    /// Clump without an STL: its member spheres `[x, y, z, radius]` in the
    /// clump's frame, m; mass properties come from their union.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spheres: Option<Vec<[f64; 4]>>,
    /// Clump: STL units to metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// Clump: smallest / largest member radius, (0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_radius_ratio: Option<f64>,
    /// Clump: PFC-style smoothness, [0, 180).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smoothness: Option<f64>,
    /// Clump: rotation of the STL frame, unit quaternion w, x, y, z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<[f64; 4]>,
    /// Stage it enters in (default: the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage: Option<String>,
}

/// Where a fill puts its bodies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RegionSpec {
    /// Axis-aligned box.
    Box {
        /// Lower corner, m.
        min: [f64; 3],
        /// Upper corner, m.
        max: [f64; 3],
    },
    /// Upright cylinder (axis along z).
    Cylinder {
        /// Centre of the bottom face, m.
        center: [f64; 3],
        /// m.
        radius: f64,
        /// m.
        height: f64,
    },
}

/// One Gaussian size band of a gradation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandSpec {
    /// Share of the bodies in this band (by count), (0, 1].
    pub fraction: f64,
    /// Smallest diameter, m.
    pub min: f64,
    /// Largest diameter, m.
    pub max: f64,
}

/// Size distribution of a fill.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GradationSpec {
    /// Every body the same diameter.
    Fixed {
        /// m.
        diameter: f64,
    },
    /// Bands by count, each a normal distribution centred in the band with
    /// σ = width/4, truncated to the band (the thesis' assorted spheres).
    Gaussian {
        /// The bands; fractions sum to 1.
        bands: Vec<BandSpec>,
    },
    /// A sieve curve: percent passing by mass at increasing square sieve sizes.
    Sieve {
        /// Sieve sizes, m, increasing.
        sizes: Vec<f64>,
        /// Percent passing at each size, from 0 to 100, non-decreasing.
        passing: Vec<f64>,
    },
    /// A named ballast sieve curve from `assets/gradations.toml` (middle of each band).
    Curve {
        /// `arema_4`, `arema_4a`, `arema_24` or `en_13450_31_5_50`.
        name: String,
    },
}

/// `[[fills]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FillSpec {
    /// Material name.
    pub material: String,
    /// Region the bodies are placed in (wholly inside it).
    pub region: RegionSpec,
    /// Size distribution.
    pub gradation: GradationSpec,
    /// Number of bodies (or give `solid_fraction`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// Target body volume / region volume (or give `count`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solid_fraction: Option<f64>,
    /// Initial velocity, m/s.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Seed of this fill (default: simulation seed + fill index).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Tries per body before the fill gives up.
    #[serde(default = "default_attempts")]
    pub max_attempts: usize,
    /// Spheres (default) or clumps made from `stones`. Left out of the
    /// resolved scene when it is spheres, so scenes written before clump fills
    /// keep their hash (and their baselines).
    #[serde(default = "default_shape", skip_serializing_if = "is_sphere")]
    pub shape: BodyShape,
    /// Clumps: closed stone STLs, used in turn, each scaled to the drawn sieve size.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stones: Vec<String>,
    /// Clumps: STL units to metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// Clumps: smallest / largest member radius, (0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_radius_ratio: Option<f64>,
    /// Clumps: PFC-style smoothness, [0, 180).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smoothness: Option<f64>,
    /// Stage it enters in (default: the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage: Option<String>,
}

fn default_shape() -> BodyShape {
    BodyShape::Sphere
}

fn is_sphere(shape: &BodyShape) -> bool {
    *shape == BodyShape::Sphere
}

fn default_attempts() -> usize {
    10_000
}

/// Wall kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallKind {
    /// Infinite plane.
    Plane,
    /// Six inward planes of an axis-aligned box (minus `open` faces).
    Box,
    /// Open upright cylinder, triangulated.
    Cylinder,
    /// Triangle mesh from an STL file.
    Mesh,
}

/// `[[walls]]`: one table for every kind; each kind says which keys it takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Kind of wall.
    pub kind: WallKind,
    /// Material name.
    pub material: String,
    /// Plane: a point on it, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 3]>,
    /// Plane: normal towards the bodies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<[f64; 3]>,
    /// Box: lower corner, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<[f64; 3]>,
    /// Box: upper corner, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<[f64; 3]>,
    /// Box: faces left out, of "-x", "+x", "-y", "+y", "-z", "+z".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub open: Option<Vec<String>>,
    /// Cylinder: centre of the bottom circle, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
    /// Cylinder: m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Cylinder: m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// Cylinder: number of facets around.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segments: Option<usize>,
    /// Mesh: STL path, relative to the scene file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stl: Option<String>,
    /// Mesh: STL units to metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// Mesh: where the STL origin goes, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f64; 3]>,
    /// Mesh: rotation of the STL, unit quaternion w, x, y, z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<[f64; 4]>,
    /// Point rotations act about, m (default: the wall's point, centre or position).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pivot: Option<[f64; 3]>,
    /// How it moves (static when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<MotionSpec>,
    /// Name: its displacement and the force on it become `history.csv`
    /// columns `NAME_dx` … `NAME_fz`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Stage it enters in (default: the first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage: Option<String>,
    /// Stage at whose start it is taken out of the world (default: it stays
    /// to the end), e.g. a load plate lifted off before a tine goes in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leaves: Option<String>,
}

/// `motion = { kind = ..., ... }` of a wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSpec {
    /// Does not move.
    Static,
    /// Constant velocity.
    Translate {
        /// m/s.
        velocity: [f64; 3],
    },
    /// Constant rotation about the pivot.
    Rotate {
        /// Axis (normalised).
        axis: [f64; 3],
        /// rad/s.
        rate: f64,
    },
    /// x(t) = A sin(2π f t + φ) along `direction`.
    Vibrate {
        /// Direction (normalised).
        direction: [f64; 3],
        /// m.
        amplitude: f64,
        /// Hz.
        frequency: f64,
        /// rad.
        #[serde(default)]
        phase: f64,
    },
    /// θ(t) = A sin(2π f t + φ) about `axis` through the pivot.
    Twist {
        /// Axis (normalised).
        axis: [f64; 3],
        /// rad.
        amplitude: f64,
        /// Hz.
        frequency: f64,
        /// rad.
        #[serde(default)]
        phase: f64,
    },
    /// Offsets of time, piecewise linear, held at the ends.
    Samples {
        /// s, increasing.
        times: Vec<f64>,
        /// m, one per time.
        offsets: Vec<[f64; 3]>,
    },
    /// Several prescribed motions superposed.
    Sum {
        /// The parts (prescribed kinds only).
        parts: Vec<MotionSpec>,
    },
    /// Force-controlled along `direction`.
    Servo {
        /// Direction the wall pushes in (normalised).
        direction: [f64; 3],
        /// Target reaction force, N.
        target_force: f64,
        /// Gain, (0, 1].
        #[serde(default = "default_gain")]
        gain: f64,
        /// Speed cap, m/s.
        max_speed: f64,
    },
    /// Rigid body with mass under gravity, contacts and an applied force.
    RigidBody {
        /// kg.
        mass: f64,
        /// N.
        #[serde(default)]
        applied_force: [f64; 3],
        /// Axes it may move along.
        #[serde(default = "all_axes")]
        free_axes: [bool; 3],
        /// World axes it may turn about, through its centre of mass.
        #[serde(default, skip_serializing_if = "is_none_free")]
        free_rotation: [bool; 3],
        /// Principal moments of inertia about the centre of mass along the
        /// reference axes, kg m²; from a closed mesh of uniform density when
        /// left out.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        inertia: Option<[f64; 3]>,
    },
}

/// True when no axis is free (the default, left out when written back).
pub fn is_none_free(axes: &[bool; 3]) -> bool {
    axes == &[false; 3]
}

fn default_gain() -> f64 {
    0.02
}

fn all_axes() -> [bool; 3] {
    [true; 3]
}

/// Measurement volume kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeasureKind {
    /// Measurement sphere.
    Sphere,
}

/// `[[measure]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasureSpec {
    /// Kind.
    pub kind: MeasureKind,
    /// m.
    pub center: [f64; 3],
    /// m.
    pub radius: f64,
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSpec {
    /// Output folder (relative to where `ballast` runs; `--out` overrides).
    pub dir: String,
    /// Steps between `history.csv` rows (0 = off).
    pub history_every: u64,
    /// Steps between `trajectory.csv` samples (0 = off).
    pub trajectory_every: u64,
    /// Steps between checkpoints (0 = only at the end).
    pub checkpoint_every: u64,
    /// Steps between PNG frames in `frames/` (0 = off).
    pub frames_every: u64,
    /// How the frames look (left out of the written scene when default, so
    /// scenes from before frames existed keep their hash).
    #[serde(skip_serializing_if = "FramesSpec::is_default")]
    pub frames: FramesSpec,
    /// Steps between VTK files (0 = off).
    pub vtk_every: u64,
}

/// `[output.frames]`: the headless frames' view, size and content.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FramesSpec {
    /// Named view: iso, section, side or top.
    pub view: String,
    /// Width and height, pixels.
    pub size: [u32; 2],
    /// Sphere colouring: material, velocity, displacement (since the run's
    /// first frame), contacts or force.
    pub colour_by: String,
    /// Load paths carrying at least this share of the largest force, when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chains: Option<f64>,
    /// Clumps as stones (their STL's surface) or as their member spheres.
    pub clumps: String,
}

impl FramesSpec {
    fn is_default(&self) -> bool {
        *self == FramesSpec::default()
    }
}

impl Default for FramesSpec {
    fn default() -> Self {
        FramesSpec {
            view: "iso".into(),
            size: [1280, 720],
            colour_by: "material".into(),
            chains: None,
            clumps: "stones".into(),
        }
    }
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            dir: "out".into(),
            history_every: 100,
            trajectory_every: 0,
            checkpoint_every: 0,
            frames_every: 0,
            frames: FramesSpec::default(),
            vtk_every: 0,
        }
    }
}
