//! The renderer: draws a [`Frame`] seen by a [`Camera`] into any colour +
//! depth target, the app's viewport texture or an off-screen one. Spheres
//! are instanced ray-cast impostors (exact silhouettes and depth), stones
//! instanced flat-shaded meshes (one per surface, one instance per clump),
//! walls flat-shaded triangles, load paths camera-facing ribbons.

pub mod gpu;
pub mod legend;
pub mod offscreen;
pub mod target;

use ballast::view::{
    Camera, Frame, MeshVertex, SegmentInstance, SphereInstance, StoneBatch, StoneInstance,
};
use bytemuck::{Pod, Zeroable};
use eframe::wgpu;

/// Format of the colour target: sRGB is encoded by the shader, so one
/// texture serves egui (which samples native textures as linear) and PNGs.
pub const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Format of the depth target.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Background, sRGB-encoded as the target stores it.
pub const BACKGROUND: wgpu::Color = wgpu::Color {
    r: 0.12,
    g: 0.13,
    b: 0.15,
    a: 1.0,
};

/// What every shader reads: the camera and the key light.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
}

/// A vertex or instance buffer that grows when a frame needs more room.
struct GrowingBuffer {
    buffer: wgpu::Buffer,
    usage: wgpu::BufferUsages,
    label: &'static str,
    count: u32,
}

impl GrowingBuffer {
    fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages) -> Self {
        let usage = usage | wgpu::BufferUsages::COPY_DST;
        GrowingBuffer {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 256,
                usage,
                mapped_at_creation: false,
            }),
            usage,
            label,
            count: 0,
        }
    }

    /// Uploads `items`, reallocating when they do not fit.
    fn upload<T: Pod>(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, items: &[T]) {
        let bytes: &[u8] = bytemuck::cast_slice(items);
        if bytes.len() as u64 > self.buffer.size() {
            self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: (bytes.len() as u64).next_power_of_two(),
                usage: self.usage,
                mapped_at_creation: false,
            });
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
        self.count = items.len() as u32;
    }
}

/// The pipelines and the buffers of the frame last prepared.
pub struct Renderer {
    spheres: wgpu::RenderPipeline,
    stones: wgpu::RenderPipeline,
    meshes: wgpu::RenderPipeline,
    segments: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    sphere_buffer: GrowingBuffer,
    stone_vertex_buffer: GrowingBuffer,
    stone_index_buffer: GrowingBuffer,
    stone_instance_buffer: GrowingBuffer,
    /// Per stone surface: its triangles and its instances in the buffers.
    stone_batches: Vec<StoneBatch>,
    mesh_buffer: GrowingBuffer,
    segment_buffer: GrowingBuffer,
}

