//! Host side of `shaders/raycast.wgsl`: the GPU twin of the CPU ray caster (`crate::raycast`).
//!
//! The CPU builds what both walks need (face adjacency, boundary BVH, the exact convexity test, the
//! tet the eye is in) once, through `Raycaster`; this file packs it into the layouts of
//! `crate::layout`, uploads it, runs one invocation per pixel and reads back the image and the
//! counters. Every buffer is checked against the device's limits first, so a mesh too large for one
//! binding is refused with the sizes and the limit named, never a validation panic.

use super::common::{cached_pipeline, map_read, numbered_entries, scoped, storage, FrameOutput, Timer};
use super::table::{GpuTable, TableKind};
use super::GpuContext;
use crate::camera::Camera;
use crate::image::Image;
use crate::layout::{self, BoundaryFace, IsoLayerLayout, LightLayout, WalkCamera, WalkCounters, WalkParams, WalkRun};
use crate::mesh::split::TET_FACES;
use crate::mesh::Association;
use crate::optics::context::ContextKind;
use crate::optics::MAX_ISO_LAYERS;
use crate::raycast::occlusion::{self, Occlusion, OcclusionStart};
use crate::raycast::vertex_light::LightStats;
use crate::raycast::{eye_start, RaycastSettings, Raycaster, RenderStats, Run, Start};
use crate::render::deep::DeepImage;
use crate::{Error, Result};
use web_time::Instant;
use wgpu::util::DeviceExt;

/// The storage buffers the walk binds in one stage with its runs (those of distributed rendering,
/// bindings 20 to 22) and without them.
pub const WALK_STORAGE_BUFFERS: [u32; 2] = [13, 10];

/// Whether `gpu` binds the walk's runs: where it allows 13 storage buffers a stage (native drivers);
/// a browser's WebGPU allows 10 (Chromium), and walks without them.
pub fn binds_runs(gpu: &GpuContext) -> bool {
    gpu.limits.max_storage_buffers_per_shader_stage >= WALK_STORAGE_BUFFERS[0]
}

/// The runs' bindings, and the private stand-ins of a walk without them: `close_run` is reached only
/// where `FLAG_RUNS` is set, which such a walk never sets.
const RUN_BINDINGS: [(&str, &str); 3] = [
    ("@group(0) @binding(20) var<storage, read_write> runs: array<WalkRun>;", "var<private> runs: array<WalkRun, 1>;"),
    ("@group(0) @binding(21) var<storage, read_write> run_counts: array<u32>;", "var<private> run_counts: array<u32, 1>;"),
    ("@group(0) @binding(22) var<storage, read> run_offsets: array<u32>;", "var<private> run_offsets: array<u32, 2>;"),
];

/// The shader: the shared layouts and stages, then the walk (WGSL has no includes); with the runs'
/// bindings (`runs`) or without (`binds_runs`).
pub fn shader_source(table: TableKind, runs: bool) -> String {
    let walk = if runs {
        include_str!("../../shaders/raycast.wgsl").to_string()
    } else {
        RUN_BINDINGS.iter().fold(include_str!("../../shaders/raycast.wgsl").to_string(), |source, (bound, private)| {
            assert!(source.contains(bound), "raycast.wgsl declares {bound}");
            source.replace(bound, private)
        })
    };
    [
        include_str!("../../shaders/common/layout.wgsl"),
        include_str!("../../shaders/common/dispatch.wgsl"),
        include_str!("../../shaders/common/plucker.wgsl"),
        include_str!("../../shaders/common/preintegration.wgsl"),
        include_str!("../../shaders/common/scalar_axis.wgsl"),
        if table.is_texture() { include_str!("../../shaders/common/table_texture.wgsl") } else { include_str!("../../shaders/common/table_buffer.wgsl") },
        include_str!("../../shaders/common/shading.wgsl"),
        include_str!("../../shaders/common/basis.wgsl"),
        include_str!("../../shaders/common/iso_layer.wgsl"),
        include_str!("../../shaders/common/context.wgsl"),
        include_str!("../../shaders/common/bvh.wgsl"),
        &walk,
    ]
    .join("\n")
}

/// The CPU's `RenderStats` and what only the GPU has.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct GpuRenderStats {
    #[serde(flatten)]
    pub render: RenderStats,
    /// The adapter, its driver and backend.
    pub adapter: String,
    /// The walk alone, from timestamp queries (absent where the adapter has none).
    pub gpu_ms: Option<f64>,
    /// Packing and uploading the mesh (once per mesh, not part of `ms`).
    pub upload_ms: f64,
    /// Device memory of the walk's mesh data (vertices, cells, cell values, BVH, boundary), per tet.
    pub device_bytes_per_tet: f64,
    /// How the table was read: buffer, texture-f16 or texture-f32.
    pub gpu_table: &'static str,
}

