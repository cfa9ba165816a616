//! The render thread: every graphics call of the process runs on one thread that lives until
//! the process exits, and [`Renderer`] is a handle that sends it work.
//!
//! Renderers used to call wgpu from whichever thread held them: rayon workers of a
//! `--jobs` pool, test threads. On the GL backend each of those threads got EGL thread state
//! from libglvnd, freed when the thread exits; threads exiting after rendering corrupted the
//! heap (`corrupted size vs. prev_size in fastbins` in a worker's `tcache_thread_shutdown`
//! as `doorsim eval depth` returned, gfx-rs/wgpu#4285). EGL was also initialised, probed
//! and terminated once per renderer. Now the device is opened once ([`crate::device`]) on
//! a thread that never exits, and the GPU side of each renderer lives there.
//!
//! Rendering is serialised on that thread; the CPU rasteriser (llvmpipe) spreads each draw
//! over its own threads, and the wgpu GL backend held one context lock per device anyway.

use crate::camera::Intrinsics;
use crate::frame::Frame;
use crate::gpu::{Backend, GpuRenderer, RenderError};
use crate::lighting::Lighting;
use crate::scene::Mesh;
use glam::DAffine3;
use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::OnceLock;
use std::sync::mpsc::{Sender, channel, sync_channel};

/// Work for the render thread.
type Job = Box<dyn FnOnce() + Send>;

/// The render thread's queue, or why it could not start; never dropped, so the thread never
/// exits before the process.
static JOBS: OnceLock<Result<Sender<Job>, String>> = OnceLock::new();

/// The queue, starting the thread on first use.
fn jobs() -> Result<&'static Sender<Job>, RenderError> {
    JOBS.get_or_init(|| {
        let (sender, receiver) = channel::<Job>();
        std::thread::Builder::new()
            .name("doorsim-render".into())
            .spawn(move || receiver.into_iter().for_each(|job| job()))
            .map(|_| sender)
            .map_err(|e| e.to_string())
    })
    .as_ref()
    .map_err(|e| RenderError::Thread(format!("cannot start the render thread: {e}")))
}

/// Runs `f` on the render thread and waits for its result; a panic in `f` is resumed here,
/// on the caller's thread, and leaves the render thread running.
fn on_render_thread<R: Send + 'static>(
    f: impl FnOnce() -> R + Send + 'static,
) -> Result<R, RenderError> {
    let (reply, answer) = sync_channel::<Result<R, Box<dyn Any + Send>>>(1);
    jobs()?
        .send(Box::new(move || {
            let _ = reply.send(catch_unwind(AssertUnwindSafe(f)));
        }))
        .map_err(|_| RenderError::Thread("the render thread has stopped".into()))?;
    match answer.recv() {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(panic)) => resume_unwind(panic),
        Err(_) => Err(RenderError::Thread(
            "the render thread dropped a job".into(),
        )),
    }
}

/// A headless renderer: a mesh uploaded once, rendered through pinhole cameras into grey and
/// metric depth. The GPU resources live on the render thread; this handle is `Send` and
/// costs one channel round trip per call.
pub struct Renderer {
    /// The GPU side; taken while a call runs on the render thread, absent only after a
    /// panic there.
    gpu: Option<Box<GpuRenderer>>,
    adapter_name: String,
}

impl Renderer {
    /// Prepares the pipeline on the process's device for `backend` (opened by the first
    /// renderer).
    pub fn new(backend: Backend) -> Result<Self, RenderError> {
        let gpu = on_render_thread(move || GpuRenderer::new(backend).map(Box::new))??;
        Ok(Self {
            adapter_name: gpu.adapter_name().to_owned(),
            gpu: Some(gpu),
        })
    }

    /// The adapter in use, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Gl)".
    pub fn adapter_name(&self) -> &str {
        &self.adapter_name
    }

