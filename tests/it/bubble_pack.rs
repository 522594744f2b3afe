//! Bubble-packed templates: the first sphere is the largest inscribed one,
//! every sphere stays inside, and volume and surface errors shrink as the
//! detail controls ask for more (the convergence the clump issue asks for).

use crate::common::box_soup;
use ballast::dem::clump::{bubble_pack, PackError, PackSpec, Solid};
use ballast::io::stl::read_placed;
use glam::{DQuat, DVec3};

fn stone(file: &str) -> Solid {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/stones")
        .join(file);
    let soup = read_placed(
        &std::fs::read(path).unwrap(),
        1e-3,
        DQuat::IDENTITY,
        DVec3::ZERO,
    )
    .unwrap();
    Solid::from_soup(&soup, 1e-12).unwrap()
}

#[test]
fn volume_and_surface_errors_shrink_with_detail() {
    let solid = stone("s10.stl");
    let mut last: Option<(f64, f64, usize)> = None;
    for (ratio, smoothness) in [(0.6, 60.0), (0.4, 120.0), (0.25, 160.0)] {
        let p = bubble_pack(
            &solid,
            PackSpec {
                min_radius_ratio: ratio,
                smoothness,
            },
        )
        .unwrap();
        let r = p.report;
        eprintln!("ratio {ratio} smoothness {smoothness}: {r:?}");
        assert!(r.spheres >= 1 && r.volume_error >= 0.0 && r.volume_error < 1.0);
        if let Some((volume, surface, count)) = last {
            assert!(
                r.volume_error < volume,
                "volume error {} after {volume}",
                r.volume_error
            );
            assert!(
                r.surface_error_mean < surface,
                "surface error {} after {surface}",
                r.surface_error_mean
            );
            assert!(r.spheres > count);
        }
        last = Some((r.volume_error, r.surface_error_mean, r.spheres));
    }
    // deepest-first placement (PFC's bubble pack) filled 77 % here
    let (volume, _, _) = last.unwrap();
    assert!(
        volume < 0.15,
        "the detailed template fills {:.0} % of the stone",
        100.0 * (1.0 - volume)
    );
}

#[test]
fn the_study_template_fills_most_of_its_stone() {
    // the shape study's detail on its identical stone: deepest-first
    // placement filled 70 % with 32 spheres
    let p = bubble_pack(
        &stone("s01.stl"),
        PackSpec {
            min_radius_ratio: 0.4,
            smoothness: 120.0,
        },
    )
    .unwrap();
    let r = p.report;
    assert!(
        r.volume_error < 0.23 && r.spheres <= 40,
        "{} spheres fill {:.1} %",
        r.spheres,
        100.0 * (1.0 - r.volume_error)
    );
}

#[test]
fn spheres_are_inscribed_and_the_first_is_the_largest() {
    // a 40 × 20 × 20 box: the largest inscribed sphere has radius 10
    let c = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    let (a, b) = (c(0.0, 0.0, 0.0), c(40.0, 20.0, 20.0));
    let soup = box_soup(a, b);
    let solid = Solid::from_soup(&soup, 1e-9).unwrap();
    let p = bubble_pack(
        &solid,
        PackSpec {
            min_radius_ratio: 0.5,
            smoothness: 90.0,
        },
    )
    .unwrap();
    let h = p.report.voxel;
    assert!(
        (p.spheres[0].1 - 10.0).abs() <= h,
        "{:?} (voxel {h})",
        p.spheres[0]
    );
    let centroid = c(20.0, 10.0, 10.0);
    for (offset, r) in &p.spheres {
        let x = centroid + *offset;
        let clearance = (x - a).min(b - x).min_element();
        assert!(*r <= clearance + 1e-9, "sphere at {x} radius {r} pokes out");
    }
    assert!(matches!(
        bubble_pack(
            &solid,
            PackSpec {
                min_radius_ratio: 0.0,
                smoothness: 90.0
            }
        ),
        Err(PackError::Ratio(_))
    ));
    assert!(matches!(
        bubble_pack(
            &solid,
            PackSpec {
                min_radius_ratio: 0.5,
                smoothness: 180.0
            }
        ),
        Err(PackError::Smoothness(_))
    ));
}
