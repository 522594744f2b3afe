//! An effect a scene leaves off is not simulated at all, and it changes
//! nothing that the same effect switched on but unable to act would not:
//! each pair of twins below runs a bed of 300 assorted spheres settling in
//! a box for 10 000 steps (soft, so that it lands and settles in them) and must end bitwise equal, position, velocity and
//! spin of every sphere. Outputs (history rows with a measurement sphere,
//! trajectory samples) read the world and must not change it either.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use ballast::dem::World;
use ballast::run::progress::Silent;
use ballast::run::{self, checkpoint, End, RunOptions};
use ballast::scene::{LoadedScene, SceneSource};

const STEPS: u64 = 10_000;

/// The bed with `effects` (TOML lines of `[effects]`) and `law` (extra keys
/// of every interaction).
fn scene(effects: &str, law: &str) -> String {
    format!(
        r#"[simulation]
dt = "auto"
seed = 3

[effects]
{effects}

[domain]
min = [0.0, 0.0, 0.0]
max = [0.25, 0.25, 0.5]

[[materials]]
name = "basalt"
density = 2750.0
youngs_modulus = 5e7
poisson = 0.2

[[interactions]]
between = ["basalt", "basalt"]
{law}

[[fills]]
material = "basalt"
region = {{ kind = "box", min = [0.0, 0.0, 0.0], max = [0.25, 0.25, 0.5] }}
gradation = {{ kind = "gaussian", bands = [{{ fraction = 0.2, min = 0.02, max = 0.03 }}, {{ fraction = 0.8, min = 0.03, max = 0.045 }}] }}
count = 300
velocity = [0.3, -0.2, -1.0]

[[walls]]
kind = "box"
min = [0.0, 0.0, 0.0]
max = [0.25, 0.25, 0.5]
open = ["+z"]
material = "basalt"
"#
    )
}

fn built(text: &str) -> World {
    let source = SceneSource::from_text("twin.toml", text, Path::new("."));
    let loaded = LoadedScene::load(source, &[]).unwrap_or_else(|e| panic!("{e}\n{text}"));
    loaded.build().unwrap().world
}

fn settled(text: &str) -> World {
    let mut world = built(text);
    world.run(STEPS).unwrap();
    world
}

/// Whether two worlds' spheres are bitwise the same state.
fn assert_bitwise(a: &World, b: &World, what: &str) {
    let bits = |w: &World| -> Vec<[u64; 9]> {
        let s = &w.spheres;
        (0..s.len())
            .map(|i| {
                let (x, v, o) = (s.position[i], s.velocity[i], s.angular_velocity[i]);
                [x.x, x.y, x.z, v.x, v.y, v.z, o.x, o.y, o.z].map(f64::to_bits)
            })
            .collect()
    };
    assert!(
        a.spheres.len() == 300 && a.contact_count() > 100,
        "{what}: a settling bed"
    );
    assert!(bits(a) == bits(b), "{what}: the twins differ");
}

#[test]
fn friction_off_is_friction_on_at_zero() {
    let off = settled(&scene(
        "friction = false",
        "friction = 0.6\nrestitution = 0.5",
    ));
    let zero = settled(&scene(
        "friction = true",
        "friction = 0.0\nrestitution = 0.5",
    ));
    assert_bitwise(&off, &zero, "friction");
    // and friction that can act changes the bed: the twins above are no accident
    let on = settled(&scene(
        "friction = true",
        "friction = 0.6\nrestitution = 0.5",
    ));
    assert!(on.spheres.position != off.spheres.position);
}

#[test]
fn rolling_resistance_off_is_rolling_resistance_on_at_zero() {
    let law = |mu_r: f64| format!("friction = 0.6\nrestitution = 0.5\nrolling_friction = {mu_r}");
    let off = settled(&scene("rolling_resistance = false", &law(0.1)));
    let zero = settled(&scene("rolling_resistance = true", &law(0.0)));
    assert_bitwise(&off, &zero, "rolling resistance");
    let on = settled(&scene("rolling_resistance = true", &law(0.1)));
    assert!(on.spheres.angular_velocity != off.spheres.angular_velocity);
}

#[test]
fn dashpots_off_are_dashpots_of_no_damping() {
    let law = "friction = 0.6\ndamping_normal = 0.0\ndamping_shear = 0.0";
    let off = settled(&scene("viscous_damping = false", law));
    let zero = settled(&scene("viscous_damping = true", law));
    assert_bitwise(&off, &zero, "viscous damping");
    let on = settled(&scene(
        "viscous_damping = true",
        "friction = 0.6\ndamping_normal = 0.3\ndamping_shear = 0.3",
    ));
    assert!(on.spheres.velocity != off.spheres.velocity);
}

#[test]
fn bonds_on_without_a_bond_law_make_no_bonds() {
    let law = "friction = 0.6\nrestitution = 0.5";
    let off = settled(&scene("bonds = false", law));
    let on = settled(&scene("bonds = true", law));
    assert_bitwise(&off, &on, "bonds");
}

#[test]
fn outputs_and_measurement_spheres_do_not_change_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let base = scene("friction = true", "friction = 0.6\nrestitution = 0.5");
    let quiet = format!("{base}\n[output]\nhistory_every = 0\n");
    let busy = format!(
        "{base}\n[[measure]]\nkind = \"sphere\"\ncenter = [0.125, 0.125, 0.06]\nradius = 0.05\n\n\
         [output]\nhistory_every = 7\ntrajectory_every = 11\n"
    );
    let end = |text: &str, out: &Path| {
        let source = SceneSource::from_text("twin.toml", text, Path::new("."));
        let loaded = LoadedScene::load(source, &[]).unwrap();
        let options = RunOptions {
            end: End::Steps(STEPS),
            ..RunOptions::whole(out.to_path_buf())
        };
        run::run(&loaded, &options, &AtomicBool::new(false), &mut Silent).unwrap();
        checkpoint::read(&out.join(run::CHECKPOINT)).unwrap().world
    };
    let a = end(&quiet, &dir.path().join("quiet"));
    let b = end(&busy, &dir.path().join("busy"));
    assert!(dir.path().join("busy/trajectory.csv").exists());
    assert_bitwise(&a, &b, "outputs");
}