pub struct GpuRaycaster<'a> {
    gpu: &'a GpuContext,
    mesh: &'a crate::TetMesh,
    vertices: wgpu::Buffer,
    cells: wgpu::Buffer,
    cell_values: wgpu::Buffer,
    nodes: wgpu::Buffer,
    boundary: wgpu::Buffer,
    /// With smooth isosurfaces, the vertex gradients (12 bytes a vertex); else one placeholder.
    vertex_gradients: wgpu::Buffer,
    /// What the passes that keep no runs bind there.
    no_runs: RunBuffers,
    node_count: u32,
    flags: u32,
    isos: Vec<IsoLayerLayout>,
    host_bytes: usize,
    device_bytes: u64,
    setup_ms: f64,
    upload_ms: f64,
    reentry_slack: f32,
    /// Where the walk is confined to the visible part (`Raycaster::with_empty_space`).
    empty_space: Option<crate::raycast::EmptySpaceStats>,
}

impl<'a> GpuRaycaster<'a> {
    /// Pack `caster`'s mesh, field, BVH and isosurfaces for the GPU walk and upload them.
    pub fn new(gpu: &'a GpuContext, caster: &Raycaster<'a>) -> Result<GpuRaycaster<'a>> {
        let start = Instant::now();
        let (mesh, field, bvh, convex, isos) = caster.parts();
        let point_field = field.association == Association::Point;
        let vertices = layout::walk_vertices(mesh, field);
        let cells = layout::walk_cells(mesh.tets(), &caster.walk_links(), caster.feature_edges(), caster.piece());
        let boundary: Vec<BoundaryFace> = bvh
            .faces
            .iter()
            .map(|&tf| {
                let (tet, face) = ((tf / 4) as usize, (tf % 4) as usize);
                let t = mesh.tets()[tet];
                BoundaryFace { ids: TET_FACES[face].map(|k| t[k]), tet: tet as u32 }
            })
            .collect();
        let cell_values = layout::cell_values(field);
        let (lo, hi) = mesh.bounds();
        let mut flags = if convex { layout::FLAG_CONVEX } else { 0 };
        if !point_field {
            flags |= layout::FLAG_CELL_FIELD;
        }
        flags |= match caster.context() {
            ContextKind::None => 0,
            ContextKind::Surface => layout::FLAG_CONTEXT_SURFACE,
            ContextKind::Outline => layout::FLAG_CONTEXT_OUTLINE,
        };
        let gradients = caster.iso_normals().vertex_gradients().filter(|_| point_field && !isos.is_empty());
        if gradients.is_some() {
            flags |= layout::FLAG_SMOOTH_ISOS;
        }
        let isos = isos.iter().map(IsoLayerLayout::of).collect();
        let device_bytes = [
            gradients.map_or(0, std::mem::size_of_val),
            std::mem::size_of_val(vertices.as_slice()),
            std::mem::size_of_val(cells.as_slice()),
            std::mem::size_of_val(cell_values),
            std::mem::size_of_val(bvh.nodes.as_slice()),
            std::mem::size_of_val(boundary.as_slice()),
        ]
        .iter()
        .sum::<usize>() as u64;
        let out = GpuRaycaster {
            vertices: storage(gpu, "the vertices", &vertices)?,
            cells: storage(gpu, "the walk cells (20 bytes per tet)", &cells)?,
            cell_values: storage(gpu, "the cell field", cell_values)?,
            nodes: storage(gpu, "the boundary BVH", &bvh.nodes)?,
            boundary: storage(gpu, "the boundary faces", &boundary)?,
            vertex_gradients: storage(gpu, "the vertex gradients (12 bytes per vertex)", gradients.unwrap_or(&[[0.0; 3]]))?,
            no_runs: RunBuffers::new(gpu, &[0, 0], 1)?,
            node_count: bvh.nodes.len() as u32,
            gpu,
            mesh,
            flags,
            isos,
            host_bytes: caster.memory_bytes(),
            device_bytes,
            setup_ms: caster.setup_ms(),
            upload_ms: 0.0,
            // f32 depths round to about 1e-7 of the distance from the eye: the re-entry search starts
            // that far, with margin, before a boundary exit (the CPU's f64 walk uses 1e-9).
            reentry_slack: (1e-5 * (hi - lo).length()) as f32,
            empty_space: caster.empty_space().cloned(),
        };
        Ok(GpuRaycaster { upload_ms: start.elapsed().as_secs_f64() * 1e3, ..out })
    }

    /// Render `camera` with `table` (uploaded by `GpuTable::upload`).
    pub fn render(&self, camera: &Camera, table: &GpuTable, settings: RaycastSettings) -> Result<(Image, GpuRenderStats)> {
        let begin = Instant::now();
        let output = self.submit(camera, table, settings)?;
        let (out, counts, gpu_ms): (Image, WalkCounters, Option<f64>) = output.read(self.gpu)?;
        Ok((out, self.stats(camera, table, counts, begin.elapsed().as_secs_f64() * 1e3, gpu_ms)))
    }

    /// `render` where nothing may wait for the device (the browser): the frame is read back through
    /// the event loop.
    #[cfg(target_arch = "wasm32")]
    pub async fn render_async(&self, camera: &Camera, table: &GpuTable, settings: RaycastSettings) -> Result<(Image, GpuRenderStats)> {
        let begin = Instant::now();
        let output = self.submit(camera, table, settings)?;
        let (out, counts, gpu_ms): (Image, WalkCounters, Option<f64>) = output.read_async(self.gpu).await?;
        Ok((out, self.stats(camera, table, counts, begin.elapsed().as_secs_f64() * 1e3, gpu_ms)))
    }

    /// Encode and submit a frame's walk; its outputs, to be read back.
    fn submit(&self, camera: &Camera, table: &GpuTable, settings: RaycastSettings) -> Result<FrameOutput> {
        let gpu = self.gpu;
        let output = FrameOutput::new(gpu, camera.width, camera.height, &WalkCounters::default())?;
        let frame = self.frame_buffers(camera, table, &settings, false)?;
        let runs = binds_runs(gpu);
        let pipeline = cached_pipeline(gpu, &gpu.raycast_pipelines[table.kind.is_texture() as usize], "raycast.wgsl", "raycast", || shader_source(table.kind, runs))?;
        scoped(gpu, "running the raycast shader", || {
            let mut entries = frame.entries(runs.then_some(&self.no_runs));
            entries.extend(table.bind_entries());
            entries.push(wgpu::BindGroupEntry { binding: 8, resource: output.image.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 9, resource: output.counters.as_entire_binding() });
            let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("raycast"), layout: &pipeline.get_bind_group_layout(0), entries: &entries });
            let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("raycast") });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("raycast"), timestamp_writes: output.timer.as_ref().map(Timer::writes) });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(camera.width.div_ceil(8), camera.height.div_ceil(8), 1);
            }
            output.copy_out(&mut encoder);
            gpu.queue.submit([encoder.finish()]);
        })?;
        Ok(output)
    }

    /// `Raycaster::render_runs` on the device with `table`: each pixel's stretches inside the mesh
    /// as runs, walked without early termination (`raycast_runs`). The first pass has room for
    /// `slots` runs a pixel (fewer where one binding would not hold them, `RUN_SLOTS` by default);
    /// where any pixel had more, the frame is walked again with room for every pixel's count. Also
    /// how many pixels overflowed the first pass. Never a run dropped: where even the second pass's
    /// runs do not fit one binding, an error names how many.
    pub fn render_runs(&self, camera: &Camera, table: &GpuTable, settings: RaycastSettings, slots: u32) -> Result<(DeepImage, GpuRenderStats, usize)> {
        if !binds_runs(self.gpu) {
            return Err(Error::Gpu(format!(
                "{}: a distributed render keeps runs, which need {} storage buffers per shader stage; the adapter allows {}: use --backend cpu",
                self.gpu.describe(),
                WALK_STORAGE_BUFFERS[0],
                self.gpu.limits.max_storage_buffers_per_shader_stage
            )));
        }
        let begin = Instant::now();
        let pixels = camera.width as usize * camera.height as usize;
        let limit = self.gpu.limits.max_storage_buffer_binding_size.min(self.gpu.limits.max_buffer_size);
        let run_bytes = std::mem::size_of::<WalkRun>() as u64;
        let room = (limit / (pixels as u64 * run_bytes)).clamp(1, slots.max(1) as u64) as u32;
        let even: Vec<u32> = (0..=pixels as u32).map(|p| p * room).collect();
        let (mut counts, mut walked, mut steps) = self.walk_runs(camera, table, &settings, &even)?;
        let overflowed = counts.iter().filter(|&&c| c > room).count();
        let offsets = if overflowed == 0 {
            even
        } else {
            let mut exact = Vec::with_capacity(pixels + 1);
            let mut total = 0u64;
            exact.push(0);
            for &c in &counts {
                total += c as u64;
                exact.push(u32::try_from(total).unwrap_or(u32::MAX));
            }
            if total * run_bytes > limit {
                return Err(Error::Gpu(format!(
                    "{}: {overflowed} pixels had more runs than the first pass's room of {room} a pixel, and the frame's {total} runs need {:.1} MiB in one binding, more than the {:.1} MiB it allows: render fewer pixels, use more ranks, or use --backend cpu",
                    self.gpu.describe(),
                    (total * run_bytes) as f64 / 1048576.0,
                    limit as f64 / 1048576.0
                )));
            }
            let first = counts;
            let second = self.walk_runs(camera, table, &settings, &exact)?;
            if second.0 != first {
                return Err(Error::Gpu(format!("{}: the second pass of a deep render walked other runs than the first", self.gpu.describe())));
            }
            (counts, walked) = (second.0, second.1);
            steps = second_pass(steps, second.2);
            exact
        };
        let deep = deep_image(camera, &counts, &offsets, &walked);
        let stats = self.stats(camera, table, steps, begin.elapsed().as_secs_f64() * 1e3, None);
        Ok((deep, stats, overflowed))
    }

    /// One `raycast_runs` pass with room for pixel p's runs at `offsets[p]..offsets[p + 1]`: every
    /// pixel's count of runs (past its room too), the runs, the walk's counters.
    fn walk_runs(&self, camera: &Camera, table: &GpuTable, settings: &RaycastSettings, offsets: &[u32]) -> Result<(Vec<u32>, Vec<WalkRun>, WalkCounters)> {
        let gpu = self.gpu;
        let pixels = offsets.len() as u64 - 1;
        let frame = self.frame_buffers(camera, table, settings, true)?;
        let runs = RunBuffers::new(gpu, offsets, pixels)?;
        let counters = super::common::zeroed(gpu, "the walk's counters", std::mem::size_of::<WalkCounters>() as u64)?;
        let pipeline = cached_pipeline(gpu, &gpu.raycast_runs_pipelines[table.kind.is_texture() as usize], "raycast.wgsl", "raycast_runs", || shader_source(table.kind, true))?;
        let run_bytes = runs.runs.size();
        let (run_readback, count_readback, counter_readback) = (
            super::common::readback(gpu, "the runs", run_bytes),
            super::common::readback(gpu, "the run counts", pixels * 4),
            super::common::readback(gpu, "the walk's counters", 16),
        );
        scoped(gpu, "running the raycast_runs shader", || {
            let mut entries = frame.entries(Some(&runs));
            entries.extend(table.bind_entries());
            entries.push(wgpu::BindGroupEntry { binding: 9, resource: counters.as_entire_binding() });
            let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("raycast_runs"), layout: &pipeline.get_bind_group_layout(0), entries: &entries });
            let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("raycast_runs") });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("raycast_runs"), timestamp_writes: None });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(camera.width.div_ceil(8), camera.height.div_ceil(8), 1);
            }
            encoder.copy_buffer_to_buffer(&runs.runs, 0, &run_readback, 0, run_bytes);
            encoder.copy_buffer_to_buffer(&runs.counts, 0, &count_readback, 0, pixels * 4);
            encoder.copy_buffer_to_buffer(&counters, 0, &counter_readback, 0, 16);
            gpu.queue.submit([encoder.finish()]);
        })?;
        let counts: Vec<u32> = bytemuck::pod_collect_to_vec(&map_read(gpu, &count_readback)?);
        let walked: Vec<WalkRun> = bytemuck::pod_collect_to_vec(&map_read(gpu, &run_readback)?);
        let totals: WalkCounters = bytemuck::pod_read_unaligned(&map_read(gpu, &counter_readback)?);
        Ok((counts, walked, totals))
    }

    /// The uniforms of a frame of `camera` (the walk's parameters, with `FLAG_RUNS` and no early
    /// termination for `keep_runs`) and the bindings every frame shares.
    fn frame_buffers(&self, camera: &Camera, table: &GpuTable, settings: &RaycastSettings, keep_runs: bool) -> Result<FrameBuffers<'_>> {
        let gpu = self.gpu;
        let start = match eye_start(self.mesh, camera) {
            Start::Inside { tet, weights } => Some((tet, self.mesh.tets()[tet as usize], weights)),
            Start::Outside => None,
        };
        let mut isos: [IsoLayerLayout; MAX_ISO_LAYERS] = [bytemuck::Zeroable::zeroed(); MAX_ISO_LAYERS];
        isos[..self.isos.len()].copy_from_slice(&self.isos);
        let mut flags = self.flags | if settings.shading.is_some() { layout::FLAG_SHADE } else { 0 } | if settings.light.per_vertex().is_some() { layout::FLAG_SHADOWS } else { 0 };
        if keep_runs {
            flags |= layout::FLAG_RUNS;
        }
        let params = WalkParams {
            table: table.header,
            // Opacity never reaches 2: a deep walk goes through the whole mesh.
            early_termination: if keep_runs { 2.0 } else { settings.early_termination as f32 },
            max_steps: settings.max_steps,
            reentry_slack: self.reentry_slack,
            flags,
            iso_count: self.isos.len() as u32,
            node_count: self.node_count,
            _pad: [0; 2],
            light: LightLayout::of(settings.shading.as_ref()),
            isos,
        };
        let vertex_light = storage(gpu, "the vertex light", settings.light.per_vertex().unwrap_or(&[[1.0; 2]]))?;
        let (camera_buffer, params_buffer) = scoped(gpu, "allocating the frame's uniforms", || {
            let uniform = |label: &str, bytes: &[u8]| gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: bytes, usage: wgpu::BufferUsages::UNIFORM });
            (uniform("camera", bytemuck::bytes_of(&WalkCamera::new(camera, self.mesh.origin(), start))), uniform("walk", bytemuck::bytes_of(&params)))
        })?;
        Ok(FrameBuffers { walk: self, camera: camera_buffer, params: params_buffer, vertex_light })
    }

    /// A frame's statistics from the walk's counters, `ms` on the wall and `gpu_ms` on the device.
    fn stats(&self, camera: &Camera, table: &GpuTable, counts: WalkCounters, ms: f64, gpu_ms: Option<f64>) -> GpuRenderStats {
        let steps = counts.tet_steps();
        let render = RenderStats {
            ms,
            rays: camera.width as u64 * camera.height as u64,
            tet_steps: steps,
            lost_rays: counts.lost_rays as u64,
            stuck_rays: counts.stuck_rays as u64,
            million_steps_per_s: steps as f64 / (gpu_ms.unwrap_or(ms) * 1e3),
            bytes_per_tet: (self.host_bytes as u64 + table.bytes()) as f64 / self.mesh.tet_count() as f64,
            setup_ms: self.setup_ms,
            convex: self.flags & layout::FLAG_CONVEX != 0,
            empty_space: self.empty_space.clone(),
        };
        GpuRenderStats {
            render,
            adapter: self.gpu.describe(),
            gpu_ms,
            upload_ms: self.upload_ms,
            device_bytes_per_tet: self.device_bytes as f64 / self.mesh.tet_count() as f64,
            gpu_table: table.kind.name(),
        }
    }
}

