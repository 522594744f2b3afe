//! `ballast render`: one headless frame of a checkpoint or a scene's
//! initial state, through the same renderer as the app's viewport.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use ballast::dem::World;
use ballast::run::checkpoint;
use ballast::scene::{LoadedScene, SceneSource};
use ballast::view::{
    self, default_particle_scale, Camera, ClumpLook, ColourBy, Cut, Frame, FrameOptions, NamedView,
};
use glam::DVec3;

use crate::render::offscreen::Offscreen;

/// Arguments of `ballast render`.
#[derive(Debug, Clone, clap::Args)]
pub struct RenderArgs {
    /// A checkpoint, a scene file (its initial state) or `example:NAME`.
    pub input: String,
    /// Named view: iso, section (along the track), side, top.
    #[arg(long, default_value = "iso")]
    pub view: NamedView,
    /// PNG file to write.
    #[arg(long, default_value = "frame.png")]
    pub out: PathBuf,
    /// Frame size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Shows load paths carrying at least this share of the largest contact
    /// force (0 all, 1 only the strongest; 0.1 when given without a value).
    #[arg(long, num_args = 0..=1, default_missing_value = "0.1")]
    pub chains: Option<f64>,
    /// Colours spheres by material, velocity, displacement, contacts or force.
    #[arg(long, default_value = "material")]
    pub colour_by: ColourBy,
    /// Section plane AXIS=VALUE hiding what lies above VALUE on that axis
    /// (x, y or z, m); -AXIS=VALUE hides what lies below.
    #[arg(long, value_parser = parse_cut, allow_hyphen_values = true)]
    pub cut: Option<Cut>,
    /// Checkpoint of the reference state for --colour-by displacement.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Drawn radius over true radius (default 1, or 0.3 with --chains);
    /// stones shrink by the same factor about their centre of mass.
    #[arg(long)]
    pub particle_scale: Option<f32>,
    /// Clumps as stones (their STL's surface) or as members (the spheres
    /// that model them).
    #[arg(long, default_value = "stones")]
    pub clumps: ClumpLook,
    /// Changes one scene value, KEY.PATH=VALUE (repeatable), for a scene input.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Draws the frame this many times and reports the median time per frame.
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
}

/// Runs `ballast render`, printing errors.
pub fn run(args: &RenderArgs) -> ExitCode {
    match render(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn render(args: &RenderArgs) -> Result<(), String> {
    let (w, h) = args.size;
    if args.repeat == 0 {
        return Err("--repeat 0: allowed: 1 or more draws".into());
    }
    if let Some(s) = args.particle_scale {
        if !(s > 0.0 && s <= 1.0) {
            return Err(format!("--particle-scale {s}: allowed: above 0, at most 1"));
        }
    }
    let world = load_world(&args.input, &args.sets)?;
    let reference = match &args.reference {
        Some(path) => Some(
            checkpoint::read(path)
                .map_err(|e| e.to_string())?
                .world
                .spheres
                .position,
        ),
        None => None,
    };
    let options = FrameOptions {
        colour_by: args.colour_by,
        chains: args.chains,
        particle_scale: args
            .particle_scale
            .unwrap_or(default_particle_scale(args.chains.is_some())),
        cut: args.cut,
        reference: reference.as_deref(),
        clumps: args.clumps,
    };
    let frame = Frame::of_world(&world, &options).map_err(|e| e.to_string())?;
    let camera = Camera::framing(frame.bounds.0, frame.bounds.1, args.view);
    let mut offscreen = Offscreen::new().map_err(|e| e.to_string())?;
    let mut times = Vec::with_capacity(args.repeat);
    let mut image = None;
    for _ in 0..args.repeat {
        let start = Instant::now();
        image = Some(offscreen.draw(&frame, &camera, (w, h))?);
        times.push(start.elapsed().as_secs_f64());
    }
    let image = image.expect("at least one draw");
    write_png(&image, &args.out)?;
    times.sort_by(f64::total_cmp);
    eprintln!(
        "ballast: {} → {} ({w}×{h}, {} spheres, {} stones ({} triangles), {} wall triangles, {} load paths; {}; {:.1} ms a frame, median of {})",
        args.input,
        args.out.display(),
        frame.spheres.len(),
        frame.stones.instances.len(),
        frame.stones.triangles_drawn(),
        frame.triangles.len() / 3,
        frame.segments.len(),
        offscreen.adapter(),
        1e3 * times[times.len() / 2],
        times.len()
    );
    Ok(())
}

/// Writes `image` as PNG.
fn write_png(image: &image::RgbImage, path: &Path) -> Result<(), String> {
    image
        .save_with_format(path, image::ImageFormat::Png)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The world a checkpoint holds, or a scene's (file or `example:NAME`) at step 0.
fn load_world(input: &str, sets: &[String]) -> Result<World, String> {
    let source = if let Some(name) = input.strip_prefix("example:") {
        SceneSource::example(name).map_err(|e| e.to_string())?
    } else {
        let path = Path::new(input);
        if checkpoint::is_checkpoint(path) {
            if !sets.is_empty() {
                return Err("--set changes a scene; a checkpoint's world is drawn as saved".into());
            }
            return Ok(checkpoint::read(path).map_err(|e| e.to_string())?.world);
        }
        SceneSource::from_file(path).map_err(|e| e.to_string())?
    };
    let loaded = LoadedScene::load(source, sets).map_err(|e| e.to_string())?;
    Ok(loaded.build().map_err(|e| e.to_string())?.world)
}

/// `1280x720` → (1280, 720), each side within [`view::FRAME_SIDES`].
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || {
        let sides = view::frame_sides_text();
        format!("'{s}': allowed: WIDTHxHEIGHT, {sides}, e.g. 1280x720")
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !view::frame_size_allowed(w, h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// `y=0.3` → hide y > 0.3; `-z=0.1` → hide z < 0.1.
fn parse_cut(s: &str) -> Result<Cut, String> {
    let bad = || {
        format!("'{s}': allowed: AXIS=VALUE or -AXIS=VALUE, AXIS x, y or z, VALUE in m, e.g. y=0.3")
    };
    let (axis, value) = s.split_once('=').ok_or_else(bad)?;
    let (sign, axis) = match axis.trim().strip_prefix('-') {
        Some(a) => (-1.0, a),
        None => (1.0, axis.trim()),
    };
    let normal = match axis {
        "x" => DVec3::X,
        "y" => DVec3::Y,
        "z" => DVec3::Z,
        _ => return Err(bad()),
    };
    let value: f64 = value.trim().parse().map_err(|_| bad())?;
    if !value.is_finite() {
        return Err(bad());
    }
    Ok(Cut {
        point: normal * value,
        normal: sign * normal,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_cuts_parse_or_say_what_is_allowed() {
        assert_eq!(parse_size("1280x720"), Ok((1280, 720)));
        assert!(parse_size("1280").unwrap_err().contains("WIDTHxHEIGHT"));
        assert!(parse_size("8x8").unwrap_err().contains("16 to 8192"));
        let c = parse_cut("-z=0.25").unwrap();
        assert_eq!((c.point, c.normal), (DVec3::new(0.0, 0.0, 0.25), -DVec3::Z));
        assert!(parse_cut("w=1").unwrap_err().contains("x, y or z"));
        assert!(parse_cut("x=inf").is_err());
    }
}
