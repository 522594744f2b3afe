//! Size distributions of fills: one diameter, Gaussian bands by count (the
//! thesis' assorted spheres), or a sieve curve met by mass.
//!
//! Sizes are drawn band by band, always into the band furthest below its share
//! so far, so any prefix of the drawn sequence matches the requested shares to
//! within one body: a fill of 200 bodies meets its curve as well as one of 20 000.

use rand::Rng;
use rand_distr::{Distribution, Normal};

use super::check::{positive, Checked};
use super::error::Invalid;
use super::key::KeyPath;
use super::model::GradationSpec;

/// A band of diameters and how a diameter is drawn inside it.
#[derive(Debug, Clone, PartialEq)]
struct Band {
    min: f64,
    max: f64,
    share: f64,
    shape: Within,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Within {
    /// Normal centred in the band, σ = width / 4, redrawn until inside.
    Gaussian,
    /// Uniform in diameter.
    Uniform,
}

/// Whether band shares count bodies or their mass.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ShareOf {
    Count,
    Mass,
}

/// A checked size distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct Gradation {
    bands: Vec<Band>,
    share_of: ShareOf,
}

impl Gradation {
    /// Checks a scene's gradation table.
    pub fn from_spec(key: KeyPath, spec: &GradationSpec) -> Checked<Self> {
        match spec {
            GradationSpec::Fixed { diameter } => {
                let d = positive(key.key("diameter"), *diameter, "m")?;
                Ok(Gradation {
                    bands: vec![Band {
                        min: d,
                        max: d,
                        share: 1.0,
                        shape: Within::Uniform,
                    }],
                    share_of: ShareOf::Count,
                })
            }
            GradationSpec::Gaussian { bands } => {
                if bands.is_empty() {
                    return Err(Invalid::at(key.key("bands"), "allowed: at least one band"));
                }
                let mut out = Vec::new();
                for (i, b) in bands.iter().enumerate() {
                    let at = key.key("bands").index(i);
                    let min = positive(at.key("min"), b.min, "m")?;
                    if !(b.max >= min && b.max.is_finite()) {
                        return Err(Invalid::new(
                            at.key("max"),
                            b.max,
                            format!("allowed: >= min ({min} m)"),
                        ));
                    }
                    if !(b.fraction > 0.0 && b.fraction <= 1.0) {
                        return Err(Invalid::new(
                            at.key("fraction"),
                            b.fraction,
                            "allowed: 0 < fraction <= 1",
                        ));
                    }
                    out.push(Band {
                        min,
                        max: b.max,
                        share: b.fraction,
                        shape: Within::Gaussian,
                    });
                }
                let sum: f64 = out.iter().map(|b| b.share).sum();
                if (sum - 1.0).abs() > 1e-9 {
                    return Err(Invalid::new(
                        key.key("bands"),
                        sum,
                        "the band fractions must sum to 1",
                    ));
                }
                Ok(Gradation {
                    bands: out,
                    share_of: ShareOf::Count,
                })
            }
            GradationSpec::Sieve { sizes, passing } => sieve(key, sizes, passing),
            GradationSpec::Curve { name } => {
                let (sizes, passing) = named_curve(name)
                    .map_err(|e| Invalid::new(key.key("name"), format!("\"{name}\""), e))?;
                sieve(key, &sizes, &passing)
            }
        }
    }

    /// A fresh sequence of diameters.
    pub fn sampler(&self) -> Sampler<'_> {
        Sampler {
            gradation: self,
            drawn: vec![0.0; self.bands.len()],
            total: 0.0,
        }
    }
}

/// The named curves, as data.
const CURVES: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/gradations.toml"
));

/// Sieve sizes (m) and the middle of each band (%) of curve `name`.
pub fn named_curve(name: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let table: toml::Table = CURVES
        .parse()
        .map_err(|e| format!("assets/gradations.toml: {e}"))?;
    let names: Vec<&str> = table.keys().map(String::as_str).collect();
    let curve = table
        .get(name)
        .ok_or_else(|| format!("unknown curve; allowed: {}", names.join(", ")))?;
    let list = |k: &str| -> Result<Vec<f64>, String> {
        curve
            .get(k)
            .and_then(|v| v.as_array())
            .map(|a| a.iter().filter_map(|x| x.as_float()).collect())
            .ok_or_else(|| format!("assets/gradations.toml: [{name}] lacks {k}"))
    };
    let (sizes, low, high) = (list("sizes_mm")?, list("low")?, list("high")?);
    let mid = low.iter().zip(&high).map(|(l, h)| 0.5 * (l + h)).collect();
    Ok((sizes.iter().map(|s| s * 1e-3).collect(), mid))
}

