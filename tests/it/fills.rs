//! Fills reach their count or solid fraction with no overlap beyond 1e-9 m,
//! inside their region, reproducibly for a seed; an impossible fill says why.

use ballast::dem::clump::rigid::FREE;
use ballast::dem::World;
use ballast::scene::{LoadedScene, SceneSource};

const HEAD: &str = r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.4, 0.4, 0.4]
periodic = [PERIODIC]
[[materials]]
name = "basalt"
density = 2750.0
youngs_modulus = 50e9
poisson = 0.2
[[interactions]]
between = ["basalt", "basalt"]
friction = 0.6
restitution = 0.5
"#;

fn build(periodic: &str, fill: &str, sets: &[&str]) -> Result<World, String> {
    let text = format!(
        "{}\n[[fills]]\nmaterial = \"basalt\"\n{fill}\n",
        HEAD.replace("PERIODIC", periodic)
    );
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    LoadedScene::load(
        SceneSource::from_text("fill.toml", &text, std::path::Path::new(".")),
        &sets,
    )
    .and_then(|l| l.build())
    .map(|b| b.world)
    .map_err(|e| e.to_string())
}

/// Largest overlap between any two spheres that are not members of one
/// clump (minimum image), m.
fn worst_overlap(w: &World) -> f64 {
    let b = &w.spheres;
    let clump = |i: usize| w.clumps.owner.get(i).copied().filter(|&o| o != FREE);
    let mut worst = f64::NEG_INFINITY;
    for i in 0..b.len() {
        for j in i + 1..b.len() {
            if clump(i).is_some() && clump(i) == clump(j) {
                continue;
            }
            let d = w
                .config
                .domain
                .min_image(b.position[j] - b.position[i])
                .length();
            worst = worst.max(b.radius[i] + b.radius[j] - d);
        }
    }
    worst
}

#[test]
fn fill_by_count_is_exact_disjoint_inside_and_seeded() {
    let fill = r#"region = { kind = "box", min = [0.05, 0.05, 0.05], max = [0.35, 0.35, 0.35] }
gradation = { kind = "fixed", diameter = 0.02 }
count = 600"#;
    let a = build("false, false, false", fill, &[]).unwrap();
    assert_eq!(a.spheres.len(), 600);
    assert!(worst_overlap(&a) <= 1e-9, "{}", worst_overlap(&a));
    for (p, r) in a.spheres.position.iter().zip(&a.spheres.radius) {
        assert!(
            p.min_element() - r >= 0.05 - 1e-12 && p.max_element() + r <= 0.35 + 1e-12,
            "{p}"
        );
    }
    let again = build("false, false, false", fill, &[]).unwrap();
    assert!(
        a.spheres.position == again.spheres.position,
        "same seed, same fill"
    );
    let other = build("false, false, false", fill, &["simulation.seed=2"]).unwrap();
    assert!(
        a.spheres.position != other.spheres.position,
        "another seed, another fill"
    );
}

#[test]
fn fill_by_solid_fraction_meets_the_target_in_a_cylinder() {
    let fill = r#"region = { kind = "cylinder", center = [0.2, 0.2, 0.0], radius = 0.18, height = 0.35 }
gradation = { kind = "sieve", sizes = [0.016, 0.022, 0.032], passing = [0.0, 30.0, 100.0] }
solid_fraction = 0.25"#;
    let w = build("false, false, false", fill, &[]).unwrap();
    let region = std::f64::consts::PI * 0.18 * 0.18 * 0.35;
    let volume: f64 = w
        .spheres
        .radius
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let largest = 4.0 / 3.0 * std::f64::consts::PI * 0.016f64.powi(3);
    assert!(
        volume / region >= 0.25 && volume / region < 0.25 + largest / region,
        "{}",
        volume / region
    );
    assert!(worst_overlap(&w) <= 1e-9);
    for (p, r) in w.spheres.position.iter().zip(&w.spheres.radius) {
        let radial = ((p.x - 0.2).powi(2) + (p.y - 0.2).powi(2)).sqrt();
        assert!(radial + r <= 0.18 + 1e-12 && p.z - r >= -1e-12 && p.z + r <= 0.35 + 1e-12);
    }
    // the curve is met by mass: 30 % below 22 mm
    let mass_small: f64 = w
        .spheres
        .radius
        .iter()
        .filter(|r| **r <= 0.011)
        .map(|r| r.powi(3))
        .sum();
    let mass: f64 = w.spheres.radius.iter().map(|r| r.powi(3)).sum();
    assert!(
        (mass_small / mass - 0.3).abs() < 0.02,
        "{}",
        mass_small / mass
    );
}

#[test]
fn periodic_fill_respects_images_and_gaussian_bands_their_counts() {
    let fill = r#"region = { kind = "box", min = [0.0, 0.0, 0.0], max = [0.4, 0.4, 0.4] }
gradation = { kind = "gaussian", bands = [
  { fraction = 0.1, min = 0.020, max = 0.036 },
  { fraction = 0.8, min = 0.036, max = 0.044 },
  { fraction = 0.1, min = 0.044, max = 0.070 } ] }
count = 500"#;
    let w = build("true, true, true", fill, &[]).unwrap();
    assert_eq!(w.spheres.len(), 500);
    assert!(worst_overlap(&w) <= 1e-9, "{}", worst_overlap(&w));
    let d: Vec<f64> = w.spheres.radius.iter().map(|r| 2.0 * r).collect();
    let small = d.iter().filter(|&&d| d < 0.036).count();
    let large = d.iter().filter(|&&d| d > 0.044).count();
    assert!(
        small.abs_diff(50) <= 1 && large.abs_diff(50) <= 1,
        "{small} {large}"
    );
}

