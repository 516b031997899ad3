//! [`View3d`]: the viewer's 3D tab. The current scene (floor per room, walls and lintels extruded
//! from the scene's solids, so doors stay gaps; furniture as boxes) with per-face shading, the
//! start (yellow) and goal (red) markers, the shortest path (green) and each agent's trajectory
//! as a ribbon shaded dark → light along the path (the paper's style), seen through an orbit
//! camera. Drawn with wgpu: WebGPU when the browser has a working adapter, else WebGL2.
//!
//! [`View3d::read_pixels`] renders the same frame into an offscreen texture and reads it back,
//! so the browser tests and the page's self-check can look at real pixels on either backend.

use crate::geometry::{SceneGeometry, SolidKind};
use crate::js_error;
use glam::{Mat4, Vec3, Vec4};
use std::cell::Cell;
use std::rc::Rc;
use wasm_bindgen::prelude::*;
use web_sys::HtmlCanvasElement;
use wgpu::util::DeviceExt;

/// The clear colour (dark slate); tests count "not background" against it.
pub const BACKGROUND_RGB: [f32; 3] = [0.07, 0.08, 0.11];
const FLOOR_RGB: [[f32; 3]; 2] = [[0.50, 0.53, 0.58], [0.46, 0.49, 0.55]];
const WALL_RGB: [f32; 3] = [0.86, 0.79, 0.66];
const WALL_TOP_RGB: [f32; 3] = [0.55, 0.47, 0.38];
const FURNITURE_RGB: [f32; 3] = [0.55, 0.38, 0.24];
const START_RGB: [f32; 3] = [1.0, 0.85, 0.1];
const GOAL_RGB: [f32; 3] = [0.9, 0.1, 0.1];
const NOSE_RGB: [f32; 3] = [0.95, 0.95, 0.95];
const SHORTEST_RGB: [f32; 3] = [0.1, 0.75, 0.2];
const RIBBON_WIDTH_M: f32 = 0.12;
/// Wall height with the cut-away on: low enough to see every floor from any orbit pitch,
/// high enough that the rooms stay readable.
const CUTAWAY_HEIGHT_M: f32 = 0.5;
/// The format of [`View3d::read_pixels`]'s offscreen target.
const READBACK_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24Plus;
/// Position, normal (zero = unlit), colour.
const FLOATS_PER_VERTEX: usize = 9;

const SHADER: &str = r#"
struct Uniforms { view_proj: mat4x4<f32>, light: vec4<f32> };
@group(0) @binding(0) var<uniform> u: Uniforms;
struct VOut { @builtin(position) pos: vec4<f32>, @location(0) n: vec3<f32>, @location(1) c: vec3<f32> };
@vertex fn vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>, @location(2) c: vec3<f32>) -> VOut {
    var o: VOut;
    o.pos = u.view_proj * vec4<f32>(p, 1.0);
    o.n = n;
    o.c = c;
    return o;
}
@fragment fn fs(i: VOut) -> @location(0) vec4<f32> {
    if (dot(i.n, i.n) < 0.25) { return vec4<f32>(i.c, 1.0); }
    let k = 0.42 + 0.58 * max(dot(normalize(i.n), normalize(u.light.xyz)), 0.0);
    return vec4<f32>(i.c * k, 1.0);
}
"#;

/// Triangle-list geometry on the CPU side, rebuilt when the scene or the paths change.
#[derive(Default)]
struct Mesh {
    floats: Vec<f32>,
}

impl Mesh {
    fn vertex(&mut self, p: Vec3, n: Vec3, c: [f32; 3]) {
        self.floats.extend_from_slice(&[p.x, p.y, p.z, n.x, n.y, n.z, c[0], c[1], c[2]]);
    }

    /// A quad a-b-c-d (counter-clockwise seen from where `n` points), one flat normal.
    fn quad(&mut self, q: [Vec3; 4], n: Vec3, c: [f32; 3]) {
        for i in [0, 1, 2, 0, 2, 3] {
            self.vertex(q[i], n, c);
        }
    }

