//! `[output] frames_every`: a run's PNG frames, drawn headless by the
//! renderer as the run passes each multiple of the interval (the run is
//! paced to stop there), into `OUT/frames/frame_STEP.png`.

use std::path::PathBuf;

use ballast::dem::World;
use ballast::run::estimate::Estimate;
use ballast::run::history::Marks;
use ballast::run::Progress;
use ballast::view::{default_particle_scale, Camera, Frame, FrameOptions, FrameStyle};
use glam::DVec3;

use crate::render::offscreen::Offscreen;

/// Another run's progress, plus the frames.
pub struct FrameWriter<'a> {
    inner: &'a mut dyn Progress,
    offscreen: Offscreen,
    every: u64,
    style: FrameStyle,
    folder: PathBuf,
    /// Set at the first frame, so the whole sequence is seen from one place.
    camera: Option<Camera>,
    /// Positions at the first frame (displacement colouring).
    reference: Vec<DVec3>,
    last: Option<u64>,
    /// Step of the last update.
    step: u64,
    /// Frames written.
    pub written: usize,
    /// The first failure; frames stop there, the run goes on.
    pub problem: Option<String>,
}

impl<'a> FrameWriter<'a> {
    /// Frames every `every` steps into `folder`, then `inner`'s report.
    pub fn new(
        inner: &'a mut dyn Progress,
        every: u64,
        style: FrameStyle,
        folder: PathBuf,
    ) -> Result<Self, String> {
        let offscreen = Offscreen::new().map_err(|e| format!("output.frames_every: {e}"))?;
        std::fs::create_dir_all(&folder)
            .map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
        Ok(FrameWriter {
            inner,
            offscreen,
            every,
            style,
            folder,
            camera: None,
            reference: Vec::new(),
            last: None,
            step: 0,
            written: 0,
            problem: None,
        })
    }

    fn write(&mut self, world: &World) -> Result<(), String> {
        if self.reference.is_empty() {
            self.reference = world.spheres.position.clone();
        }
        let options = FrameOptions {
            colour_by: self.style.colour_by,
            chains: self.style.chains,
            particle_scale: default_particle_scale(self.style.chains.is_some()),
            cut: None,
            reference: Some(&self.reference),
            clumps: self.style.clumps,
        };
        let frame = Frame::of_world(world, &options).map_err(|e| e.to_string())?;
        let view = self.style.view;
        let camera = *self
            .camera
            .get_or_insert_with(|| Camera::framing(frame.bounds.0, frame.bounds.1, view));
        let image = self.offscreen.draw(&frame, &camera, self.style.size)?;
        let path = self.folder.join(format!("frame_{:010}.png", world.steps()));
        image
            .save_with_format(&path, image::ImageFormat::Png)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        self.written += 1;
        Ok(())
    }
}

impl Progress for FrameWriter<'_> {
    fn update(&mut self, world: &World, marks: &Marks, end_step: Option<u64>, label: &str) {
        let step = world.steps();
        self.step = step;
        if self.problem.is_none() && step.is_multiple_of(self.every) && self.last != Some(step) {
            self.last = Some(step);
            if let Err(e) = self.write(world) {
                self.problem = Some(e);
            }
        }
        self.inner.update(world, marks, end_step, label);
    }

    fn allowance(&mut self) -> u64 {
        let to_frame = self.every - self.step % self.every;
        self.inner.allowance().min(to_frame)
    }

    fn criteria(&mut self, unmet: &[String]) {
        self.inner.criteria(unmet);
    }

    fn wants_estimate(&self) -> bool {
        self.inner.wants_estimate()
    }

    fn estimate(&mut self, estimate: &Estimate) {
        self.inner.estimate(estimate);
    }

    fn finish(&mut self) {
        self.inner.finish();
    }
}