/// Runs a pixel the first pass of a deep render has room for (`GpuRaycaster::render_runs`): 32 bytes
/// each, 128 MiB at 1024 x 1024 a rank (a bisected piece's pixels have 1 to 3). A pixel with more is
/// counted and the frame walked again.
pub const RUN_SLOTS: u32 = 4;

/// A frame's uniforms and the mesh's bindings, as every entry point of the walk binds them.
struct FrameBuffers<'w> {
    walk: &'w GpuRaycaster<'w>,
    camera: wgpu::Buffer,
    params: wgpu::Buffer,
    vertex_light: wgpu::Buffer,
}

impl FrameBuffers<'_> {
    /// Bindings 0 to 6, 14, 19 and `runs`' 20 to 22 where the walk binds them (the table's and the
    /// outputs' are the caller's).
    fn entries<'b>(&'b self, runs: Option<&'b RunBuffers>) -> Vec<wgpu::BindGroupEntry<'b>> {
        let w = self.walk;
        let mut entries = numbered_entries(&[&self.camera, &self.params, &w.vertices, &w.cells, &w.cell_values, &w.nodes, &w.boundary]);
        entries.push(wgpu::BindGroupEntry { binding: 14, resource: self.vertex_light.as_entire_binding() });
        entries.push(wgpu::BindGroupEntry { binding: 19, resource: w.vertex_gradients.as_entire_binding() });
        entries.extend(runs.into_iter().flat_map(RunBuffers::entries));
        entries
    }
}

