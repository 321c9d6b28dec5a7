//! Adapter and device selection: Vulkan first (Mesa lavapipe on machines without a GPU), then
//! GL (llvmpipe), unless `WGPU_BACKEND` names the backends to use.

use super::RenderError;
use std::sync::{Arc, Mutex};

/// A device with its queue, and a record of wgpu errors raised while using it (instead of
/// wgpu's default, which panics).
pub(crate) struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter: wgpu::Adapter,
    errors: Arc<Mutex<Option<String>>>,
}

/// The backends to try, in order.
pub(crate) fn backend_candidates() -> Vec<wgpu::Backends> {
    match wgpu::Backends::from_env() {
        Some(b) => vec![b],
        None => vec![wgpu::Backends::VULKAN, wgpu::Backends::GL],
    }
}

/// Names for an error message: "vulkan, gl".
pub(crate) fn describe(candidates: &[wgpu::Backends]) -> String {
    let names: Vec<String> = candidates
        .iter()
        .map(|b| {
            let mut v = Vec::new();
            if b.contains(wgpu::Backends::VULKAN) {
                v.push("vulkan");
            }
            if b.contains(wgpu::Backends::GL) {
                v.push("gl");
            }
            if b.contains(wgpu::Backends::METAL) {
                v.push("metal");
            }
            if b.contains(wgpu::Backends::DX12) {
                v.push("dx12");
            }
            if v.is_empty() {
                "none".to_string()
            } else {
                v.join("+")
            }
        })
        .collect();
    names.join(", ")
}

/// An instance for `backends` from `desc` (which carries the display handle a window needs for
/// GL), with the environment's flags.
pub(crate) fn instance(backends: wgpu::Backends, desc: wgpu::InstanceDescriptor) -> wgpu::Instance {
    let mut desc = desc.with_env();
    desc.backends = backends;
    wgpu::Instance::new(desc)
}

impl Gpu {
    /// A device on the first adapter `instance` offers that can present to `surface` (if
    /// given). `None` when the instance has no adapter.
    pub(crate) fn on(
        instance: &wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Option<Result<Gpu, RenderError>> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            apply_limit_buckets: false,
        }))
        .ok()?;
        Some(Gpu::from_adapter(adapter))
    }

    fn from_adapter(adapter: wgpu::Adapter) -> Result<Gpu, RenderError> {
        let info = adapter.get_info();
        let desc = wgpu::DeviceDescriptor {
            label: Some("swarmcade"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) =
            pollster::block_on(adapter.request_device(&desc)).map_err(|e| RenderError::Device {
                adapter: info.name.clone(),
                detail: e.to_string(),
            })?;
        let errors = Arc::new(Mutex::new(None::<String>));
        let sink = Arc::clone(&errors);
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut slot) = sink.lock() {
                slot.get_or_insert_with(|| e.to_string());
            }
        }));
        Ok(Gpu {
            device,
            queue,
            adapter,
            errors,
        })
    }

    /// A device for offscreen rendering on the first backend that has an adapter.
    pub(crate) fn headless() -> Result<Gpu, RenderError> {
        let candidates = backend_candidates();
        for &backends in &candidates {
            let instance = instance(
                backends,
                wgpu::InstanceDescriptor::new_without_display_handle(),
            );
            if let Some(gpu) = Gpu::on(&instance, None) {
                return gpu;
            }
        }
        Err(RenderError::NoAdapter {
            tried: describe(&candidates),
        })
    }

    /// The first wgpu error raised since the last call, as a [`RenderError::Gpu`].
    pub(crate) fn take_error(&self) -> Result<(), RenderError> {
        let taken = self.errors.lock().ok().and_then(|mut slot| slot.take());
        match taken {
            Some(detail) => Err(RenderError::Gpu { detail }),
            None => Ok(()),
        }
    }

    /// "llvmpipe (LLVM 15.0.6, 256 bits) on Vulkan", for logs and the overlay.
    pub(crate) fn describe_adapter(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} on {:?}", info.name, info.backend)
    }
}
