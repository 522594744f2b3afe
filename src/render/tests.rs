//! Snapshots of the renderer on the software adapter: a tiny deterministic
//! scene, plain, with force chains and with a section plane, and four
//! stones drawn as their surfaces (coloured by speed), each compared
//! with its stored image in `tests/snapshots/` (egui_kittest's comparison:
//! per-pixel colour distance threshold, a few pixels allowed to differ for
//! rasteriser rounding). `UPDATE_SNAPSHOTS=1` rewrites them.

use ballast::dem::*;
use ballast::view::{Camera, ColourBy, Cut, Frame, FrameOptions, NamedView, CHAIN_PARTICLE_SCALE};
use egui_kittest::SnapshotOptions;
use glam::DVec3;

use super::offscreen::Offscreen;

/// Frame size, pixels.
const SIZE: (u32, u32) = (200, 150);
/// Pixels allowed to differ beyond the threshold (1 % of the frame).
const FAILED_PIXELS: usize = 300;

/// A 3 × 3 × 3 stack of just-touching 20 mm spheres on a floor, settled
/// until its contacts carry gravity's load.
fn stack() -> World {
    let mut b = WorldBuilder::new(WorldConfig {
        domain: Domain::new(DVec3::splat(-0.1), DVec3::splat(0.2)),
        ..WorldConfig::default()
    });
    let rock = b.material(Material {
        name: "rock".into(),
        density: 2700.0,
        youngs_modulus: 1e8,
        poisson: 0.25,
    });
    b.interaction(rock, rock, Interaction::hertz(0.5, 0.3));
    for i in 0..27 {
        let (x, y, z) = (i % 3, (i / 3) % 3, i / 9);
        let p =
            DVec3::new(x as f64, y as f64, z as f64) * 0.019_999 + DVec3::new(0.0, 0.0, 0.009_999);
        b.sphere(SphereSpec::at_rest(0.01, rock, p));
    }
    b.wall(Wall::new(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        rock,
    ));
    let mut w = b.build().unwrap();
    w.run(3000).unwrap();
    w
}

/// Draws `world` as `options` and `view` ask and compares with `name`.
fn check(world: &World, options: &FrameOptions, view: NamedView, name: &str) {
    let frame = Frame::of_world(world, options).unwrap();
    let camera = Camera::framing(frame.bounds.0, frame.bounds.1, view);
    let mut offscreen = Offscreen::new().expect("a software adapter (mesa-vulkan-drivers)");
    let rgb = offscreen.draw(&frame, &camera, SIZE).unwrap();
    let rgba = image::DynamicImage::ImageRgb8(rgb).to_rgba8();
    egui_kittest::image_snapshot_options(
        &rgba,
        name,
        &SnapshotOptions::new().max_failed_pixels(FAILED_PIXELS),
    );
}

#[test]
fn viewport_of_a_sphere_stack() {
    let w = stack();
    let options = FrameOptions {
        particle_scale: 1.0,
        ..Default::default()
    };
    check(&w, &options, NamedView::Iso, "viewport_stack");
}

#[test]
fn viewport_with_force_chains() {
    let w = stack();
    let options = FrameOptions {
        chains: Some(0.0),
        particle_scale: CHAIN_PARTICLE_SCALE,
        ..Default::default()
    };
    check(&w, &options, NamedView::Side, "viewport_chains");
}

#[test]
fn viewport_with_a_section_plane_coloured_by_contacts() {
    let w = stack();
    let options = FrameOptions {
        colour_by: ColourBy::Contacts,
        particle_scale: 1.0,
        cut: Some(Cut {
            point: DVec3::new(0.02, 0.0, 0.0),
            normal: DVec3::X,
        }),
        ..Default::default()
    };
    check(&w, &options, NamedView::Section, "viewport_cut");
}

#[test]
fn viewport_of_stones_drawn_as_their_surfaces() {
    let loaded = ballast::scene::LoadedScene::load(
        ballast::scene::SceneSource::example("stones_drop").unwrap(),
        &[],
    )
    .unwrap();
    let w = loaded.build().unwrap().world;
    let options = FrameOptions {
        colour_by: ColourBy::Velocity,
        particle_scale: 1.0,
        ..Default::default()
    };
    check(&w, &options, NamedView::Iso, "viewport_stones");
}
