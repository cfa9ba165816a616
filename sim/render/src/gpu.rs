//! The offscreen wgpu renderer: one pass into a grey R8Unorm target, an R32Uint target
//! holding metric depth bits and, for colour frames, an Rgba8Unorm target, all read back
//! with the 256-byte row padding stripped and the staging buffers reused.

use crate::camera::Intrinsics;
use crate::frame::Frame;
use crate::lighting::{Lighting, MAX_POINT_LIGHTS};
use crate::projection::{clip_from_optical, frustum_planes, in_frustum};
use crate::scene::{Mesh, Part, Vertex};
use bytemuck::{Pod, Zeroable};
use glam::{DAffine3, DMat4, DVec3};
use serde::{Deserialize, Serialize};

/// Which graphics backend to ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// A real GPU first, else the CPU rasteriser on GL before Vulkan's; `WGPU_BACKEND`
    /// may narrow it.
    Auto,
    /// OpenGL ES through EGL: Mesa llvmpipe on a machine without a GPU.
    Gl,
    /// Vulkan: a GPU driver, or lavapipe from `mesa-vulkan-drivers`.
    Vulkan,
}

impl Backend {
    /// Parses `auto`, `gl` or `vulkan`.
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "auto" => Ok(Self::Auto),
            "gl" => Ok(Self::Gl),
            "vulkan" => Ok(Self::Vulkan),
            other => Err(format!(
                "unknown render backend '{other}' (known: auto, gl, vulkan)"
            )),
        }
    }

    fn backends(self) -> wgpu::Backends {
        match self {
            Self::Auto => {
                wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY | wgpu::Backends::GL)
            }
            Self::Gl => wgpu::Backends::GL,
            Self::Vulkan => wgpu::Backends::VULKAN,
        }
    }
}

/// Why rendering is not possible.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No graphics adapter on this machine for the backend asked for.
    #[error(
        "no graphics adapter for backend {backend:?} ({message}); on a machine without a GPU, \
         the GL backend needs EGL with Mesa llvmpipe (libegl1, libgl1-mesa-dri) and Vulkan \
         needs lavapipe (apt-get install mesa-vulkan-drivers)"
    )]
    NoAdapter {
        /// The backend asked for.
        backend: Backend,
        /// wgpu's reason.
        message: String,
    },
    /// The adapter refused a device.
    #[error("the graphics adapter refused a device: {0}")]
    Device(String),
    /// A frame could not be read back.
    #[error("reading the rendered frame back failed: {0}")]
    Readback(String),
    /// Bad camera parameters.
    #[error("camera: {0}")]
    Camera(String),
    /// Bad lighting.
    #[error("lighting: {0}")]
    Lighting(String),
    /// The render thread could not take the work.
    #[error("render thread: {0}")]
    Thread(String),
}

// Mesh uploads skip padding: vertex and index sizes are multiples of wgpu's copy alignment.
const _: () =
    assert!(std::mem::size_of::<Vertex>().is_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT as usize));

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Uniforms {
    clip_from_world: [[f32; 4]; 4],
    optical_from_world: [[f32; 4]; 4],
    light_dir: [f32; 4],
    params: [f32; 4],
    points: [[f32; 4]; MAX_POINT_LIGHTS],
}

fn padded_row(bytes: u32) -> u32 {
    bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

struct Targets {
    intrinsics: Intrinsics,
    grey: wgpu::Texture,
    depth_bits: wgpu::Texture,
    depth: wgpu::Texture,
    grey_readback: wgpu::Buffer,
    depth_readback: wgpu::Buffer,
    /// The colour target and its readback, made with the first colour frame.
    colour: Option<(wgpu::Texture, wgpu::Buffer)>,
}

/// A headless renderer on the process's device; it lives on the render thread (see
/// [`crate::Renderer`], its handle).
pub(crate) struct GpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    module: wgpu::ShaderModule,
    pipeline_layout: wgpu::PipelineLayout,
    /// One pipeline per target set (grey and depth; with colour) and number of point
    /// lights (the shader's loop bound is a pipeline constant, so a software rasteriser
    /// unrolls it), made when first needed.
    pipelines: [[Option<wgpu::RenderPipeline>; MAX_POINT_LIGHTS + 1]; 2],
    uniforms: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    vertices: Option<(wgpu::Buffer, usize)>,
    indices: Option<(wgpu::Buffer, usize)>,
    index_count: u32,
    /// CPU copies of what the vertex buffer holds: the static mesh, then the moving one.
    static_mesh: Mesh,
    moving_mesh: Mesh,
    /// The uploaded meshes' indices and parts (static then moving), reordered nearest part
    /// first each frame.
    indices_by_part: (Vec<u32>, Vec<Part>),
    draw_order: Vec<u32>,
    targets: Option<Targets>,
    adapter_name: String,
}

