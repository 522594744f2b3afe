//! The stone library: seeded angular ballast stones written as STL files with
//! an index of their sizes and shapes (`ballast stones` regenerates it).

pub mod measure;
pub mod shape;

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::dem::clump::{Solid, SolidError};
use crate::io::csv::number;
pub use measure::{measure, StoneShape};

use shape::{stone, ShapeSpec};

/// Smallest and largest sieve size of the library, mm.
pub const SIZE_RANGE_MM: (f64, f64) = (22.4, 60.0);

/// One generated stone.
#[derive(Debug, Clone)]
pub struct Stone {
    /// File name, `sNN.stl`.
    pub file: String,
    /// The mesh in millimetres, as stored (f32 coordinates).
    pub solid: Solid,
    /// Its size and shape, millimetres.
    pub shape: StoneShape,
}

/// Generates `count` stones from `seed`, sieve sizes spread geometrically over
/// [`SIZE_RANGE_MM`], elongation drawn in [0.6, 0.8] and flatness in [0.5, 0.7]
/// (fresh ballast, `TAMPING.md`), 6 to 12 fracture planes each.
pub fn generate(seed: u64, count: usize) -> Result<Vec<Stone>, SolidError> {
    let mut stones = Vec::with_capacity(count);
    for k in 0..count {
        let mut rng =
            ChaCha8Rng::seed_from_u64(seed.wrapping_mul(1_000_003).wrapping_add(k as u64));
        let spec = ShapeSpec {
            elongation: rng.random_range(0.6..0.8),
            flatness: rng.random_range(0.5..0.7),
            fractures: rng.random_range(6..=12),
        };
        let mut mesh = stone(spec, &mut rng);
        // fractures change the axis ratios: stretch along the principal axes
        // until the measured ratios are the ones drawn
        for _ in 0..4 {
            let solid = Solid::from_soup(&soup(&mesh.vertices, &mesh.triangles), 1e-12)?;
            let (shape, m) = (measure(&solid), solid.mass_properties());
            let stretch = [
                1.0,
                spec.elongation / shape.elongation(),
                spec.flatness * spec.elongation / (shape.flatness() * shape.elongation()),
            ];
            let axes = [m.axes * DVec3::X, m.axes * DVec3::Y, m.axes * DVec3::Z];
            for v in &mut mesh.vertices {
                let d = *v - m.centroid;
                *v = m.centroid
                    + axes
                        .iter()
                        .zip(stretch)
                        .map(|(a, s)| *a * d.dot(*a) * s)
                        .sum::<DVec3>();
            }
        }
        let (lo, hi) = SIZE_RANGE_MM;
        let target = lo * (hi / lo).powf(k as f64 / (count.max(2) - 1) as f64);
        // scale to the target sieve size, then store as f32, as the STL will
        let unit = Solid::from_soup(&soup(&mesh.vertices, &mesh.triangles), 1e-12)?;
        let scale = target / measure(&unit).sieve_size;
        let stored: Vec<DVec3> = mesh
            .vertices
            .iter()
            .map(|v| (*v * scale).as_vec3().as_dvec3())
            .collect();
        let solid = Solid::from_soup(&soup(&stored, &mesh.triangles), 1e-9)?;
        let shape = measure(&solid);
        stones.push(Stone {
            file: format!("s{:02}.stl", k + 1),
            solid,
            shape,
        });
    }
    Ok(stones)
}

fn soup(vertices: &[DVec3], triangles: &[[u32; 3]]) -> Vec<[DVec3; 3]> {
    triangles
        .iter()
        .map(|t| t.map(|i| vertices[i as usize]))
        .collect()
}

/// Binary STL bytes of a solid (its units unchanged).
pub fn stl_bytes(solid: &Solid) -> Vec<u8> {
    crate::io::stl::soup_bytes(&soup(&solid.vertices, &solid.triangles), 1.0)
}

/// The library index (TOML): how it was made and each stone's size and shape, in metres.
pub fn index(seed: u64, stones: &[Stone]) -> String {
    let mut s = format!(
        "# Ballast stone library: angular stones, STL in millimetres (scale = 0.001).\n\
         # Regenerate with: ballast stones --seed {seed} --count {} --out assets/stones\n\
         # sieve_size: side of the smallest square aperture the stone passes, m.\n\
         # long/intermediate/short: extents along the principal axes, m.\n\n\
         seed = {seed}\n",
        stones.len()
    );
    for st in stones {
        let m = |x: f64| x * 1e-3;
        let sh = &st.shape;
        write!(
            s,
            "\n[[stones]]\nfile = \"{}\"\nsieve_size = {}\nvolume = {}\nlong = {}\nintermediate = {}\nshort = {}\n\
             elongation = {:.4}\nflatness = {:.4}\nsphericity = {:.4}\ntriangles = {}\n",
            st.file,
            number(m(sh.sieve_size)),
            number(sh.volume * 1e-9),
            number(m(sh.long)),
            number(m(sh.intermediate)),
            number(m(sh.short)),
            sh.elongation(),
            sh.flatness(),
            sh.sphericity,
            st.solid.triangles.len()
        )
        .expect("writing to a String");
    }
    s
}

/// Writes the STL files and `index.toml` into `dir`.
pub fn write_library(dir: &Path, seed: u64, stones: &[Stone]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for st in stones {
        std::fs::write(dir.join(&st.file), stl_bytes(&st.solid))?;
    }
    std::fs::write(dir.join("index.toml"), index(seed, stones))
}
