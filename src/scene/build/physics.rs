//! The scene's physics: materials, interactions and the world's settings
//! (time step, skin, gravity, domain, effects), each checked against the
//! engine's ranges.

use crate::dem::{
    BondStrength, ContactModel, Damping, Domain, EffectSwitches, HertzStiffness, Interaction,
    Material, TimeStep, WorldConfig, DT_SAFETY, LOCAL_DAMPING, SKIN,
};
use crate::scene::check::{self, absent, allowed, finite, positive, required, Checked};
use crate::scene::error::Invalid;
use crate::scene::key::KeyPath;
use crate::scene::model::{Dt, InteractionSpec, ModelName, Scene, StiffnessName};

/// A scene's materials and interactions, checked.
pub struct Physics {
    /// The materials, in scene order.
    pub materials: Vec<Material>,
    /// The interactions: material indices and law.
    pub interactions: Vec<(usize, usize, Interaction)>,
    /// Values given for effects the scene switches off.
    pub warnings: Vec<String>,
}

/// Checks and converts `[[materials]]` and `[[interactions]]`: cheap, so an
/// editor can refuse a bad value as it is typed, before any world is built.
pub fn physics(scene: &Scene) -> Checked<Physics> {
    let names = scene.material_names();
    let (mut materials, mut interactions, mut warnings) = (Vec::new(), Vec::new(), Vec::new());
    if scene.materials.is_empty() {
        return Err(Invalid::at(
            KeyPath::root("materials"),
            "allowed: at least one [[materials]]",
        ));
    }
    for (i, m) in scene.materials.iter().enumerate() {
        let key = KeyPath::root("materials").index(i);
        if names[..i].contains(&m.name) {
            return Err(Invalid::new(
                key.key("name"),
                format!("\"{}\"", m.name),
                "material names must be unique",
            ));
        }
        let material = Material {
            name: m.name.clone(),
            density: m.density,
            youngs_modulus: m.youngs_modulus,
            poisson: m.poisson,
        };
        material
            .validate()
            .map_err(|e| check::from_engine(key, e))?;
        materials.push(material);
    }
    let mut seen: Vec<(usize, usize)> = Vec::new();
    for (i, spec) in scene.interactions.iter().enumerate() {
        let key = KeyPath::root("interactions").index(i);
        let a = check::material(key.key("between").index(0), &spec.between[0], &names)?;
        let b = check::material(key.key("between").index(1), &spec.between[1], &names)?;
        if seen.contains(&(a.min(b), a.max(b))) {
            return Err(Invalid::new(
                key.key("between"),
                format!("{:?}", spec.between),
                "this pair already has an interaction",
            ));
        }
        seen.push((a.min(b), a.max(b)));
        let law = interaction(&key, spec)?;
        let between = format!("'{}'–'{}'", names[a], names[b]);
        law.validate(&between)
            .map_err(|e| check::from_engine(key.clone(), e))?;
        if law.rolling_friction > 0.0 && !scene.effects.rolling_resistance {
            warnings.push(format!("{key}.rolling_friction is set but effects.rolling_resistance = false: it is not simulated"));
        }
        if law.bond.is_some() && !scene.effects.bonds {
            warnings.push(format!(
                "{key}.bond is set but effects.bonds = false: no bonds are made"
            ));
        }
        interactions.push((a, b, law));
    }
    Ok(Physics {
        materials,
        interactions,
        warnings,
    })
}

pub(super) fn world_config(scene: &Scene) -> Checked<WorldConfig> {
    let sim = KeyPath::root("simulation");
    let s = &scene.simulation;
    let time_step = match s.dt {
        Dt::Auto => TimeStep::Auto,
        Dt::Seconds(dt) => {
            let dt = positive(sim.key("dt"), dt, "s (or \"auto\")")?;
            if s.force_dt {
                TimeStep::Forced(dt)
            } else {
                TimeStep::Fixed(dt)
            }
        }
    };
    let dt_safety = allowed(sim.key("dt_safety"), s.dt_safety, &DT_SAFETY)?;
    positive(sim.key("duration"), s.duration, "s")?;
    let gravity = finite(sim.key("gravity"), s.gravity)?;
    let skin = allowed(sim.key("skin"), s.skin, &SKIN)?;
    let d = KeyPath::root("domain");
    let min = finite(d.key("min"), scene.domain.min)?;
    let max = finite(d.key("max"), scene.domain.max)?;
    if (0..3).any(|a| max[a] <= min[a]) {
        return Err(Invalid::new(
            d.key("max"),
            format!("{:?}", scene.domain.max),
            "allowed: above domain.min on every axis",
        ));
    }
    let e = &scene.effects;
    let local_damping = allowed(
        KeyPath::root("effects").key("local_damping"),
        e.local_damping,
        &LOCAL_DAMPING,
    )?;
    Ok(WorldConfig {
        gravity,
        domain: Domain::new(min, max).with_periodic(scene.domain.periodic),
        skin,
        time_step,
        dt_safety,
        effects: EffectSwitches {
            friction: e.friction,
            rolling_resistance: e.rolling_resistance,
            bonds: e.bonds,
            viscous_damping: e.viscous_damping,
            local_damping,
        },
    })
}

pub(super) fn interaction(key: &KeyPath, spec: &InteractionSpec) -> Checked<Interaction> {
    let model = match spec.model {
        ModelName::Hertz => {
            absent(
                key.key("normal_stiffness"),
                &spec.normal_stiffness,
                "model = \"hertz\"",
            )?;
            absent(
                key.key("shear_stiffness"),
                &spec.shear_stiffness,
                "model = \"hertz\"",
            )?;
            ContactModel::Hertz {
                stiffness: match spec.stiffness.unwrap_or_default() {
                    StiffnessName::Textbook => HertzStiffness::Textbook,
                    StiffnessName::Pfc => HertzStiffness::Pfc,
                },
            }
        }
        ModelName::Linear => {
            absent(key.key("stiffness"), &spec.stiffness, "model = \"linear\"")?;
            ContactModel::Linear {
                normal_stiffness: required(
                    key.key("normal_stiffness"),
                    &spec.normal_stiffness,
                    "model = \"linear\"",
                )?,
                shear_stiffness: required(
                    key.key("shear_stiffness"),
                    &spec.shear_stiffness,
                    "model = \"linear\"",
                )?,
            }
        }
    };
    let damping = match (spec.restitution, spec.damping_normal, spec.damping_shear) {
        (Some(e), None, None) => Damping::Restitution(e),
        (None, Some(normal), Some(shear)) => Damping::Ratio { normal, shear },
        (Some(_), _, _) => {
            return Err(Invalid::at(key.key("restitution"), "give either restitution or damping_normal + damping_shear, not both"))
        }
        _ => {
            return Err(Invalid::at(key.clone(), "missing damping: give restitution (0 < e <= 1) or both damping_normal and damping_shear (>= 0)"))
        }
    };
    Ok(Interaction {
        model,
        friction: spec.friction,
        damping,
        rolling_friction: spec.rolling_friction,
        bond: spec.bond.as_ref().map(|b| BondStrength {
            tensile: b.tensile,
            shear: b.shear,
            creation_gap: b.creation_gap,
        }),
    })
}