    /// Runs `f` on this renderer's GPU side on the render thread.
    fn with<R: Send + 'static>(
        &mut self,
        f: impl FnOnce(&mut GpuRenderer) -> R + Send + 'static,
    ) -> Result<R, RenderError> {
        let mut gpu = self
            .gpu
            .take()
            .ok_or_else(|| RenderError::Thread("a render call panicked earlier".into()))?;
        let (gpu, r) = on_render_thread(move || {
            let r = f(&mut gpu);
            (gpu, r)
        })?;
        self.gpu = Some(gpu);
        Ok(r)
    }

    /// Uploads the scene mesh (reusing buffers that are large enough); it replaces any
    /// moving mesh too.
    pub fn set_mesh(&mut self, mesh: &Mesh) -> Result<(), RenderError> {
        let mesh = mesh.clone();
        self.with(move |gpu| gpu.set_mesh(&mesh))
    }

    /// Replaces the moving part of the scene (door leaves and their handles), keeping the
    /// static mesh uploaded: only the moving vertices travel.
    pub fn set_moving_mesh(&mut self, moving: &Mesh) -> Result<(), RenderError> {
        let moving = moving.clone();
        self.with(move |gpu| gpu.set_moving_mesh(&moving))
    }

    /// Renders the uploaded mesh seen through a camera at `world_from_optical` (map frame,
    /// z up) with intrinsics `k` and exposure gain `exposure` (grey level = exposure ×
    /// radiance, clamped; radiance 1 is white), and reads the frame back (grey and depth).
    pub fn render(
        &mut self,
        world_from_optical: DAffine3,
        k: &Intrinsics,
        lighting: &Lighting,
        exposure: f32,
    ) -> Result<Frame, RenderError> {
        self.render_new(world_from_optical, k, lighting, exposure, false)
    }

    /// [`Renderer::render`] with the colour image too ([`Frame::rgb`]); its grey and
    /// depth are the same as without.
    pub fn render_colour(
        &mut self,
        world_from_optical: DAffine3,
        k: &Intrinsics,
        lighting: &Lighting,
        exposure: f32,
    ) -> Result<Frame, RenderError> {
        self.render_new(world_from_optical, k, lighting, exposure, true)
    }

    /// A new frame rendered with colour or without.
    fn render_new(
        &mut self,
        world_from_optical: DAffine3,
        k: &Intrinsics,
        lighting: &Lighting,
        exposure: f32,
        colour: bool,
    ) -> Result<Frame, RenderError> {
        let mut frame = Frame::default();
        self.render_into_with(
            world_from_optical,
            k,
            lighting,
            exposure,
            colour,
            &mut frame,
        )?;
        Ok(frame)
    }

    /// [`Renderer::render`] into `frame`, reusing its pixel buffers (a camera rendering
    /// at its rate keeps one frame and allocates nothing per image).
    pub fn render_into(
        &mut self,
        world_from_optical: DAffine3,
        k: &Intrinsics,
        lighting: &Lighting,
        exposure: f32,
        frame: &mut Frame,
    ) -> Result<(), RenderError> {
        self.render_into_with(world_from_optical, k, lighting, exposure, false, frame)
    }

    /// [`Renderer::render_into`], with the colour image too when `colour`.
    pub fn render_into_with(
        &mut self,
        world_from_optical: DAffine3,
        k: &Intrinsics,
        lighting: &Lighting,
        exposure: f32,
        colour: bool,
        frame: &mut Frame,
    ) -> Result<(), RenderError> {
        let (k, lighting) = (*k, lighting.clone());
        let mut out = std::mem::take(frame);
        let (out, result) = self.with(move |gpu| {
            let result = gpu.render_into(
                world_from_optical,
                &k,
                &lighting,
                exposure,
                colour,
                &mut out,
            );
            (out, result)
        })?;
        *frame = out;
        result
    }
}

impl Drop for Renderer {
    /// Frees the GPU side on the render thread and waits until it is freed: a drop left
    /// queued when `main` returns ran while the process's exit terminated the EGL
    /// display (`make_current` → `BadDisplay`, a panic on the render thread, then a
    /// corrupted heap and an abort after every result had been written).
    fn drop(&mut self) {
        let (Some(gpu), Ok(jobs)) = (self.gpu.take(), jobs()) else {
            return;
        };
        let (done, freed) = sync_channel::<()>(1);
        let job: Job = Box::new(move || {
            // A panic while freeing is not resumed: this runs in a destructor.
            let _ = catch_unwind(AssertUnwindSafe(move || drop(gpu)));
            let _ = done.send(());
        });
        if jobs.send(job).is_ok() {
            let _ = freed.recv();
        }
    }
}