    /// A vertical prism over a convex footprint (scene x, z), from `y0` to `y1`: sides + top.
    fn prism(&mut self, footprint: &[[f32; 2]; 4], y0: f32, y1: f32, side: [f32; 3], top: [f32; 3]) {
        let centre = footprint.iter().fold(Vec3::ZERO, |a, p| a + Vec3::new(p[0], 0.0, p[1])) / 4.0;
        for i in 0..4 {
            let a = footprint[i];
            let b = footprint[(i + 1) % 4];
            let (pa, pb) = (Vec3::new(a[0], 0.0, a[1]), Vec3::new(b[0], 0.0, b[1]));
            let mut n = (pb - pa).cross(Vec3::Y).normalize_or_zero();
            if n.dot((pa + pb) * 0.5 - centre) < 0.0 {
                n = -n;
            }
            let y = |p: Vec3, h: f32| Vec3::new(p.x, h, p.z);
            self.quad([y(pa, y0), y(pb, y0), y(pb, y1), y(pa, y1)], n, side);
        }
        let t: Vec<Vec3> = footprint.iter().map(|p| Vec3::new(p[0], y1, p[1])).collect();
        self.quad([t[0], t[1], t[2], t[3]], Vec3::Y, top);
    }

    /// A flat ribbon along `points` (scene x, z) at height `y`, coloured per point.
    fn ribbon(&mut self, points: &[[f32; 2]], y: f32, width: f32, colour: impl Fn(f32) -> [f32; 3]) {
        let n = points.len();
        for i in 1..n {
            let (a, b) = (Vec3::new(points[i - 1][0], y, points[i - 1][1]), Vec3::new(points[i][0], y, points[i][1]));
            let along = b - a;
            if along.length_squared() < 1e-10 {
                continue;
            }
            let side = along.cross(Vec3::Y).normalize() * (width * 0.5);
            let (ca, cb) = (colour((i - 1) as f32 / (n - 1) as f32), colour(i as f32 / (n - 1) as f32));
            // Extend each segment by half a width so consecutive segments overlap at the joints.
            let ext = along.normalize() * (width * 0.5);
            let (a, b) = (a - ext * f32::from(i > 1), b + ext);
            for (p, c) in
                [(a - side, ca), (b - side, cb), (b + side, cb), (a - side, ca), (b + side, cb), (a + side, ca)]
            {
                self.vertex(p, Vec3::ZERO, c);
            }
        }
    }

    fn bytes(&self) -> Vec<u8> {
        self.floats.iter().flat_map(|f| f.to_le_bytes()).collect()
    }

    fn vertices(&self) -> u32 {
        (self.floats.len() / FLOATS_PER_VERTEX) as u32
    }
}

/// What one frame needs, cloneable into [`View3d::read_pixels`]'s future.
#[derive(Clone)]
struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    layout: wgpu::PipelineLayout,
    shader: wgpu::ShaderModule,
    uniforms: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

impl Gpu {
    fn pipeline(&self, format: wgpu::TextureFormat) -> wgpu::RenderPipeline {
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3];
        self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("view3d"),
            layout: Some(&self.layout),
            vertex: wgpu::VertexState {
                module: &self.shader,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: (FLOATS_PER_VERTEX * 4) as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &self.shader,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(format.into())],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    fn depth_view(&self, width: u32, height: u32) -> wgpu::TextureView {
        self.device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("view3d depth"),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&Default::default())
    }

    /// Records one frame of `vertices` into `target`.
    #[allow(clippy::too_many_arguments)]
    fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pipeline: &wgpu::RenderPipeline,
        target: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        vertices: &wgpu::Buffer,
        count: u32,
    ) {
        let [r, g, b] = BACKGROUND_RGB;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("view3d"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r: r as f64, g: g as f64, b: b as f64, a: 1.0 }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if count > 0 {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_vertex_buffer(0, vertices.slice(..));
            pass.draw(0..count, 0..1);
        }
    }
}

/// The 3D view on one canvas. Create it with `await View3d.create(canvas, prefer)`.
#[wasm_bindgen]
pub struct View3d {
    gpu: Gpu,
    backend: &'static str,
    canvas: HtmlCanvasElement,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    surface_pipeline: wgpu::RenderPipeline,
    depth: wgpu::TextureView,
    geometry: SceneGeometry,
    cutaway: bool,
    scene: Mesh,
    markers: Mesh,
    paths: Mesh,
    agents: Mesh,
    /// Orbit centre and a distance that shows the whole scene.
    centre: Vec3,
    radius: f32,
    vertices: Option<(wgpu::Buffer, u32)>,
    dirty: bool,
}