/// Rank of an adapter for `Backend::Auto`: a real GPU first (discrete, integrated,
/// virtual), then a CPU rasteriser on GL (Mesa llvmpipe) before one on Vulkan (lavapipe),
/// so a CPU-only machine renders the same way whether or not `mesa-vulkan-drivers` (which
/// the Rerun viewer needs) is installed.
fn auto_rank(info: &wgpu::AdapterInfo) -> u8 {
    use wgpu::DeviceType::{Cpu, DiscreteGpu, IntegratedGpu, VirtualGpu};
    match (info.device_type, info.backend) {
        (DiscreteGpu, _) => 0,
        (IntegratedGpu, _) => 1,
        (VirtualGpu, _) => 2,
        (Cpu, wgpu::Backend::Gl) => 3,
        (Cpu, _) => 4,
        _ => 5,
    }
}

/// The adapter to render with: for `Backend::Auto` (and no `WGPU_BACKEND`), the best by
/// [`auto_rank`]; otherwise what wgpu picks on `backends`.
pub(crate) fn choose_adapter(
    instance: &wgpu::Instance,
    backends: wgpu::Backends,
    backend: Backend,
) -> Result<wgpu::Adapter, RenderError> {
    if backend == Backend::Auto && wgpu::Backends::from_env().is_none() {
        let adapters = pollster::block_on(instance.enumerate_adapters(backends));
        if let Some(best) = adapters
            .into_iter()
            .min_by_key(|a| auto_rank(&a.get_info()))
        {
            return Ok(best);
        }
    }
    pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: None,
    }))
    .map_err(|e| RenderError::NoAdapter {
        backend,
        message: e.to_string(),
    })
}

impl GpuRenderer {
    /// Prepares the pipeline on the process's device for `backend` (opened by the first
    /// renderer, see [`crate::device`]).
    pub(crate) fn new(backend: Backend) -> Result<Self, RenderError> {
        Self::with_backends(backend.backends(), backend)
    }

