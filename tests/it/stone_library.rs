//! The committed stone library: regenerated from its seed it is identical;
//! every stone is a closed solid of the size and shape its index states, in
//! the ranges of fresh ballast (`TAMPING.md`).

use ballast::dem::clump::Solid;
use ballast::io::stl::read_placed;
use ballast::stones::{generate, index, measure, stl_bytes};
use glam::{DQuat, DVec3};

fn library() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/stones")
}

fn stored_index() -> toml::Table {
    std::fs::read_to_string(library().join("index.toml"))
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn regenerating_from_the_seed_gives_the_committed_files() {
    let idx = stored_index();
    let seed = idx["seed"].as_integer().unwrap() as u64;
    let count = idx["stones"].as_array().unwrap().len();
    assert!(count >= 24, "{count} stones");
    let stones = generate(seed, count).unwrap();
    for s in &stones {
        let committed = std::fs::read(library().join(&s.file)).unwrap();
        assert!(
            committed == stl_bytes(&s.solid),
            "{} differs from its regeneration",
            s.file
        );
    }
    let text = std::fs::read_to_string(library().join("index.toml")).unwrap();
    assert_eq!(text, index(seed, &stones));
}

#[test]
fn every_stone_is_a_solid_of_ballast_size_and_shape() {
    let idx = stored_index();
    let entries = idx["stones"].as_array().unwrap();
    let mut flat_and_elongated = 0;
    for e in entries {
        let file = e["file"].as_str().unwrap();
        let bytes = std::fs::read(library().join(file)).unwrap();
        // read in metres, as a scene would (STL in mm, scale 0.001)
        let soup = read_placed(&bytes, 1e-3, DQuat::IDENTITY, DVec3::ZERO).unwrap();
        let solid = Solid::from_soup(&soup, 1e-12).unwrap_or_else(|err| panic!("{file}: {err}"));
        let shape = measure(&solid);
        let get = |k: &str| e[k].as_float().unwrap();
        let near = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-9 * b.abs(),
                "{file} {what}: file {a}, index {b}"
            )
        };
        near(shape.volume, get("volume"), "volume");
        near(shape.sieve_size, get("sieve_size"), "sieve size");
        near(shape.long, get("long"), "long axis");
        assert!(
            (0.020..=0.065).contains(&shape.sieve_size),
            "{file}: {}",
            shape.sieve_size
        );
        assert!(
            (0.595..=0.805).contains(&shape.elongation()),
            "{file}: I/L {}",
            shape.elongation()
        );
        assert!(
            (0.495..=0.705).contains(&shape.flatness()),
            "{file}: S/I {}",
            shape.flatness()
        );
        if shape.long / shape.short > 3.0 {
            flat_and_elongated += 1;
        }
    }
    assert!(
        flat_and_elongated as f64 <= 0.05 * entries.len() as f64,
        "{flat_and_elongated} flat and elongated"
    );
}
