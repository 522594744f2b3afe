//! An off-screen colour + depth target and reading its pixels back.

use eframe::wgpu;

use super::{COLOUR_FORMAT, DEPTH_FORMAT};

/// wgpu copies rows in multiples of this many bytes.
const ROW_ALIGNMENT: u32 = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;

/// A colour texture (also sampled by egui) and its depth buffer.
pub struct Target {
    /// The colour texture.
    pub colour: wgpu::Texture,
    /// Its view.
    pub colour_view: wgpu::TextureView,
    /// The depth texture's view.
    pub depth_view: wgpu::TextureView,
    /// Width and height, pixels.
    pub size: (u32, u32),
}

impl Target {
    /// A target of `width` × `height` pixels (at least 1 × 1).
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let size = wgpu::Extent3d {
            width: width.max(1),
            height: height.max(1),
            depth_or_array_layers: 1,
        };
        let texture = |label, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let colour = texture(
            "viewport colour",
            COLOUR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let depth = texture(
            "viewport depth",
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        Target {
            colour_view: colour.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            colour,
            size: (size.width, size.height),
        }
    }

    /// Aspect ratio, width / height.
    pub fn aspect(&self) -> f32 {
        self.size.0 as f32 / self.size.1 as f32
    }

    /// The colour texture's pixels, RGBA8 row by row from the top.
    pub fn read_rgba(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Vec<u8>, String> {
        let (w, h) = self.size;
        let row = 4 * w;
        let padded = row.div_ceil(ROW_ALIGNMENT) * ROW_ALIGNMENT;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded) * u64::from(h),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.colour,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        queue.submit([encoder.finish()]);
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| format!("the GPU did not finish the frame: {e}"))?;
        rx.recv()
            .map_err(|e| format!("the frame's pixels never arrived: {e}"))?
            .map_err(|e| format!("cannot read the frame's pixels: {e}"))?;
        let mut pixels = Vec::with_capacity((row * h) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| format!("cannot read the frame's pixels: {e}"))?;
            for y in 0..h as usize {
                let start = y * padded as usize;
                pixels.extend_from_slice(&data[start..start + row as usize]);
            }
        }
        buffer.unmap();
        Ok(pixels)
    }
}