/// The walk's runs (bindings 20 to 22): room for pixel p's at `offsets[p]..offsets[p + 1]`, and each
/// pixel's count. Every entry point of `raycast.wgsl` reaches them through `cast_ray`, so a pass
/// that keeps none binds a placeholder.
struct RunBuffers {
    runs: wgpu::Buffer,
    counts: wgpu::Buffer,
    offsets: wgpu::Buffer,
}

impl RunBuffers {
    fn new(gpu: &GpuContext, offsets: &[u32], pixels: u64) -> Result<RunBuffers> {
        let room = *offsets.last().expect("offsets end with the total") as u64;
        Ok(RunBuffers {
            runs: super::common::zeroed(gpu, "the runs (32 bytes each)", room.max(1) * std::mem::size_of::<WalkRun>() as u64)?,
            counts: super::common::zeroed(gpu, "the run counts", pixels * 4)?,
            offsets: storage(gpu, "the run offsets", offsets)?,
        })
    }

    fn entries(&self) -> [wgpu::BindGroupEntry<'_>; 3] {
        [
            wgpu::BindGroupEntry { binding: 20, resource: self.runs.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 21, resource: self.counts.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 22, resource: self.offsets.as_entire_binding() },
        ]
    }
}

/// The counters of a frame walked twice: the second pass's rays (the runs kept are its), both
/// passes' steps (the work done).
fn second_pass(first: WalkCounters, second: WalkCounters) -> WalkCounters {
    let steps = first.tet_steps() + second.tet_steps();
    WalkCounters { steps_lo: steps as u32, steps_hi: (steps >> 32) as u32, ..second }
}

