//! What a run records of a scene: its measurement spheres and the style of
//! its frames.

use crate::measure::MeasureSphere;
use crate::scene::check::{self, finite, positive, Checked};
use crate::scene::error::Invalid;
use crate::scene::key::KeyPath;
use crate::scene::model::{MeasureSpec, Scene};

/// What a run of `scene` records besides the world: its measurement spheres
/// (a tamping scene without `[[measure]]` measures under the sleeper), once
/// `[output]` is checked. A resumed run needs only this, not a new world.
pub fn recording(scene: &Scene) -> Checked<Vec<MeasureSphere>> {
    frame_style(&scene.output.frames)?;
    match &scene.tamping {
        Some(spec) if scene.measure.is_empty() => Ok(crate::scene::tamping::default_measures(spec)),
        _ => scene
            .measure
            .iter()
            .enumerate()
            .map(|(i, m)| measure(KeyPath::root("measure").index(i), m))
            .collect(),
    }
}

pub(super) fn measure(key: KeyPath, spec: &MeasureSpec) -> Checked<MeasureSphere> {
    Ok(MeasureSphere {
        center: finite(key.key("center"), spec.center)?,
        radius: positive(key.key("radius"), spec.radius, "m")?,
    })
}

/// `[output.frames]`, checked.
pub fn frame_style(spec: &crate::scene::model::FramesSpec) -> Checked<crate::view::FrameStyle> {
    let key = KeyPath::root("output").key("frames");
    let view = spec
        .view
        .parse()
        .map_err(|e: String| Invalid::new(key.key("view"), &spec.view, e))?;
    let colour_by = spec
        .colour_by
        .parse()
        .map_err(|e: String| Invalid::new(key.key("colour_by"), &spec.colour_by, e))?;
    let [w, h] = spec.size;
    if !crate::view::frame_size_allowed(w, h) {
        return Err(Invalid::new(
            key.key("size"),
            format!("[{w}, {h}]"),
            format!(
                "allowed: [width, height], {}",
                crate::view::frame_sides_text()
            ),
        ));
    }
    if let Some(share) = spec.chains {
        check::within(key.key("chains"), share, 0.0, 1.0, "")?;
    }
    let clumps = spec
        .clumps
        .parse()
        .map_err(|e: String| Invalid::new(key.key("clumps"), &spec.clumps, e))?;
    Ok(crate::view::FrameStyle {
        view,
        size: (w, h),
        colour_by,
        chains: spec.chains,
        clumps,
    })
}