    fn with_backends(backends: wgpu::Backends, backend: Backend) -> Result<Self, RenderError> {
        let crate::device::SharedDevice {
            device,
            queue,
            adapter_name,
        } = crate::device::shared_device(backends, backend)?;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("doorsim shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("uniforms"),
            size: std::mem::size_of::<Uniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("uniforms"),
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
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("uniforms"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniforms.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("doorsim"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let mut renderer = Self {
            device,
            queue,
            module,
            pipeline_layout,
            pipelines: Default::default(),
            uniforms,
            bind_group,
            vertices: None,
            indices: None,
            index_count: 0,
            static_mesh: Mesh::default(),
            moving_mesh: Mesh::default(),
            indices_by_part: (Vec::new(), Vec::new()),
            draw_order: Vec::new(),
            targets: None,
            adapter_name,
        };
        // The plain pipeline now, so that a driver refusing it fails here.
        renderer.make_pipeline(0, false)?;
        Ok(renderer)
    }

    /// Makes the pipeline for scenes with `lights` (≤ [`MAX_POINT_LIGHTS`]) point lights,
    /// with the colour target or without, unless it exists.
    fn make_pipeline(&mut self, lights: usize, colour: bool) -> Result<(), RenderError> {
        if self.pipelines[usize::from(colour)][lights].is_none() {
            self.pipelines[usize::from(colour)][lights] =
                Some(self.create_pipeline(lights, colour)?);
        }
        Ok(())
    }

    /// Compiles the pipeline for `lights` point lights, reporting a driver's refusal as an
    /// error rather than wgpu's uncaptured-error panic.
    fn create_pipeline(
        &self,
        lights: usize,
        colour: bool,
    ) -> Result<wgpu::RenderPipeline, RenderError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let attributes = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x4
        ];
        let target = |format| {
            Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })
        };
        let targets = [
            target(wgpu::TextureFormat::R8Unorm),
            target(wgpu::TextureFormat::R32Uint),
            target(wgpu::TextureFormat::Rgba8Unorm),
        ];
        let constants = [("POINT_LIGHTS", lights as f64)];
        let pipeline = self
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("grey + depth"),
                layout: Some(&self.pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &self.module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attributes,
                    }],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: Some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth32Float,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &self.module,
                    entry_point: Some(if colour { "fs_colour" } else { "fs_main" }),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    targets: &targets[..2 + usize::from(colour)],
                }),
                multiview_mask: None,
                cache: None,
            });
        match pollster::block_on(scope.pop()) {
            None => Ok(pipeline),
            Some(e) => Err(RenderError::Device(format!(
                "pipeline for {lights} point lights: {e}"
            ))),
        }
    }

    /// The adapter in use, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Gl)".
    pub(crate) fn adapter_name(&self) -> &str {
        &self.adapter_name
    }

    /// Uploads the scene mesh (reusing buffers that are large enough); it replaces any
    /// moving mesh too.
    pub(crate) fn set_mesh(&mut self, mesh: &Mesh) {
        self.static_mesh.clone_from(mesh);
        self.moving_mesh = Mesh::default();
        self.upload_all();
    }

    /// Replaces the moving part of the scene (door leaves and their handles), keeping the
    /// static mesh uploaded: only the moving vertices travel.
    pub(crate) fn set_moving_mesh(&mut self, moving: &Mesh) {
        self.moving_mesh.clone_from(moving);
        let fits = |slot: &Option<(wgpu::Buffer, usize)>, bytes: usize| {
            slot.as_ref().is_some_and(|(_, size)| *size >= bytes)
        };
        let vertices = self.static_mesh.vertices.len() + moving.vertices.len();
        let indices = self.static_mesh.indices.len() + moving.indices.len();
        if !(fits(&self.vertices, vertices * std::mem::size_of::<Vertex>())
            && fits(&self.indices, indices * 4))
        {
            self.upload_all();
            return;
        }
        if let Some((buffer, _)) = &self.vertices
            && !moving.vertices.is_empty()
        {
            let offset = self.static_mesh.vertices.len() * std::mem::size_of::<Vertex>();
            self.queue.write_buffer(
                buffer,
                offset as u64,
                bytemuck::cast_slice(&moving.vertices),
            );
        }
        self.combine_indices();
    }

    /// Uploads the static and the moving mesh into buffers with room for the moving part
    /// to grow.
    fn upload_all(&mut self) {
        let (fixed, moving) = (&self.static_mesh, &self.moving_mesh);
        let vertex_size = std::mem::size_of::<Vertex>();
        // Room for twice the moving part plus 2048 vertices and 6144 indices (doors added
        // or handles at new angles) before buffers are made again.
        let vertex_bytes = (fixed.vertices.len() + 2 * moving.vertices.len() + 2048) * vertex_size;
        let index_bytes = (fixed.indices.len() + 2 * moving.indices.len() + 6144) * 4;
        let device = &self.device;
        let ensure = |slot: &mut Option<(wgpu::Buffer, usize)>, bytes: usize, usage| {
            if slot.as_ref().is_none_or(|(_, size)| *size < bytes) {
                *slot = Some((
                    device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("mesh"),
                        size: bytes as u64,
                        usage: usage | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    }),
                    bytes,
                ));
            }
        };
        ensure(&mut self.vertices, vertex_bytes, wgpu::BufferUsages::VERTEX);
        ensure(&mut self.indices, index_bytes, wgpu::BufferUsages::INDEX);
        // Vertices (40 bytes) and u32 indices are whole multiples of the copy alignment.
        if let Some((buffer, _)) = &self.vertices {
            if !fixed.vertices.is_empty() {
                self.queue
                    .write_buffer(buffer, 0, bytemuck::cast_slice(&fixed.vertices));
            }
            if !moving.vertices.is_empty() {
                let offset = (fixed.vertices.len() * vertex_size) as u64;
                self.queue
                    .write_buffer(buffer, offset, bytemuck::cast_slice(&moving.vertices));
            }
        }
        self.combine_indices();
    }

    /// The indices and parts of static and moving meshes as one list (moving indices
    /// shifted past the static vertices), uploaded in that order. Parts are used only
    /// when each mesh's parts tile its index list exactly, in order; otherwise the meshes
    /// are drawn as given.
    fn combine_indices(&mut self) {
        let (fixed, moving) = (&self.static_mesh, &self.moving_mesh);
        let tiles = |mesh: &Mesh| {
            let mut next = 0u64;
            mesh.parts.iter().all(|p| {
                let ok = u64::from(p.first) == next;
                next += u64::from(p.count);
                ok
            }) && next == mesh.indices.len() as u64
        };
        let (indices, parts) = &mut self.indices_by_part;
        indices.clear();
        indices.extend_from_slice(&fixed.indices);
        let vertex_shift = fixed.vertices.len() as u32;
        indices.extend(moving.indices.iter().map(|i| i + vertex_shift));
        parts.clear();
        if tiles(fixed) && tiles(moving) {
            parts.extend_from_slice(&fixed.parts);
            let index_shift = fixed.indices.len() as u32;
            parts.extend(moving.parts.iter().map(|p| Part {
                first: p.first + index_shift,
                ..*p
            }));
        }
        self.index_count = indices.len() as u32;
        if let Some((buffer, _)) = &self.indices
            && !indices.is_empty()
        {
            self.queue
                .write_buffer(buffer, 0, bytemuck::cast_slice(indices));
        }
    }

    /// Rewrites the index buffer with the parts inside the view frustum of
    /// `clip_from_world`, sorted nearest `eye` first (floor and ceiling last), so early
    /// depth testing skips hidden fragments. Returns the number of indices to draw.
    fn cull_and_sort_parts(&mut self, eye: DVec3, clip_from_world: DMat4) -> u32 {
        let (indices, parts) = &mut self.indices_by_part;
        let Some((buffer, _)) = &self.indices else {
            return self.index_count;
        };
        if parts.is_empty() {
            // No parts, or parts that do not tile the indices: draw the mesh as uploaded.
            return self.index_count;
        }
        let eye = eye.as_vec3().to_array();
        parts.sort_by(|a, b| {
            (a.backdrop, a.distance_sq(eye))
                .partial_cmp(&(b.backdrop, b.distance_sq(eye)))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let planes = frustum_planes(clip_from_world);
        self.draw_order.clear();
        for p in parts.iter().filter(|p| in_frustum(&planes, p)) {
            self.draw_order
                .extend_from_slice(&indices[p.first as usize..(p.first + p.count) as usize]);
        }
        if !self.draw_order.is_empty() {
            self.queue
                .write_buffer(buffer, 0, bytemuck::cast_slice(&self.draw_order));
        }
        self.draw_order.len() as u32
    }

    /// Makes the targets for `k` unless they exist at its size, and the colour target with
    /// them when `colour` asks for it.
    fn make_targets(&mut self, k: &Intrinsics, colour: bool) {
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        if self
            .targets
            .as_ref()
            .is_none_or(|t| t.intrinsics.width != k.width || t.intrinsics.height != k.height)
        {
            let device = &self.device;
            self.targets = Some(Targets {
                intrinsics: *k,
                grey: target_texture(device, k, wgpu::TextureFormat::R8Unorm, attachment),
                depth_bits: target_texture(device, k, wgpu::TextureFormat::R32Uint, attachment),
                depth: target_texture(
                    device,
                    k,
                    wgpu::TextureFormat::Depth32Float,
                    wgpu::TextureUsages::RENDER_ATTACHMENT,
                ),
                grey_readback: readback_buffer(device, k, k.width),
                depth_readback: readback_buffer(device, k, 4 * k.width),
                colour: None,
            });
        }
        if let Some(t) = self
            .targets
            .as_mut()
            .filter(|t| colour && t.colour.is_none())
        {
            t.colour = Some((
                target_texture(&self.device, k, wgpu::TextureFormat::Rgba8Unorm, attachment),
                readback_buffer(&self.device, k, 4 * k.width),
            ));
        }
    }

    /// Renders the uploaded mesh seen through a camera at `world_from_optical` into `frame`,
    /// its colour image too when `colour` (see [`crate::Renderer::render_into`]).
    pub(crate) fn render_into(
        &mut self,
        world_from_optical: DAffine3,
        k: &Intrinsics,
        lighting: &Lighting,
        exposure: f32,
        colour: bool,
        frame: &mut Frame,
    ) -> Result<(), RenderError> {
        k.validate().map_err(RenderError::Camera)?;
        lighting.validate().map_err(RenderError::Lighting)?;
        if !world_from_optical.is_finite() {
            return Err(RenderError::Camera(format!(
                "the camera pose is not finite: {world_from_optical:?}"
            )));
        }
        if !(exposure.is_finite() && exposure > 0.0) {
            return Err(RenderError::Camera(format!(
                "exposure must be a positive gain, got {exposure}"
            )));
        }
        let mut points = [[0.0; 4]; MAX_POINT_LIGHTS];
        for (slot, p) in points.iter_mut().zip(&lighting.points) {
            *slot = [
                p.position_m[0],
                p.position_m[1],
                p.position_m[2],
                p.intensity,
            ];
        }
        let optical_from_world = DMat4::from(world_from_optical.inverse());
        let clip_from_world = clip_from_optical(k) * optical_from_world;
        let light = DVec3::from_array(lighting.direction.map(f64::from)).normalize_or_zero();
        let uniforms = Uniforms {
            clip_from_world: clip_from_world.as_mat4().to_cols_array_2d(),
            optical_from_world: optical_from_world.as_mat4().to_cols_array_2d(),
            light_dir: [light.x as f32, light.y as f32, light.z as f32, 0.0],
            params: [lighting.ambient, lighting.directional, exposure, 0.0],
            points,
        };
        self.queue
            .write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));
        let index_count = self.cull_and_sort_parts(world_from_optical.translation, clip_from_world);
        let lights = lighting.points.len();
        self.make_pipeline(lights, colour)?;
        self.make_targets(k, colour);
        let Some(t) = self.targets.as_ref() else {
            return Err(RenderError::Readback("no render targets".into()));
        };
        let colour_target = t.colour.as_ref().filter(|_| colour);
        let grey_view = t.grey.create_view(&Default::default());
        let bits_view = t.depth_bits.create_view(&Default::default());
        let depth_view = t.depth.create_view(&Default::default());
        let colour_view =
            colour_target.map(|(texture, _)| texture.create_view(&Default::default()));
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        {
            let clear = |view| {
                Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })
            };
            let attachments = [
                clear(&grey_view),
                clear(&bits_view),
                colour_view.as_ref().and_then(clear),
            ];
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("grey + depth"),
                color_attachments: &attachments[..2 + usize::from(colour_target.is_some())],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let (Some((vb, _)), Some((ib, _)), Some(pipeline)) = (
                &self.vertices,
                &self.indices,
                &self.pipelines[usize::from(colour)][lights],
            ) && index_count > 0
            {
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.set_vertex_buffer(0, vb.slice(..));
                pass.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..index_count, 0, 0..1);
            }
        }
        let size = wgpu::Extent3d {
            width: k.width,
            height: k.height,
            depth_or_array_layers: 1,
        };
        let copies = [
            Some((&t.grey, &t.grey_readback, 1)),
            Some((&t.depth_bits, &t.depth_readback, 4)),
            colour_target.map(|(texture, buffer)| (texture, buffer, 4)),
        ];
        for (texture, buffer, bytes_per_pixel) in copies.into_iter().flatten() {
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded_row(bytes_per_pixel * k.width)),
                        rows_per_image: Some(k.height),
                    },
                },
                size,
            );
        }
        self.queue.submit([encoder.finish()]);
        frame.width = k.width;
        frame.height = k.height;
        read_back(&self.device, t, colour_target.map(|(_, b)| b), k, frame)
    }
}