/// The deep image of a pass whose pixel p holds `counts[p]` runs at `walked[offsets[p]..]`.
fn deep_image(camera: &Camera, counts: &[u32], offsets: &[u32], walked: &[WalkRun]) -> DeepImage {
    let mut deep_offsets = Vec::with_capacity(counts.len() + 1);
    let mut runs = Vec::with_capacity(counts.iter().map(|&c| c as usize).sum());
    deep_offsets.push(0);
    for (p, &c) in counts.iter().enumerate() {
        let at = offsets[p] as usize;
        runs.extend(walked[at..at + c as usize].iter().map(|r| Run { t_in: r.t_in as f64, t_out: r.t_out as f64, rgba: r.rgba.map(|v| v as f64) }));
        deep_offsets.push(runs.len());
    }
    DeepImage { width: camera.width, height: camera.height, offsets: deep_offsets, runs }
}

impl GpuRaycaster<'_> {
    /// `Raycaster::vertex_light` on the device: the mean transmittance toward `directions` at each
    /// of `points` (the shadow rays' ends, `Raycaster::light_points`), with `table` (a buffer), rays
    /// stopping at `max_alpha`.
    pub fn vertex_light(&self, points: &[glam::DVec3], directions: &[glam::DVec3], table: &GpuTable, max_alpha: f64) -> Result<(Vec<f32>, LightStats)> {
        let point_words: Vec<[f32; 4]> = points.iter().map(|&p| corner(p)).collect();
        let ends = storage(self.gpu, "the shadow rays' ends", &point_words)?;
        let pass = self.light_pass_params(points.len(), directions, 0.0);
        self.light_pass("vertex_light_pass", &pass, (16, &ends), table, max_alpha)
    }

    /// `Raycaster::vertex_occlusion` on the device: the mean transmittance within `occlusion.radius`
    /// over the hemisphere of each start, with `table` (a buffer).
    pub fn vertex_occlusion(&self, starts: &[OcclusionStart], occlusion: Occlusion, table: &GpuTable) -> Result<(Vec<f32>, LightStats)> {
        let layouts: Vec<layout::OcclusionStartLayout> = starts
            .iter()
            .map(|s| {
                let ids = if s.tet == layout::NO_START { [0; 4] } else { self.mesh.tets()[s.tet as usize] };
                layout::OcclusionStartLayout { point: s.point.as_vec3().to_array(), tet: s.tet, normal: s.normal.as_vec3().to_array(), _pad: 0, ids, weights: s.weights.map(|w| w as f32) }
            })
            .collect();
        let buffer = storage(self.gpu, "the occlusion rays' starts", &layouts)?;
        let pass = self.light_pass_params(starts.len(), &occlusion::hemisphere(), occlusion.radius as f32);
        self.light_pass("vertex_occlusion_pass", &pass, (18, &buffer), table, occlusion.max_alpha)
    }

    /// The parameters of a light pass over `count` vertices with `directions` (at most
    /// `SOFT_LIGHT_DIRECTIONS`) and, for occlusion, its `radius`.
    fn light_pass_params(&self, count: usize, directions: &[glam::DVec3], radius: f32) -> layout::LightPassParams {
        let (lo, hi) = self.mesh.bounds();
        let origin = self.mesh.origin();
        let mut dirs = [[0f32; 4]; crate::raycast::vertex_light::SOFT_LIGHT_DIRECTIONS];
        for (d, &l) in dirs.iter_mut().zip(directions) {
            *d = corner(l);
        }
        layout::LightPassParams {
            count: count as u32,
            directions: directions.len().min(dirs.len()) as u32,
            margin: (1e-3 * (hi - lo).length()) as f32,
            radius,
            lo: corner(lo - origin),
            hi: corner(hi - origin),
            dirs,
        }
    }

    /// Run the light pass `entry` of `shaders/raycast.wgsl` with `pass` and its rays' starts
    /// (`starts`: binding, buffer): the mean transmittance at each vertex, rays stopping at
    /// `max_alpha`.
    fn light_pass(&self, entry: &'static str, pass: &layout::LightPassParams, starts: (u32, &wgpu::Buffer), table: &GpuTable, max_alpha: f64) -> Result<(Vec<f32>, LightStats)> {
        let gpu = self.gpu;
        let begin = Instant::now();
        let count = pass.count as u64;
        // The walk of the volume alone: no layers, no light of its own.
        let params = WalkParams {
            table: table.header,
            early_termination: max_alpha as f32,
            max_steps: 1 << 20,
            reentry_slack: self.reentry_slack,
            flags: self.flags & (layout::FLAG_CONVEX | layout::FLAG_CELL_FIELD),
            iso_count: 0,
            node_count: self.node_count,
            _pad: [0; 2],
            light: bytemuck::Zeroable::zeroed(),
            isos: [bytemuck::Zeroable::zeroed(); MAX_ISO_LAYERS],
        };
        let camera = WalkCamera { start_tet: layout::NO_START, ..bytemuck::Zeroable::zeroed() };
        let uniform = |label: &str, bytes: &[u8]| gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: bytes, usage: wgpu::BufferUsages::UNIFORM });
        let (camera_buffer, params_buffer, pass_buffer) = scoped(gpu, "allocating the light pass's uniforms", || (uniform("camera", bytemuck::bytes_of(&camera)), uniform("walk", bytemuck::bytes_of(&params)), uniform("light pass", bytemuck::bytes_of(pass))))?;
        let out = super::common::zeroed(gpu, "the vertex light", count * 4)?;
        let counters = super::common::zeroed(gpu, "the light pass's counters", 16)?;
        // The walk's own vertex light, which a light pass's ray does not read (no FLAG_SHADOWS).
        let no_light = storage(gpu, "the vertex light", &[[1.0f32; 2]])?;
        let pipeline = super::common::stage_pipeline(gpu, "raycast.wgsl", entry, || shader_source(TableKind::Buffer, true))?;
        let buffers = [&camera_buffer, &params_buffer, &self.vertices, &self.cells, &self.cell_values, &self.nodes, &self.boundary];
        let light_readback = super::common::readback(gpu, "the vertex light", count * 4);
        let counter_readback = super::common::readback(gpu, "the light pass's counters", 16);
        scoped(gpu, "running the vertex light pass", || {
            let mut entries = numbered_entries(&buffers);
            entries.extend(table.bind_entries());
            entries.push(wgpu::BindGroupEntry { binding: 9, resource: counters.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 14, resource: no_light.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 19, resource: self.vertex_gradients.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 15, resource: pass_buffer.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: starts.0, resource: starts.1.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 17, resource: out.as_entire_binding() });
            entries.extend(self.no_runs.entries());
            let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(entry), layout: &pipeline.get_bind_group_layout(0), entries: &entries });
            let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(entry) });
            {
                let mut cpass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(entry), timestamp_writes: None });
                cpass.set_pipeline(&pipeline);
                cpass.set_bind_group(0, &bind_group, &[]);
                super::common::dispatch_linear(gpu, &mut cpass, (pass.count).div_ceil(64));
            }
            encoder.copy_buffer_to_buffer(&out, 0, &light_readback, 0, count * 4);
            encoder.copy_buffer_to_buffer(&counters, 0, &counter_readback, 0, 16);
            gpu.queue.submit([encoder.finish()]);
        })?;
        let light: Vec<f32> = bytemuck::cast_slice(&map_read(gpu, &light_readback)?).to_vec();
        let counts: WalkCounters = bytemuck::pod_read_unaligned(&map_read(gpu, &counter_readback)?);
        let stats = LightStats {
            light_ms: begin.elapsed().as_secs_f64() * 1e3,
            light_rays: count * pass.directions as u64,
            light_steps: counts.tet_steps(),
            light_lost_rays: counts.lost_rays as u64,
        };
        Ok((light, stats))
    }
}

