//! Clumps given as spheres in the scene (no STL): their mass is the union's,
//! within its stated bound, not the sum of the overlapping balls; their centre
//! of mass goes where `position` says; bad spheres are refused by key.

use ballast::scene::{examples, LoadedScene, SceneSource};
use std::f64::consts::PI;

/// The stones_drop example with its first stone replaced by `body`.
fn scene_with(body: &str) -> LoadedScene {
    let text = examples::scene_text("stones_drop").unwrap();
    let start = text.find("[[bodies]]").unwrap();
    let end = start + 1 + text[start + 1..].find("[[bodies]]").unwrap();
    let text = format!("{}{body}\n{}", &text[..start], &text[end..]);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes");
    LoadedScene::load(SceneSource::from_text("dumbbell.toml", &text, &dir), &[]).unwrap()
}

const DUMBBELL: &str = r#"[[bodies]]
shape = "clump"
spheres = [[0.0, 0.0, 0.0, 0.012], [0.016, 0.0, 0.0, 0.012]]
material = "basalt"
position = [0.06, 0.06, 0.12]
velocity = [0.0, 0.0, -1.0]
"#;

#[test]
fn a_dumbbell_weighs_its_union_and_sits_at_its_position() {
    let built = scene_with(DUMBBELL).build().unwrap();
    let clumps = &built.world.clumps;
    let (r, d, density) = (0.012f64, 0.016f64, 2750.0);
    let lens = PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0;
    let union = 2.0 * 4.0 / 3.0 * PI * r.powi(3) - lens;
    let mass = clumps.mass[0];
    println!("{}", built.templates[0]);
    // the volume bound the template states is 0.5 %
    assert!(
        (mass - density * union).abs() <= 5e-3 * density * union,
        "{mass}"
    );
    assert!(mass < 0.95 * density * 2.0 * 4.0 / 3.0 * PI * r.powi(3));
    let centre = clumps.motion.position[0];
    assert!((centre - glam::DVec3::new(0.06, 0.06, 0.12)).length() < 1e-12);
    // members sit symmetrically about the centre of mass, d apart
    let members: Vec<_> = clumps
        .members(0)
        .map(|i| built.world.spheres.position[i])
        .collect();
    assert_eq!(members.len(), 2);
    assert!((members[0].distance(members[1]) - d).abs() < 1e-9);
    assert!(((members[0] + members[1]) * 0.5 - centre).length() < 2e-5);
    assert!(built.templates[0].contains("union of 2 spheres"));
}

#[test]
fn bad_member_spheres_are_refused_by_key() {
    for (body, parts) in [
        (
            DUMBBELL.replace("0.0, 0.012]]", "0.0, -0.012]]"),
            vec!["bodies[0].spheres[1]", "allowed: > 0 m"],
        ),
        (
            DUMBBELL.replace(
                "spheres = [[0.0, 0.0, 0.0, 0.012], [0.016, 0.0, 0.0, 0.012]]",
                "spheres = []",
            ),
            vec!["bodies[0].spheres", "at least one"],
        ),
        (
            DUMBBELL.replace("material", "stl = \"../stones/s04.stl\"\nmaterial"),
            vec!["bodies[0].spheres", "either stl or spheres"],
        ),
        (
            DUMBBELL.replace("material", "smoothness = 120.0\nmaterial"),
            vec!["bodies[0].smoothness", "not used"],
        ),
    ] {
        let e = scene_with(&body).build().unwrap_err().to_string();
        for p in parts {
            assert!(e.contains(p), "'{p}' missing from: {e}");
        }
    }
}