#[wasm_bindgen]
impl View3d {
    /// Sets up wgpu on `canvas`: WebGPU when the browser has a working adapter (unless `prefer`
    /// is `"webgl2"`), else WebGL2. `prefer = "webgpu"` fails instead of falling back. The
    /// error says what was tried.
    pub async fn create(canvas: HtmlCanvasElement, prefer: &str) -> Result<View3d, JsError> {
        let want_webgpu = prefer != "webgl2";
        let mut webgpu_error = String::from("not tried");
        if want_webgpu {
            if wgpu::util::is_browser_webgpu_supported().await {
                match Self::with_backend(canvas.clone(), wgpu::Backends::BROWSER_WEBGPU, "WebGPU").await {
                    Ok(view) => return Ok(view),
                    Err(e) => webgpu_error = e,
                }
            } else {
                webgpu_error = "no WebGPU adapter (navigator.gpu missing or requestAdapter gave none)".into();
            }
            if prefer == "webgpu" {
                return Err(JsError::new(&format!("WebGPU: {webgpu_error}")));
            }
        }
        Self::with_backend(canvas, wgpu::Backends::GL, "WebGL2")
            .await
            .map_err(|gl| JsError::new(&format!("no 3D backend works here. WebGPU: {webgpu_error}; WebGL2: {gl}")))
    }