impl Renderer {
    /// Compiles the shaders and pipelines for [`COLOUR_FORMAT`] and [`DEPTH_FORMAT`].
    pub fn new(device: &wgpu::Device) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("ballast scene shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("scene.wgsl").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ballast scene"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let build = |name: &str,
                     vs: &str,
                     fs: &str,
                     buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
                     topology: wgpu::PrimitiveTopology,
                     cull_mode: Option<wgpu::Face>| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(name),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOUR_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let spheres = build(
            "spheres",
            "sphere_vs",
            "sphere_fs",
            &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<SphereInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32, 2 => Float32x4],
            })],
            wgpu::PrimitiveTopology::TriangleStrip,
            None,
        );
        let stones = build(
            "stones",
            "stone_vs",
            "stone_fs",
            &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<[f32; 3]>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3],
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<StoneInstance>() as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &wgpu::vertex_attr_array![1 => Float32x4, 2 => Float32x3, 3 => Float32, 4 => Float32x4],
                }),
            ],
            wgpu::PrimitiveTopology::TriangleList,
            // closed and outward-facing: the faces turned away are hidden
            Some(wgpu::Face::Back),
        );
        let meshes = build(
            "walls",
            "mesh_vs",
            "mesh_fs",
            &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<MeshVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32, 3 => Float32x4],
            })],
            wgpu::PrimitiveTopology::TriangleList,
            None,
        );
        let segments = build(
            "load paths",
            "segment_vs",
            "segment_fs",
            &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<SegmentInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32, 2 => Float32x3, 3 => Float32, 4 => Float32x4],
            })],
            wgpu::PrimitiveTopology::TriangleStrip,
            None,
        );
        Renderer {
            spheres,
            stones,
            meshes,
            segments,
            globals,
            bind_group,
            sphere_buffer: GrowingBuffer::new(device, "spheres", wgpu::BufferUsages::VERTEX),
            stone_vertex_buffer: GrowingBuffer::new(
                device,
                "stone surfaces",
                wgpu::BufferUsages::VERTEX,
            ),
            stone_index_buffer: GrowingBuffer::new(
                device,
                "stone triangles",
                wgpu::BufferUsages::INDEX,
            ),
            stone_instance_buffer: GrowingBuffer::new(device, "stones", wgpu::BufferUsages::VERTEX),
            stone_batches: Vec::new(),
            mesh_buffer: GrowingBuffer::new(device, "walls", wgpu::BufferUsages::VERTEX),
            segment_buffer: GrowingBuffer::new(device, "load paths", wgpu::BufferUsages::VERTEX),
        }
    }

    /// Uploads `frame` and the camera for a target of `aspect` = width / height.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &Frame,
        camera: &Camera,
        aspect: f32,
    ) {
        let eye = camera.eye();
        let light = (eye - camera.target).normalize_or_zero() + glam::Vec3::new(0.3, -0.4, 1.2);
        let globals = Globals {
            view_proj: camera.view_projection(aspect).to_cols_array_2d(),
            eye: eye.extend(1.0).to_array(),
            light: light.extend(0.0).to_array(),
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        self.sphere_buffer.upload(device, queue, &frame.spheres);
        let stones = &frame.stones;
        self.stone_vertex_buffer
            .upload(device, queue, &stones.vertices);
        self.stone_index_buffer
            .upload(device, queue, &stones.indices);
        self.stone_instance_buffer
            .upload(device, queue, &stones.instances);
        self.stone_batches.clone_from(&stones.batches);
        self.mesh_buffer.upload(device, queue, &frame.triangles);
        self.segment_buffer.upload(device, queue, &frame.segments);
    }

    /// Draws the prepared frame into `pass` (which must use this renderer's
    /// formats).
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_bind_group(0, &self.bind_group, &[]);
        if self.mesh_buffer.count > 0 {
            pass.set_pipeline(&self.meshes);
            pass.set_vertex_buffer(0, self.mesh_buffer.buffer.slice(..));
            pass.draw(0..self.mesh_buffer.count, 0..1);
        }
        if !self.stone_batches.is_empty() {
            pass.set_pipeline(&self.stones);
            pass.set_vertex_buffer(0, self.stone_vertex_buffer.buffer.slice(..));
            pass.set_vertex_buffer(1, self.stone_instance_buffer.buffer.slice(..));
            pass.set_index_buffer(
                self.stone_index_buffer.buffer.slice(..),
                wgpu::IndexFormat::Uint32,
            );
            for b in &self.stone_batches {
                pass.draw_indexed(b.indices.clone(), 0, b.instances.clone());
            }
        }
        if self.sphere_buffer.count > 0 {
            pass.set_pipeline(&self.spheres);
            pass.set_vertex_buffer(0, self.sphere_buffer.buffer.slice(..));
            pass.draw(0..4, 0..self.sphere_buffer.count);
        }
        if self.segment_buffer.count > 0 {
            pass.set_pipeline(&self.segments);
            pass.set_vertex_buffer(0, self.segment_buffer.buffer.slice(..));
            pass.draw(0..4, 0..self.segment_buffer.count);
        }
    }

    /// Clears `colour` and `depth` and draws the prepared frame into them.
    pub fn render(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        colour: &wgpu::TextureView,
        depth: &wgpu::TextureView,
    ) {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("ballast frame"),
        });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("ballast frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: colour,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(BACKGROUND),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.draw(&mut pass);
        }
        queue.submit([encoder.finish()]);
    }
}

#[cfg(test)]
mod tests;