#[test]
fn an_impossible_fill_says_what_to_change() {
    let fill = r#"region = { kind = "box", min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] }
gradation = { kind = "fixed", diameter = 0.02 }
count = 400
max_attempts = 200"#;
    let e = build("false, false, false", fill, &[]).unwrap_err();
    assert!(e.starts_with("fill.toml:"), "{e}");
    assert!(
        e.contains("fills[0]") && e.contains("of 400 bodies") && e.contains("enlarge the region"),
        "{e}"
    );
    let both = "region = { kind = \"box\", min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] }\ngradation = { kind = \"fixed\", diameter = 0.02 }\ncount = 4\nsolid_fraction = 0.1";
    let e = build("false, false, false", both, &[]).unwrap_err();
    assert!(e.contains("exactly one of count or solid_fraction"), "{e}");
    let dense = "region = { kind = \"box\", min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] }\ngradation = { kind = \"fixed\", diameter = 0.02 }\nsolid_fraction = 0.7";
    let e = build("false, false, false", dense, &[]).unwrap_err();
    assert!(
        e.contains("fills[0].solid_fraction = 0.7") && e.contains("0 < solid_fraction <= 0.55"),
        "{e}"
    );
}

#[test]
fn a_clump_fill_of_library_stones_on_a_sieve_curve_has_no_overlaps() {
    let text = format!(
        "{}\n[[fills]]\nmaterial = \"basalt\"\nshape = \"clump\"\nstones = [\"../stones/s01.stl\", \"../stones/s07.stl\", \"../stones/s13.stl\"]\nscale = 0.001\nmin_radius_ratio = 0.4\nsmoothness = 120.0\nregion = {{ kind = \"box\", min = [0.0, 0.0, 0.0], max = [0.8, 0.8, 0.8] }}\ngradation = {{ kind = \"curve\", name = \"arema_24\" }}\ncount = 30\n",
        HEAD.replace("PERIODIC", "false, false, false").replace("max = [0.4, 0.4, 0.4]", "max = [0.8, 0.8, 0.8]")
    );
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes");
    let load = || {
        LoadedScene::load(SceneSource::from_text("fill.toml", &text, &dir), &[])
            .unwrap()
            .build()
            .unwrap()
    };
    let built = load();
    let w = &built.world;
    assert_eq!(w.clumps.len(), 30);
    assert_eq!(built.templates.len(), 3, "{:?}", built.templates);
    // members of different clumps never overlap
    assert!(worst_overlap(w) <= 1e-9, "overlap {}", worst_overlap(w));
    // the sizes follow the curve: masses span more than the 2.5× of the stones' own sizes
    let (lo, hi) = w
        .clumps
        .mass
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), m| (l.min(*m), h.max(*m)));
    assert!(hi / lo > 10.0, "masses {lo} to {hi} kg");
    assert!(
        load().world.clumps.motion.position == w.clumps.motion.position,
        "reproducible"
    );
    // an unknown curve names the choices
    let bad = text.replace("arema_24", "arema_99");
    let e = LoadedScene::load(SceneSource::from_text("fill.toml", &bad, &dir), &[])
        .unwrap()
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("fills[0].gradation.name = \"arema_99\"") && e.contains("arema_24"),
        "{e}"
    );
}

/// A stone fills about a fifth of its bounding ball, so that a fill whose
/// stones take 0.2 of the box could not be placed ball by ball: its equal
/// balls would need more of the box than any packing of equal balls gives
/// (0.74). Placed member by member, it is.
#[test]
fn a_clump_fill_is_checked_member_by_member_so_it_packs_past_its_bounding_balls() {
    let fill = r#"shape = "clump"
stones = ["../stones/s01.stl"]
scale = 0.001
min_radius_ratio = 0.4
smoothness = 120.0
region = { kind = "box", min = [0.0, 0.0, 0.0], max = [0.3, 0.3, 0.3] }
gradation = { kind = "fixed", diameter = 0.0352 }
solid_fraction = 0.2"#;
    let text = format!(
        "{}\n[[fills]]\nmaterial = \"basalt\"\n{fill}\n",
        HEAD.replace("PERIODIC", "false, false, false")
    );
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes");
    let w = LoadedScene::load(SceneSource::from_text("fill.toml", &text, &dir), &[])
        .unwrap()
        .build()
        .unwrap()
        .world;
    let stones: f64 = (0..w.clumps.len()).map(|k| w.clumps.mass[k]).sum::<f64>() / 2750.0;
    assert!(stones >= 0.2 * 0.027, "stone volume {stones} m³");
    let bounds: f64 = (0..w.clumps.len())
        .map(|k| {
            let c = w.clumps.motion.position[k];
            let reach = (0..w.spheres.len())
                .filter(|&i| w.clumps.owner[i] == k as u32)
                .map(|i| (w.spheres.position[i] - c).length() + w.spheres.radius[i])
                .fold(0.0, f64::max);
            4.0 / 3.0 * std::f64::consts::PI * reach.powi(3)
        })
        .sum();
    assert!(
        bounds > 0.75 * 0.027,
        "the bounding balls take {bounds} m³ of the box's 0.027"
    );
    assert!(worst_overlap(&w) <= 1e-9, "overlap {}", worst_overlap(&w));
    let inside = (0..w.spheres.len()).all(|i| {
        let (p, r) = (w.spheres.position[i], w.spheres.radius[i]);
        (0..3).all(|a| p[a] - r >= -1e-12 && p[a] + r <= 0.3 + 1e-12)
    });
    assert!(inside, "a member reaches outside the region");
}
