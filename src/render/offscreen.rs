//! Headless frames: the renderer into an off-screen target, read back,
//! the legend drawn on, written as PNG.

use ballast::view::{Camera, Frame};

use super::gpu::{Gpu, GpuError};
use super::target::Target;
use super::{legend, Renderer};

/// A device, the renderer, and a target kept while frames keep their size.
pub struct Offscreen {
    gpu: Gpu,
    renderer: Renderer,
    target: Option<Target>,
}

impl Offscreen {
    /// Opens a headless device and compiles the renderer.
    pub fn new() -> Result<Self, GpuError> {
        let gpu = Gpu::headless()?;
        let renderer = Renderer::new(&gpu.device);
        Ok(Offscreen {
            gpu,
            renderer,
            target: None,
        })
    }

    /// The adapter's name and backend, for reports.
    pub fn adapter(&self) -> String {
        format!("{} ({:?})", self.gpu.adapter.name, self.gpu.adapter.backend)
    }

    /// `frame` seen by `camera` at `size` pixels, with its legend, as RGB8.
    pub fn draw(
        &mut self,
        frame: &Frame,
        camera: &Camera,
        size: (u32, u32),
    ) -> Result<image::RgbImage, String> {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        if self.target.as_ref().is_none_or(|t| t.size != size) {
            self.target = Some(Target::new(device, size.0, size.1));
        }
        let target = self.target.as_ref().expect("made above");
        self.renderer
            .prepare(device, queue, frame, camera, target.aspect());
        self.renderer
            .render(device, queue, &target.colour_view, &target.depth_view);
        let rgba = target.read_rgba(device, queue)?;
        let mut rgb: Vec<u8> = rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        legend::draw(&mut rgb, target.size, frame)?;
        image::RgbImage::from_raw(target.size.0, target.size.1, rgb)
            .ok_or_else(|| "the frame's pixels do not fill its size".to_string())
    }
}
