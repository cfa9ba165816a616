//! One graphics device per process and backend, shared by every [`crate::Renderer`].
//!
//! Each renderer used to open its own wgpu instance and device: on the GL backend an EGL
//! display initialised, probed (libwayland, X11, surfaceless) and terminated per renderer.
//! Now the render thread ([`crate::thread`]) opens one device per backend on first use and
//! keeps it for the life of the process; renderers create only buffers, textures and
//! pipelines on it.

use crate::gpu::{Backend, RenderError, choose_adapter};
use std::sync::{Mutex, PoisonError};

/// An opened device, its queue and the adapter's name.
#[derive(Clone)]
pub(crate) struct SharedDevice {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// `name (backend)` of the adapter it runs on.
    pub adapter_name: String,
}

/// The devices opened so far, by the backends asked for; never dropped.
static DEVICES: Mutex<Vec<(wgpu::Backends, Backend, SharedDevice)>> = Mutex::new(Vec::new());

/// The process's device for `backend` (narrowed to `backends`), opened on first use. A
/// failure is not remembered, so a later call tries again.
pub(crate) fn shared_device(
    backends: wgpu::Backends,
    backend: Backend,
) -> Result<SharedDevice, RenderError> {
    let mut devices = DEVICES.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some((_, _, shared)) = devices
        .iter()
        .find(|(b, k, _)| *b == backends && *k == backend)
    {
        return Ok(shared.clone());
    }
    let shared = open(backends, backend)?;
    devices.push((backends, backend, shared.clone()));
    Ok(shared)
}

/// Opens an instance, the adapter [`choose_adapter`] picks and a device with WebGL2 limits.
fn open(backends: wgpu::Backends, backend: Backend) -> Result<SharedDevice, RenderError> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends;
    let instance = wgpu::Instance::new(desc);
    let adapter = choose_adapter(&instance, backends, backend)?;
    let info = adapter.get_info();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("doorsim"),
        required_features: wgpu::Features::empty(),
        required_limits:
            wgpu::Limits::downlevel_webgl2_defaults().using_resolution(adapter.limits()),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }))
    .map_err(|e| RenderError::Device(e.to_string()))?;
    Ok(SharedDevice {
        device,
        queue,
        adapter_name: format!("{} ({:?})", info.name, info.backend),
    })
}
