//! `ballast bench --render`: the renderer's cost on the benchmark's 10 000
//! spheres, off-screen at 1280×720 (draw, read back, legend), spheres alone
//! and with every load path, then on 4300 stones (the shape study's count)
//! drawn as their surfaces and as their member spheres, median of the repeats.

use std::process::ExitCode;
use std::time::Instant;

use ballast::dem::World;
use ballast::scene::{LoadedScene, SceneSource};
use ballast::view::{Camera, ClumpLook, Frame, FrameOptions, NamedView, CHAIN_PARTICLE_SCALE};

use crate::render::offscreen::Offscreen;

/// Frame size of the benchmark, pixels.
const SIZE: (u32, u32) = (1280, 720);

/// Settles the packing `settle_steps`, then times `repeats` frames of each kind.
pub fn run(settle_steps: u64, repeats: usize) -> ExitCode {
    match measure(settle_steps, repeats.max(1)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn measure(settle_steps: u64, repeats: usize) -> Result<(), String> {
    let mut world = ballast::bench::dense_packing(1);
    eprintln!(
        "settling {} spheres for {settle_steps} steps…",
        world.spheres.len()
    );
    world.run(settle_steps).map_err(|e| e.to_string())?;
    let mut offscreen = Offscreen::new().map_err(|e| e.to_string())?;
    println!(
        "off-screen {}×{}, {} spheres, {} contacts, {} (median of {repeats}):",
        SIZE.0,
        SIZE.1,
        world.spheres.len(),
        world.contact_count(),
        offscreen.adapter()
    );
    let spheres = [
        (
            "spheres",
            FrameOptions {
                particle_scale: 1.0,
                ..Default::default()
            },
        ),
        (
            "spheres + all load paths",
            FrameOptions {
                chains: Some(0.0),
                particle_scale: CHAIN_PARTICLE_SCALE,
                ..Default::default()
            },
        ),
    ];
    for (name, options) in spheres {
        time_frames(&world, name, &options, &mut offscreen, repeats)?;
    }
    let stones = shape_study_stones()?;
    println!("{} stones in a 1.5 × 1.5 × 2.4 m box:", stones.clumps.len());
    for look in ClumpLook::ALL {
        let options = FrameOptions {
            clumps: look,
            ..Default::default()
        };
        let name = format!("stones as {look}");
        time_frames(&stones, &name, &options, &mut offscreen, repeats)?;
    }
    Ok(())
}

/// The shape study's count of stones, placed by the `assorted_stones`
/// example's fill in a box large enough for them (not settled: the frame
/// costs the same).
fn shape_study_stones() -> Result<World, String> {
    let box_max = "[1.5, 1.5, 2.4]";
    let sets = [
        format!("domain.max={box_max}"),
        format!("fills[0].region.max={box_max}"),
        format!("walls[0].max={box_max}"),
        "fills[0].count=4300".to_string(),
    ];
    let source = SceneSource::example("assorted_stones").map_err(|e| e.to_string())?;
    let loaded = LoadedScene::load(source, &sets).map_err(|e| e.to_string())?;
    Ok(loaded.build().map_err(|e| e.to_string())?.world)
}

/// Times `repeats` frames of `world` drawn as `options` say and prints the median.
fn time_frames(
    world: &World,
    name: &str,
    options: &FrameOptions,
    offscreen: &mut Offscreen,
    repeats: usize,
) -> Result<(), String> {
    let start = Instant::now();
    let frame = Frame::of_world(world, options).map_err(|e| e.to_string())?;
    let build = start.elapsed().as_secs_f64();
    let camera = Camera::framing(frame.bounds.0, frame.bounds.1, NamedView::Iso);
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let start = Instant::now();
        offscreen.draw(&frame, &camera, SIZE)?;
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    println!(
        "  {name:<26} {:7.1} ms a frame ({} spheres, {} stones, {} segments; \
         building the frame {:.1} ms)",
        1e3 * times[times.len() / 2],
        frame.spheres.len(),
        frame.stones.instances.len(),
        frame.segments.len(),
        1e3 * build
    );
    Ok(())
}
