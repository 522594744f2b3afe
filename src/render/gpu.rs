//! A GPU device without a window: whatever adapter the machine has, the
//! software one (Mesa's lavapipe) included, for headless frames.

use eframe::wgpu;

/// A device and its queue, and what adapter they run on.
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter, for reports ("llvmpipe", a GPU's name).
    pub adapter: wgpu::AdapterInfo,
}

/// Why no device could be had.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter at all.
    #[error("no graphics adapter found ({0}); on a machine without a GPU install Mesa's software Vulkan driver (Debian: apt-get install mesa-vulkan-drivers) and set WGPU_BACKEND=vulkan")]
    NoAdapter(wgpu::RequestAdapterError),
    /// The adapter refused a device.
    #[error("the graphics adapter {adapter} refused a device: {source}")]
    NoDevice {
        /// Adapter name.
        adapter: String,
        /// Cause.
        source: wgpu::RequestDeviceError,
    },
}

impl Gpu {
    /// The first adapter the environment allows (`WGPU_BACKEND`,
    /// `WGPU_ADAPTER_NAME`), Vulkan when it does not say (so frames are the
    /// same on every machine with Mesa's lavapipe), falling back to a
    /// software one.
    pub fn headless() -> Result<Gpu, GpuError> {
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        if std::env::var_os("WGPU_BACKEND").is_none() {
            descriptor.backends = wgpu::Backends::VULKAN;
        }
        let instance = wgpu::Instance::new(descriptor);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .or_else(|_| {
            pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::None,
                force_fallback_adapter: true,
                compatible_surface: None,
                ..Default::default()
            }))
        })
        .map_err(GpuError::NoAdapter)?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("ballast headless"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|source| GpuError::NoDevice {
            adapter: info.name.clone(),
            source,
        })?;
        Ok(Gpu {
            device,
            queue,
            adapter: info,
        })
    }
}