/// A render target of `k`'s size.
fn target_texture(
    device: &wgpu::Device,
    k: &Intrinsics,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("target"),
        size: wgpu::Extent3d {
            width: k.width,
            height: k.height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// A staging buffer for `k`'s rows of `bytes_per_row` bytes, each padded for the copy.
fn readback_buffer(device: &wgpu::Device, k: &Intrinsics, bytes_per_row: u32) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded_row(bytes_per_row)) * u64::from(k.height),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Maps the readback buffers (one wait for the GPU) and copies their rows into `frame`
/// without the 256-byte padding; the colour one, when given, as RGB.
fn read_back(
    device: &wgpu::Device,
    t: &Targets,
    colour: Option<&wgpu::Buffer>,
    k: &Intrinsics,
    frame: &mut Frame,
) -> Result<(), RenderError> {
    let buffers: Vec<&wgpu::Buffer> = [Some(&t.grey_readback), Some(&t.depth_readback), colour]
        .into_iter()
        .flatten()
        .collect();
    let (sender, receiver) = std::sync::mpsc::channel();
    for buffer in &buffers {
        let sender = sender.clone();
        buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = sender.send(r);
        });
    }
    drop(sender);
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    for _ in &buffers {
        receiver
            .recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
    }
    let (width, height) = (k.width as usize, k.height as usize);
    frame.grey.clear();
    frame.depth_m.clear();
    {
        let data = t.grey_readback.slice(..).get_mapped_range();
        let padded = padded_row(k.width) as usize;
        for row in data.chunks(padded).take(height) {
            frame.grey.extend_from_slice(&row[..width]);
        }
    }
    {
        let data = t.depth_readback.slice(..).get_mapped_range();
        let padded = padded_row(4 * k.width) as usize;
        // The shader writes metres (with the specular flag bit) and the clear leaves 0 bits,
        // which is INVALID_DEPTH_M: the texels are the depth image as they are.
        for row in data.chunks(padded).take(height) {
            let row = &row[..4 * width];
            // Mapped ranges are aligned for f32; fall back to byte-wise reads if not.
            match bytemuck::try_cast_slice::<u8, f32>(row) {
                Ok(metres) => frame.depth_m.extend_from_slice(metres),
                Err(_) => frame.depth_m.extend(
                    row.chunks_exact(4)
                        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                ),
            }
        }
    }
    frame.rgb.clear();
    if let Some(buffer) = colour {
        let data = buffer.slice(..).get_mapped_range();
        let padded = padded_row(4 * k.width) as usize;
        for row in data.chunks(padded).take(height) {
            for rgba in row[..4 * width].chunks_exact(4) {
                frame.rgb.extend_from_slice(&rgba[..3]);
            }
        }
    }
    for buffer in buffers {
        buffer.unmap();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    fn adapter(device_type: wgpu::DeviceType, backend: wgpu::Backend) -> wgpu::AdapterInfo {
        wgpu::AdapterInfo {
            name: String::new(),
            vendor: 0,
            device: 0,
            device_type,
            device_pci_bus_id: String::new(),
            driver: String::new(),
            driver_info: String::new(),
            backend,
            subgroup_min_size: 0,
            subgroup_max_size: 0,
            transient_saves_memory: false,
        }
    }

    #[test]
    fn regression_auto_took_lavapipe_over_llvmpipe_once_vulkan_was_installed() {
        use wgpu::{Backend::Gl, Backend::Vulkan, DeviceType::Cpu, DeviceType::DiscreteGpu};
        let rank = |t, b| auto_rank(&adapter(t, b));
        assert!(rank(Cpu, Gl) < rank(Cpu, Vulkan));
        assert!(rank(DiscreteGpu, Vulkan) < rank(Cpu, Gl));
    }

    use super::*;

    #[test]
    fn no_adapter_is_a_clear_error_not_a_panic() {
        let err = GpuRenderer::with_backends(wgpu::Backends::empty(), Backend::Vulkan)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            err.contains("no graphics adapter") && err.contains("mesa-vulkan-drivers"),
            "{err}"
        );
    }

    #[test]
    fn the_shader_and_the_uniforms_agree_on_the_point_light_count() {
        let source = include_str!("shader.wgsl");
        assert!(source.contains(&format!(
            "const MAX_POINT_LIGHTS: u32 = {MAX_POINT_LIGHTS}u;"
        )));
        // Two matrices, two vec4s and the light array: no padding.
        assert_eq!(
            std::mem::size_of::<Uniforms>(),
            4 * (32 + 8 + 4 * MAX_POINT_LIGHTS)
        );
    }
}