fn sieve(key: KeyPath, sizes: &[f64], passing: &[f64]) -> Checked<Gradation> {
    if sizes.len() < 2 || sizes.len() != passing.len() {
        return Err(Invalid::at(
            key,
            format!(
                "sizes ({}) and passing ({}) need the same length, at least 2",
                sizes.len(),
                passing.len()
            ),
        ));
    }
    for (i, w) in sizes.windows(2).enumerate() {
        positive(key.key("sizes").index(i), w[0], "m")?;
        if !(w[1] > w[0] && w[1].is_finite()) {
            return Err(Invalid::new(
                key.key("sizes").index(i + 1),
                w[1],
                "allowed: sizes strictly increasing",
            ));
        }
    }
    if passing[0] != 0.0 {
        return Err(Invalid::new(
            key.key("passing").index(0),
            passing[0],
            "the smallest sieve must pass 0 % (add a smaller sieve that passes nothing)",
        ));
    }
    if *passing.last().unwrap_or(&0.0) != 100.0 {
        return Err(Invalid::new(
            key.key("passing").index(passing.len() - 1),
            passing[passing.len() - 1],
            "the largest sieve must pass 100 %",
        ));
    }
    let mut bands = Vec::new();
    for i in 1..sizes.len() {
        let share = (passing[i] - passing[i - 1]) / 100.0;
        if share < 0.0 || share.is_nan() {
            return Err(Invalid::new(
                key.key("passing").index(i),
                passing[i],
                "allowed: percent passing non-decreasing",
            ));
        }
        if share > 0.0 {
            bands.push(Band {
                min: sizes[i - 1],
                max: sizes[i],
                share,
                shape: Within::Uniform,
            });
        }
    }
    Ok(Gradation {
        bands,
        share_of: ShareOf::Mass,
    })
}

/// Draws diameters so that the running shares follow the gradation.
#[derive(Debug)]
pub struct Sampler<'a> {
    gradation: &'a Gradation,
    drawn: Vec<f64>,
    total: f64,
}

impl Sampler<'_> {
    /// Next size, m, for a body whose mass goes as `relative_volume` × that of
    /// a sphere of this diameter (1 for spheres; a stone's V / (π/6 s³) for
    /// stones scaled to sieve size s), so that mass shares count real masses.
    pub fn next(&mut self, rng: &mut impl Rng, relative_volume: f64) -> f64 {
        let g = self.gradation;
        let deficit = |i: usize| {
            let have = if self.total > 0.0 {
                self.drawn[i] / self.total
            } else {
                0.0
            };
            g.bands[i].share - have
        };
        let mut pick = 0;
        for i in 1..g.bands.len() {
            if deficit(i) > deficit(pick) {
                pick = i;
            }
        }
        let band = &g.bands[pick];
        let d = draw(band, rng);
        let amount = match g.share_of {
            ShareOf::Count => 1.0,
            ShareOf::Mass => relative_volume * d * d * d,
        };
        self.drawn[pick] += amount;
        self.total += amount;
        d
    }
}

fn draw(band: &Band, rng: &mut impl Rng) -> f64 {
    if band.max == band.min {
        return band.min;
    }
    match band.shape {
        Within::Uniform => rng.random_range(band.min..=band.max),
        Within::Gaussian => {
            let normal = Normal::new(0.5 * (band.min + band.max), 0.25 * (band.max - band.min))
                .expect("a positive, finite σ");
            loop {
                let d = normal.sample(rng);
                if (band.min..=band.max).contains(&d) {
                    return d;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn sieve_curve_is_met_by_mass() {
        let spec = GradationSpec::Sieve {
            sizes: vec![0.02, 0.03, 0.04, 0.05],
            passing: vec![0.0, 20.0, 70.0, 100.0],
        };
        let g = Gradation::from_spec(KeyPath::root("g"), &spec).unwrap();
        let mut s = g.sampler();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut mass = [0.0; 3];
        for _ in 0..300 {
            let d = s.next(&mut rng, 1.0);
            let band = [0.03, 0.04, 0.05].iter().position(|&top| d <= top).unwrap();
            mass[band] += d * d * d;
        }
        let total: f64 = mass.iter().sum();
        for (m, want) in mass.iter().zip([0.2, 0.5, 0.3]) {
            // within one body's share of 300
            assert!(
                (m / total - want).abs() < 0.01,
                "{:?}",
                mass.map(|m| m / total)
            );
        }
    }

    #[test]
    fn bad_curves_are_refused() {
        let bad = GradationSpec::Sieve {
            sizes: vec![0.02, 0.03],
            passing: vec![5.0, 100.0],
        };
        let e = Gradation::from_spec(KeyPath::root("g"), &bad).unwrap_err();
        assert_eq!(e.key.to_string(), "g.passing[0]");
        let bands = GradationSpec::Gaussian {
            bands: vec![BandSpec {
                fraction: 0.5,
                min: 0.02,
                max: 0.03,
            }],
        };
        assert!(Gradation::from_spec(KeyPath::root("g"), &bands).is_err());
    }

    use super::super::model::BandSpec;
}