    async fn with_backend(
        canvas: HtmlCanvasElement,
        backends: wgpu::Backends,
        name: &'static str,
    ) -> Result<View3d, String> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let webgl = backends == wgpu::Backends::GL;
        // WebGL2 needs the surface to pick the adapter; for WebGPU the canvas is touched only
        // once a device exists, so a failed WebGPU start leaves it free for WebGL2.
        let mut surface = None;
        if webgl {
            surface = Some(
                instance
                    .create_surface(wgpu::SurfaceTarget::Canvas(canvas.clone()))
                    .map_err(|e| format!("canvas surface: {e}"))?,
            );
        }
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::default(),
                force_fallback_adapter: false,
                compatible_surface: surface.as_ref(),
                apply_limit_buckets: false,
            })
            .await
            .map_err(|e| format!("adapter: {e}"))?;
        let limits = if webgl { wgpu::Limits::downlevel_webgl2_defaults() } else { wgpu::Limits::downlevel_defaults() };
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("view3d"),
                required_limits: limits.using_resolution(adapter.limits()),
                ..Default::default()
            })
            .await
            .map_err(|e| format!("device: {e}"))?;
        let surface = match surface {
            Some(s) => s,
            None => instance
                .create_surface(wgpu::SurfaceTarget::Canvas(canvas.clone()))
                .map_err(|e| format!("canvas surface: {e}"))?,
        };
        let (width, height) = (canvas.width().max(1), canvas.height().max(1));
        let mut config =
            surface.get_default_config(&adapter, width, height).ok_or("the canvas surface has no usable format")?;
        // A linear format keeps colours the same on both backends and in the readback.
        if let Some(f) = surface.get_capabilities(&adapter).formats.iter().find(|f| !f.is_srgb()) {
            config.format = *f;
        }
        surface.configure(&device, &config);

        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("view3d"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let bind_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("view3d"),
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
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("view3d"),
            bind_group_layouts: &[Some(&bind_layout)],
            immediate_size: 0,
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view3d uniforms"),
            size: 80,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("view3d"),
            layout: &bind_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }],
        });
        let gpu = Gpu { device, queue, layout, shader, uniforms, bind_group };
        let surface_pipeline = gpu.pipeline(config.format);
        let depth = gpu.depth_view(width, height);
        Ok(View3d {
            gpu,
            backend: name,
            canvas,
            surface,
            config,
            surface_pipeline,
            depth,
            geometry: SceneGeometry::default(),
            cutaway: false,
            scene: Mesh::default(),
            markers: Mesh::default(),
            paths: Mesh::default(),
            agents: Mesh::default(),
            centre: Vec3::ZERO,
            radius: 5.0,
            vertices: None,
            dirty: true,
        })
    }

    /// `"WebGPU"` or `"WebGL2"`.
    pub fn backend(&self) -> String {
        self.backend.to_string()
    }

    /// A camera distance (m) that shows the whole scene.
    pub fn default_distance(&self) -> f32 {
        self.radius * 2.1
    }

    /// The scene to draw (`SceneGeometry` JSON, from the main module's `World.geometry_json()`):
    /// floors per room, walls and lintels (doors are the gaps between them), furniture. Clears
    /// markers, paths and agents.
    pub fn set_scene_json(&mut self, geometry_json: &str) -> Result<(), JsError> {
        let g = SceneGeometry::from_json(geometry_json).map_err(|e| JsError::new(&e))?;
        let (min, max) = (glam::Vec2::from(g.min), glam::Vec2::from(g.max));
        self.centre = Vec3::new((min.x + max.x) * 0.5, 0.0, (min.y + max.y) * 0.5);
        self.radius = ((max - min).length() * 0.5).max(1.0);
        self.geometry = g;
        self.rebuild_scene();
        self.markers = Mesh::default();
        self.paths = Mesh::default();
        self.agents = Mesh::default();
        Ok(())
    }

    /// Wall cut-away: walls and lintels drawn only up to 0.5 m, so rooms seen from a low pitch
    /// are not hidden behind the walls in front of them. Furniture keeps its height.
    pub fn set_cutaway(&mut self, on: bool) {
        if self.cutaway != on {
            self.cutaway = on;
            self.rebuild_scene();
        }
    }

    pub fn cutaway(&self) -> bool {
        self.cutaway
    }

    /// The start (yellow post) and goal (red post, the sound source) markers, scene x, z.
    pub fn set_markers(&mut self, start_x: f32, start_z: f32, goal_x: f32, goal_z: f32) {
        let post = |x: f32, z: f32, r: f32| [[x - r, z - r], [x + r, z - r], [x + r, z + r], [x - r, z + r]];
        let mut m = Mesh::default();
        m.prism(&post(start_x, start_z, 0.15), 0.0, 0.6, START_RGB, START_RGB);
        m.prism(&post(goal_x, goal_z, 0.15), 0.0, 1.2, GOAL_RGB, GOAL_RGB);
        self.markers = m;
        self.dirty = true;
    }

    /// The trajectories: `flat_xz` holds all paths' (x, z) points concatenated, `lengths` the
    /// point count of each, `dark_light` six floats (0–1) per path: the ribbon's colour at its
    /// start (dark) and at its end (light), the map's palette. `shortest_xz` (may be empty) is
    /// drawn green below them.
    pub fn set_trajectories(&mut self, flat_xz: &[f32], lengths: &[u32], dark_light: &[f32], shortest_xz: &[f32]) {
        let mut m = Mesh::default();
        let shortest: Vec<[f32; 2]> = shortest_xz.chunks_exact(2).map(|p| [p[0], p[1]]).collect();
        m.ribbon(&shortest, 0.02, RIBBON_WIDTH_M * 1.6, |_| SHORTEST_RGB);
        let mut at = 0usize;
        for (k, &n) in lengths.iter().enumerate() {
            let end = (at + 2 * n as usize).min(flat_xz.len());
            let points: Vec<[f32; 2]> = flat_xz[at..end].chunks_exact(2).map(|p| [p[0], p[1]]).collect();
            at = end;
            let (dark, light) = match dark_light.get(6 * k..6 * k + 6) {
                Some(c) => ([c[0], c[1], c[2]], [c[3], c[4], c[5]]),
                None => ([0.03, 0.19, 0.42], [0.62, 0.79, 0.88]),
            };
            let shade = move |t: f32| [0, 1, 2].map(|i| dark[i] + (light[i] - dark[i]) * t);
            m.ribbon(&points, 0.04 + 0.004 * k as f32, RIBBON_WIDTH_M, shade);
        }
        self.paths = m;
        self.dirty = true;
    }

    /// The agents' current poses: `poses` holds (x, z, heading in degrees counter-clockwise
    /// from −Z, the sim's convention) per agent, `rgb` three floats (0–1) per agent. Each is
    /// drawn as an unlit post in its colour with a white nose pointing where it faces.
    pub fn set_agents(&mut self, poses: &[f32], rgb: &[f32]) {
        let mut m = Mesh::default();
        for (k, p) in poses.chunks_exact(3).enumerate() {
            let colour = match rgb.get(3 * k..3 * k + 3) {
                Some(c) => [c[0], c[1], c[2]],
                None => [0.2, 0.4, 0.9],
            };
            let (x, z, heading) = (p[0], p[1], p[2].to_radians());
            let r = 0.16;
            m.prism(&[[x - r, z - r], [x + r, z - r], [x + r, z + r], [x - r, z + r]], 0.0, 0.9, colour, colour);
            // Facing −Z at heading 0, turning counter-clockwise seen from above (+Y).
            let forward = glam::Vec2::new(-heading.sin(), -heading.cos());
            let side = glam::Vec2::new(-forward.y, forward.x);
            let tip = glam::Vec2::new(x, z) + forward * 0.45;
            let base = glam::Vec2::new(x, z) + forward * 0.1;
            let (a, b) = (base + side * 0.1, base - side * 0.1);
            m.prism(&[[a.x, a.y], [tip.x, tip.y], [tip.x, tip.y], [b.x, b.y]], 0.7, 0.9, NOSE_RGB, NOSE_RGB);
        }
        // Unlit (zero normals), so the post shows the agent's colour exactly, as on the map.
        for v in m.floats.chunks_exact_mut(FLOATS_PER_VERTEX) {
            v[3..6].fill(0.0);
        }
        self.agents = m;
        self.dirty = true;
    }

    /// Draws one frame to the canvas: orbit camera at `yaw`, `pitch` (radians) and `dist` (m)
    /// around the scene centre. Follows canvas size changes.
    pub fn render(&mut self, yaw: f32, pitch: f32, dist: f32) -> Result<(), JsError> {
        let (width, height) = (self.canvas.width().max(1), self.canvas.height().max(1));
        if (width, height) != (self.config.width, self.config.height) {
            self.config.width = width;
            self.config.height = height;
            self.surface.configure(&self.gpu.device, &self.config);
            self.depth = self.gpu.depth_view(width, height);
        }
        self.upload(yaw, pitch, dist, width, height);
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return Ok(()),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.gpu.device, &self.config);
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                return Err(JsError::new(&format!("{}: the canvas surface failed validation", self.backend)))
            }
        };
        let view = frame.texture.create_view(&Default::default());
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        if let Some((buffer, count)) = &self.vertices {
            self.gpu.encode(&mut encoder, &self.surface_pipeline, &view, &self.depth, buffer, *count);
        }
        self.gpu.queue.submit([encoder.finish()]);
        self.gpu.queue.present(frame);
        Ok(())
    }

    /// Renders the same frame as [`View3d::render`] into an offscreen RGBA8 texture of the
    /// canvas's size and resolves to its pixels (`Uint8Array`, rows top to bottom, 4 bytes
    /// per pixel, `width * height * 4` long).
    pub fn read_pixels(&mut self, yaw: f32, pitch: f32, dist: f32) -> js_sys::Promise {
        let (width, height) = (self.canvas.width().max(1), self.canvas.height().max(1));
        self.upload(yaw, pitch, dist, width, height);
        let gpu = self.gpu.clone();
        let vertices = self.vertices.clone();
        wasm_bindgen_futures::future_to_promise(async move {
            let pixels = read_back(&gpu, vertices, width, height).await.map_err(|e| JsValue::from(js_error(e)))?;
            Ok(js_sys::Uint8Array::from(pixels.as_slice()).into())
        })
    }
}

