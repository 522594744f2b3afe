//! The 3-D viewport: the renderer draws into a texture egui shows as an
//! image; dragging orbits (left) or pans (right, middle), scrolling zooms.

use ballast::view::{Camera, Frame, NamedView};
use eframe::egui;
use eframe::egui_wgpu::RenderState;
use eframe::wgpu;

use crate::render::target::Target;
use crate::render::Renderer;

/// Radians of orbit per point dragged.
const ORBIT_PER_POINT: f32 = 0.008;
/// Zoom factor per point scrolled.
const ZOOM_PER_POINT: f32 = 0.998;

/// The viewport's GPU side and camera.
pub struct Viewport {
    renderer: Renderer,
    target: Option<Target>,
    texture: Option<egui::TextureId>,
    /// The camera (orbit, pan, zoom, or a named view).
    pub camera: Option<Camera>,
}

impl Viewport {
    /// Compiles the renderer on the app's device.
    pub fn new(render_state: &RenderState) -> Self {
        Viewport {
            renderer: Renderer::new(&render_state.device),
            target: None,
            texture: None,
            camera: None,
        }
    }

    /// Frames the scene in `view`.
    pub fn look(&mut self, frame: &Frame, view: NamedView) {
        self.camera = Some(Camera::framing(frame.bounds.0, frame.bounds.1, view));
    }

    /// The viewport's target, for recording what it shows.
    pub fn target(&self) -> Option<&Target> {
        self.target.as_ref()
    }

    /// Draws `frame` into the space left in `ui` and handles the camera.
    pub fn show(&mut self, ui: &mut egui::Ui, render_state: &RenderState, frame: &Frame) {
        let size = ui.available_size().max(egui::vec2(16.0, 16.0));
        let ppp = ui.ctx().pixels_per_point();
        let pixels = ((size.x * ppp).round() as u32, (size.y * ppp).round() as u32);
        let (device, queue) = (&render_state.device, &render_state.queue);
        if self.target.as_ref().is_none_or(|t| t.size != pixels) {
            let target = Target::new(device, pixels.0, pixels.1);
            let mut egui_renderer = render_state.renderer.write();
            match self.texture {
                Some(id) => egui_renderer.update_egui_texture_from_wgpu_texture(
                    device,
                    &target.colour_view,
                    wgpu::FilterMode::Linear,
                    id,
                ),
                None => {
                    self.texture = Some(egui_renderer.register_native_texture(
                        device,
                        &target.colour_view,
                        wgpu::FilterMode::Linear,
                    ))
                }
            }
            self.target = Some(target);
        }
        // the first frame with something in it sets the camera
        let empty = frame.spheres.is_empty() && frame.triangles.is_empty();
        if self.camera.is_none() && !empty {
            self.look(frame, NamedView::Iso);
        }
        let mut fallback = Camera::framing(frame.bounds.0, frame.bounds.1, NamedView::Iso);
        let camera = self.camera.as_mut().unwrap_or(&mut fallback);
        let target = self.target.as_ref().expect("made above");
        self.renderer
            .prepare(device, queue, frame, camera, target.aspect());
        self.renderer
            .render(device, queue, &target.colour_view, &target.depth_view);
        let id = self.texture.expect("registered above");
        let response = ui.add(
            egui::Image::new(egui::load::SizedTexture::new(id, size))
                .sense(egui::Sense::click_and_drag()),
        );
        let drag = response.drag_delta();
        if response.dragged_by(egui::PointerButton::Primary) {
            camera.orbit(-drag.x * ORBIT_PER_POINT, drag.y * ORBIT_PER_POINT);
        } else if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
        {
            camera.pan(drag.x / size.y, drag.y / size.y);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                camera.zoom(ZOOM_PER_POINT.powf(scroll));
            }
        }
    }
}