/// A point as a WGSL vec4 (w 0).
fn corner(v: glam::DVec3) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use super::super::common::map_read;
    use crate::layout::*;
    use crate::project::screen::ScreenVertex;
    use std::mem::{offset_of, size_of};
    use wgpu::naga;

    /// (size, [(member, offset)]) of a Rust layout, padding members left out.
    macro_rules! rust_layout {
        ($t:ty, $($f:ident),*) => { (stringify!($t), size_of::<$t>(), vec![$((stringify!($f), offset_of!($t, $f))),*]) };
    }

    #[test]
    fn the_walk_s_and_projection_s_shaders_validate() {
        let sources = [TableKind::Buffer, TableKind::TextureF32].map(|kind| {
            [("raycast.wgsl", shader_source(kind, true)), ("raycast.wgsl without runs", shader_source(kind, false)), ("project.wgsl", super::super::project::shader_source(kind))]
        });
        for (name, source) in sources.into_iter().flatten() {
            validated(name, &source);
        }
    }

    fn validated(name: &str, source: &str) -> (naga::Module, naga::valid::ModuleInfo) {
        let module = naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        let mut validator = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all());
        let info = validator.validate(&module).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        (module, info)
    }

    /// The walk's entry binds 13 storage buffers with its runs and 10 without, as many as a browser's
    /// WebGPU allows (`binds_runs`), whichever way it reads its table.
    #[test]
    fn the_walk_without_runs_binds_as_many_storage_buffers_as_webgpu_allows() {
        for kind in [TableKind::Buffer, TableKind::TextureF32] {
            for (runs, expected) in [(true, WALK_STORAGE_BUFFERS[0]), (false, WALK_STORAGE_BUFFERS[1])] {
                let (module, info) = validated("raycast.wgsl", &shader_source(kind, runs));
                let entry = module.entry_points.iter().position(|e| e.name == "raycast").expect("the walk's entry");
                let uses = info.get_entry_point(entry);
                let storage = module.global_variables.iter().filter(|(h, v)| matches!(v.space, naga::AddressSpace::Storage { .. }) && !uses[*h].is_empty()).count();
                assert_eq!(storage as u32, expected, "{kind:?}, runs {runs}");
            }
        }
    }

    #[test]
    fn the_wgsl_structs_have_the_rust_layouts_offsets() {
        let module = naga::front::wgsl::parse_str(&shader_source(TableKind::Buffer, true)).expect("the shader parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let layouts = [
            rust_layout!(BvhNode, min, first_or_right, max, count),
            rust_layout!(TableHeader, s_min, s_max, max_length, n_scalar, n_length, grid_scale, length_scale, n_grid, length_warp, depth_scale, light_offset),
            rust_layout!(WalkVertex, position, value),
            rust_layout!(WalkCell, xor_ids, next),
            rust_layout!(BoundaryFace, ids, tet),
            rust_layout!(WalkCamera, eye, projection, forward, scale, right, aspect, up, width, height, start_tet, inv_size, start_ids, start_weights),
            rust_layout!(IsoLayerLayout, color, value, opacity),
            rust_layout!(WalkParams, table, early_termination, max_steps, reentry_slack, flags, iso_count, node_count, light, isos),
            rust_layout!(LightLayout, direction, ambient, diffuse, specular, shininess, full_gradient),
            rust_layout!(LightPassParams, count, directions, margin, radius, lo, hi, dirs),
            rust_layout!(OcclusionStartLayout, point, tet, normal, ids, weights),
            rust_layout!(ProjectFrame, table, eye, perspective, forward, scale, right, aspect, up, early_termination, width, height, tiles_x, flags, light, iso_count, isos),
            rust_layout!(ScreenVertex, x, y, z, clipped),
            rust_layout!(BinParams, n, tiles_y, clipped_count),
            rust_layout!(ClippedPlacement, tet, kind, lo, hi),
            rust_layout!(BinCounters, culled, empty, clipped, longest),
            rust_layout!(SortParams, n, shift, blocks),
            rust_layout!(ScanParams, n),
            rust_layout!(GatherParams, n, stride, offset),
            rust_layout!(IsoParams, tets, isovalue_count, points, corners, vertex_count, flags, isovalues),
            rust_layout!(IsoVertex, position, colour, normal),
        ];
        for (name, size, members) in layouts {
            let (handle, ty) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("{name} is not declared in WGSL"));
            let naga::TypeInner::Struct { members: wgsl, span } = &ty.inner else { panic!("{name} is not a struct") };
            assert_eq!(*span as usize, size, "{name}: WGSL size");
            assert_eq!(layouter[handle].size as usize, size, "{name}: WGSL size");
            for (member, offset) in members {
                let m = wgsl.iter().find(|m| m.name.as_deref() == Some(member)).unwrap_or_else(|| panic!("{name}.{member} is not in WGSL"));
                assert_eq!(m.offset as usize, offset, "{name}.{member}");
            }
        }
    }

    /// The exact sign the shader takes where the CPU calls orient2d, checked on the device against f64
    /// (products of two f32 are exact in f64, so the sign of their difference is too).
    #[test]
    fn the_integer_sign_of_a_cross_product_is_exact_on_the_device() {
        let Some(gpu) = GpuContext::for_tests() else { return };
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut inputs: Vec<[f32; 4]> = Vec::new();
        for _ in 0..20_000 {
            let r = next();
            // A random f32 of any sign and exponent in [2^-40, 2^40], subnormals and zeros included.
            let f = |bits: u64| {
                let x = f32::from_bits(((bits & 0x807f_ffff) as u32) | (((bits >> 40) % 81 + 87) as u32) << 23);
                match bits % 97 {
                    0 => 0.0,
                    1 => -0.0,
                    2 => f32::from_bits((bits >> 8) as u32 & 0x807f_ffff),
                    _ => x,
                }
            };
            let (a, b) = ([f(r), f(next())], [f(next()), f(next())]);
            inputs.push([a[0], a[1], b[0], b[1]]);
            // Near-collinear: b a multiple of a, nudged by an ulp, where the rounded product is useless.
            let k = f(next());
            let nudge = |x: f32, s: u64| if x == 0.0 { x } else { f32::from_bits(x.to_bits() + (s % 3) as u32 - 1) };
            inputs.push([a[0], a[1], nudge(a[0] * k, next()), nudge(a[1] * k, next())]);
        }
        let expected: Vec<i32> = inputs
            .iter()
            .map(|v| {
                let d = v[0] as f64 * v[3] as f64 - v[1] as f64 * v[2] as f64;
                (d > 0.0) as i32 - (d < 0.0) as i32
            })
            .collect();
        let source = format!(
            "{}\n@group(0) @binding(0) var<storage, read> inputs: array<vec4<f32>>;\n\
             @group(0) @binding(1) var<storage, read_write> signs: array<i32>;\n\
             @compute @workgroup_size(64) fn probe(@builtin(global_invocation_id) id: vec3<u32>) {{\n\
             if (id.x < arrayLength(&inputs)) {{ let v = inputs[id.x]; signs[id.x] = exact_cross_sign(v.xy, v.zw); }} }}",
            include_str!("../../shaders/common/plucker.wgsl")
        );
        let module = gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("probe"), source: wgpu::ShaderSource::Wgsl(source.into()) });
        let pipeline = gpu.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor { label: None, layout: None, module: &module, entry_point: Some("probe"), compilation_options: Default::default(), cache: None });
        let input = storage(&gpu, "inputs", &inputs).unwrap();
        let bytes = (inputs.len() * 4) as u64;
        let output = gpu.device.create_buffer(&wgpu::BufferDescriptor { label: None, size: bytes, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let readback = gpu.device.create_buffer(&wgpu::BufferDescriptor { label: None, size: bytes, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let bind = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: input.as_entire_binding() }, wgpu::BindGroupEntry { binding: 1, resource: output.as_entire_binding() }],
        });
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups((inputs.len() as u32).div_ceil(64), 1, 1);
        }
        encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, bytes);
        gpu.queue.submit([encoder.finish()]);
        let got: Vec<i32> = bytemuck::cast_slice(&map_read(&gpu, &readback).unwrap()).to_vec();
        let wrong: Vec<_> = (0..inputs.len()).filter(|&i| got[i] != expected[i]).map(|i| (inputs[i], got[i], expected[i])).take(5).collect();
        assert!(wrong.is_empty(), "{} of {} signs wrong, e.g. {wrong:?}", (0..inputs.len()).filter(|&i| got[i] != expected[i]).count(), inputs.len());
        let zeros = expected.iter().filter(|&&s| s == 0).count();
        assert!(zeros > 100, "exact zeros are exercised: {zeros}");
    }
}