impl View3d {
    fn rebuild_scene(&mut self) {
        let g = &self.geometry;
        let mut mesh = Mesh::default();
        for (i, f) in g.floors.iter().enumerate() {
            let (a, b) = (f.min, f.max);
            let q = [
                Vec3::new(a[0], 0.0, a[1]),
                Vec3::new(a[0], 0.0, b[1]),
                Vec3::new(b[0], 0.0, b[1]),
                Vec3::new(b[0], 0.0, a[1]),
            ];
            mesh.quad(q, Vec3::Y, FLOOR_RGB[i % 2]);
        }
        for solid in &g.solids {
            let (side, top) = match solid.kind {
                SolidKind::Wall | SolidKind::Lintel => (WALL_RGB, WALL_TOP_RGB),
                SolidKind::Furniture => (FURNITURE_RGB, FURNITURE_RGB),
            };
            let (y0, mut y1) = (solid.y0, solid.y1);
            if self.cutaway && solid.kind != SolidKind::Furniture {
                if y0 >= CUTAWAY_HEIGHT_M {
                    continue; // a lintel: entirely above the cut
                }
                y1 = y1.min(CUTAWAY_HEIGHT_M);
            }
            mesh.prism(&solid.corners, y0, y1, side, top);
        }
        self.scene = mesh;
        self.dirty = true;
    }

    /// Uploads the camera and, when changed, the geometry.
    fn upload(&mut self, yaw: f32, pitch: f32, dist: f32, width: u32, height: u32) {
        if self.dirty {
            let mut all = Vec::new();
            let meshes = [&self.scene, &self.markers, &self.paths, &self.agents];
            for m in meshes {
                all.extend(m.bytes());
            }
            let count = meshes.iter().map(|m| m.vertices()).sum::<u32>();
            self.vertices = (count > 0).then(|| {
                let buffer = self.gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("view3d vertices"),
                    contents: &all,
                    usage: wgpu::BufferUsages::VERTEX,
                });
                (buffer, count)
            });
            self.dirty = false;
        }
        let pitch = pitch.clamp(0.05, 1.55);
        let dist = dist.max(0.5);
        let eye = self.centre + dist * Vec3::new(pitch.cos() * yaw.sin(), pitch.sin(), pitch.cos() * yaw.cos());
        let view = look_at(eye, self.centre);
        let proj = perspective(50f32.to_radians(), width as f32 / height as f32, 0.05, dist * 4.0 + 50.0);
        let mut data: Vec<f32> = (proj * view).to_cols_array().to_vec();
        data.extend_from_slice(&[0.35, 1.0, 0.55, 0.0]);
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        self.gpu.queue.write_buffer(&self.gpu.uniforms, 0, &bytes);
    }
}

/// Right-handed view matrix looking from `eye` at `target`, y up.
fn look_at(eye: Vec3, target: Vec3) -> Mat4 {
    let f = (target - eye).normalize();
    let s = f.cross(Vec3::Y).normalize();
    let u = s.cross(f);
    Mat4::from_cols(
        Vec4::new(s.x, u.x, -f.x, 0.0),
        Vec4::new(s.y, u.y, -f.y, 0.0),
        Vec4::new(s.z, u.z, -f.z, 0.0),
        Vec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

/// Right-handed perspective projection to wgpu's 0..1 depth range.
fn perspective(fov_y: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
    let h = 1.0 / (fov_y * 0.5).tan();
    let r = far / (near - far);
    Mat4::from_cols(
        Vec4::new(h / aspect, 0.0, 0.0, 0.0),
        Vec4::new(0.0, h, 0.0, 0.0),
        Vec4::new(0.0, 0.0, r, -1.0),
        Vec4::new(0.0, 0.0, r * near, 0.0),
    )
}

async fn read_back(
    gpu: &Gpu,
    vertices: Option<(wgpu::Buffer, u32)>,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, String> {
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("view3d readback"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: READBACK_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    let depth = gpu.depth_view(width, height);
    let pipeline = gpu.pipeline(READBACK_FORMAT);
    let row = (width * 4).div_ceil(256) * 256;
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("view3d readback"),
        size: (row * height) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    let (vbuf, count) = match &vertices {
        Some((b, n)) => (Some(b), *n),
        None => (None, 0),
    };
    match vbuf {
        Some(b) => gpu.encode(&mut encoder, &pipeline, &view, &depth, b, count),
        None => {
            let empty = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size: 64,
                usage: wgpu::BufferUsages::VERTEX,
                mapped_at_creation: false,
            });
            gpu.encode(&mut encoder, &pipeline, &view, &depth, &empty, 0)
        }
    }
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(height) },
        },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    gpu.queue.submit([encoder.finish()]);
    let done: Rc<Cell<Option<Result<(), String>>>> = Rc::new(Cell::new(None));
    let flag = done.clone();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| flag.set(Some(r.map_err(|e| e.to_string()))));
    // WebGPU maps from the browser's event loop, WebGL2 when polled: do both until done.
    for _ in 0..1000 {
        let _ = gpu.device.poll(wgpu::PollType::Poll);
        if let Some(r) = done.take() {
            r.map_err(|e| format!("readback map failed: {e}"))?;
            let data = buffer.slice(..).get_mapped_range().map_err(|e| format!("readback range: {e}"))?;
            let mut out = Vec::with_capacity((width * height * 4) as usize);
            for y in 0..height {
                let start = (y * row) as usize;
                out.extend_from_slice(&data[start..start + (width * 4) as usize]);
            }
            return Ok(out);
        }
        sleep_ms(5).await;
    }
    Err("readback timed out after 5 s".into())
}

async fn sleep_ms(ms: i32) {
    let promise = js_sys::Promise::new(&mut |resolve, _| {
        if let Some(w) = web_sys::window() {
            let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, ms);
        } else {
            let _ = resolve.call0(&JsValue::NULL);
        }
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}
