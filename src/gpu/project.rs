//! Host side of `shaders/project.wgsl`: the GPU twin of the CPU projector's drawing (`crate::project`).
//!
//! The CPU prepares every frame as it does for itself (`Projector::prepare`: screen vertices and the
//! MPVO or centroid order, gap constraints and cycle breaking included) and bins the ordered tets into
//! 16 x 16 pixel tiles (`Projector::bin`); the shader draws one tile per workgroup. The mesh (positions
//! and values, tet indices) is uploaded once; each frame uploads the screen vertices and the bins.

use super::common::{cached_pipeline, numbered_entries, scoped, storage, FrameOutput, Timer};
use super::table::{GpuTable, TableKind};
use super::GpuContext;
use crate::camera::{Camera, Projection};
use crate::image::Image;
use crate::layout::{self, ProjectCounters, ProjectFrame, PROJECT_PASS_ENTRIES as PASS_ENTRIES, PROJECT_TILE};
use crate::mesh::Association;
use crate::project::{Interpolation, ProjectSettings, ProjectStats, Projector};
use crate::{Error, Result};
use std::time::Instant;
use wgpu::util::DeviceExt;

/// The CPU projector's statistics and what only the GPU has.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GpuProjectStats {
    #[serde(flatten)]
    pub project: ProjectStats,
    /// The adapter, its driver and backend.
    pub adapter: String,
    /// The drawing pass alone, from timestamp queries (absent where the adapter has none).
    pub gpu_ms: Option<f64>,
    /// Preparing the frame on the CPU: screen vertices, the order and the bins (part of `ms`).
    pub prepare_ms: f64,
    /// Uploading the mesh (once per mesh, not part of `ms`).
    pub upload_ms: f64,
    /// Device memory of the mesh and the frame (vertices, tets, values, screen vertices, bins), per tet.
    pub device_bytes_per_tet: f64,
    pub gpu_table: &'static str,
}

pub struct GpuProjector<'a> {
    gpu: &'a GpuContext,
    projector: &'a Projector<'a>,
    vertices: wgpu::Buffer,
    tets: wgpu::Buffer,
    cell_values: wgpu::Buffer,
    /// Each tet's classification (shaders/project_classify.wgsl's SplatRecord), rewritten every frame.
    splats: wgpu::Buffer,
    mesh_bytes: u64,
    upload_ms: f64,
}

/// Bytes of one tet's classification (shaders/project_classify.wgsl's SplatRecord).
const SPLAT_RECORD_BYTES: u64 = 32;

/// The shaders: the shared layouts and stages, the classification, then the drawing.
pub fn shader_source(table: TableKind) -> String {
    [
        include_str!("../../shaders/common/layout.wgsl"),
        include_str!("../../shaders/common/preintegration.wgsl"),
        if table.is_texture() { include_str!("../../shaders/common/table_texture.wgsl") } else { include_str!("../../shaders/common/table_buffer.wgsl") },
        include_str!("../../shaders/project_classify.wgsl"),
        include_str!("../../shaders/project.wgsl"),
    ]
    .join("\n")
}

impl<'a> GpuProjector<'a> {
    /// Upload `projector`'s mesh and field. Isosurfaces and context layers are refused: the GPU
    /// projector does not draw them yet.
    pub fn new(gpu: &'a GpuContext, projector: &'a Projector<'a>) -> Result<GpuProjector<'a>> {
        if projector.has_layers() {
            return Err(Error::Usage("GPU projection draws no isosurfaces and no --context layers yet: use --backend cpu for those, or --method raycast".into()));
        }
        let start = Instant::now();
        let (mesh, field) = (projector.mesh(), projector.field());
        // The drawing pass reads nine storage buffers (the walk reads eight).
        if gpu.limits.max_storage_buffers_per_shader_stage < 9 {
            return Err(Error::Gpu(format!("{}: GPU projection needs 9 storage buffers per shader stage, the adapter allows {}: use --backend cpu", gpu.describe(), gpu.limits.max_storage_buffers_per_shader_stage)));
        }
        let (vertices, cell_values) = (layout::walk_vertices(mesh, field), layout::cell_values(field));
        let splat_bytes = mesh.tet_count() as u64 * SPLAT_RECORD_BYTES;
        super::common::check_size(gpu, "the tets' classifications (32 bytes per tet)", splat_bytes)?;
        let splats = scoped(gpu, "allocating the tets' classifications", || {
            gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some("splats"), size: splat_bytes.max(SPLAT_RECORD_BYTES), usage: wgpu::BufferUsages::STORAGE, mapped_at_creation: false })
        })?;
        let out = GpuProjector {
            gpu,
            projector,
            splats,
            vertices: storage(gpu, "the vertices", &vertices)?,
            tets: storage(gpu, "the tets", mesh.tets())?,
            cell_values: storage(gpu, "the cell field", cell_values)?,
            mesh_bytes: (std::mem::size_of_val(vertices.as_slice()) + std::mem::size_of_val(mesh.tets()) + std::mem::size_of_val(cell_values)) as u64 + splat_bytes,
            upload_ms: 0.0,
        };
        Ok(GpuProjector { upload_ms: start.elapsed().as_secs_f64() * 1e3, ..out })
    }

    /// Render one frame: prepared on the CPU, drawn on the GPU.
    pub fn render(&self, camera: &Camera, table: &GpuTable, settings: ProjectSettings) -> Result<(Image, GpuProjectStats)> {
        let (gpu, mesh) = (self.gpu, self.projector.mesh());
        let begin = Instant::now();
        let prepared = self.projector.prepare(camera);
        let (tiles_x, tiles_y) = (camera.width.div_ceil(PROJECT_TILE), camera.height.div_ceil(PROJECT_TILE));
        let binned = self.projector.bin_order(&prepared.order, &prepared.screen, &prepared.view, PROJECT_TILE, tiles_x, tiles_y);
        // The bins as one buffer: tiles + 1 offsets, then every tile's tets in drawing order.
        let tiles = (tiles_x * tiles_y) as usize;
        let mut bins: Vec<u32> = Vec::with_capacity(tiles + 1 + binned.entries());
        bins.resize(tiles + 1, 0);
        for tile in 0..tiles {
            bins[tile] = bins.len() as u32;
            for chunk in &binned.chunks {
                bins.extend_from_slice(&chunk[tile]);
            }
        }
        bins[tiles] = bins.len() as u32;
        let prepare_ms = begin.elapsed().as_secs_f64() * 1e3;

        let output = FrameOutput::new(gpu, camera.width, camera.height, &ProjectCounters::default())?;
        let screen = storage(gpu, "the screen vertices", &prepared.screen)?;
        let bin_buffer = storage(gpu, "the tile bins", &bins)?;
        let frame = frame(camera, mesh.origin(), table, settings, tiles_x, self.projector.field().association);
        let frame_buffer = scoped(gpu, "allocating the frame's uniform", || {
            gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("frame"), contents: bytemuck::bytes_of(&frame), usage: wgpu::BufferUsages::UNIFORM })
        })?;
        // Dispatches in slices of PASS_ENTRIES of each tile's list (shaders/project.wgsl says why).
        let longest = (0..tiles).map(|t| bins[t + 1] - bins[t]).max().unwrap_or(0);
        let slices = longest.div_ceil(PASS_ENTRIES).max(1);
        let texture = table.kind.is_texture() as usize;
        let classify = cached_pipeline(gpu, &gpu.project_pipelines[texture][0], "project_classify.wgsl", "classify_tets", || shader_source(table.kind))?;
        let pipeline = cached_pipeline(gpu, &gpu.project_pipelines[texture][1], "project.wgsl", "project", || shader_source(table.kind))?;
        scoped(gpu, "running the projection shaders", || {
            let mut shared = numbered_entries(&[&frame_buffer, &screen, &self.vertices, &self.tets, &self.cell_values]);
            shared.push(wgpu::BindGroupEntry { binding: 12, resource: self.splats.as_entire_binding() });
            let classify_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("classify"), layout: &classify.get_bind_group_layout(0), entries: &shared });
            let mut entries = shared.clone();
            entries.push(wgpu::BindGroupEntry { binding: 5, resource: bin_buffer.as_entire_binding() });
            entries.extend(table.bind_entries());
            entries.push(wgpu::BindGroupEntry { binding: 8, resource: output.image.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 9, resource: output.counters.as_entire_binding() });
            let slice_buffers: Vec<wgpu::Buffer> = (0..slices)
                .map(|k| gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("slice"), contents: bytemuck::bytes_of(&[k, 0u32, 0, 0]), usage: wgpu::BufferUsages::UNIFORM }))
                .collect();
            let layout = pipeline.get_bind_group_layout(0);
            let groups: Vec<wgpu::BindGroup> = slice_buffers
                .iter()
                .map(|slice| {
                    let mut entries = entries.clone();
                    entries.push(wgpu::BindGroupEntry { binding: 11, resource: slice.as_entire_binding() });
                    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("project"), layout: &layout, entries: &entries })
                })
                .collect();
            let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("project") });
            {
                // Dispatches of one pass run in order, each seeing the image the last one wrote.
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("project"), timestamp_writes: output.timer.as_ref().map(Timer::writes) });
                // Classify every tet once, then draw the tiles in slices (dispatches run in order).
                pass.set_pipeline(classify);
                pass.set_bind_group(0, &classify_group, &[]);
                pass.dispatch_workgroups((mesh.tet_count() as u32).div_ceil(64), 1, 1);
                pass.set_pipeline(pipeline);
                for group in &groups {
                    pass.set_bind_group(0, group, &[]);
                    pass.dispatch_workgroups(tiles_x, tiles_y, 1);
                }
            }
            output.copy_out(&mut encoder);
            gpu.queue.submit([encoder.finish()]);
        })?;
        let (out, counts, gpu_ms): (Image, ProjectCounters, Option<f64>) = output.read(gpu)?;
        let ms = begin.elapsed().as_secs_f64() * 1e3;
        let mut order = prepared.order_stats;
        order.order_conflicts = order.order_conflicts.or_else(|| self.projector.centroid_conflicts(&prepared.view, &prepared.screen, &prepared.order));
        let tets = mesh.tet_count() as u64;
        let frame_bytes = (std::mem::size_of_val(prepared.screen.as_slice()) + bins.len() * 4) as u64;
        let host = self.projector.memory_bytes() as u64 + prepared.graph_bytes as u64 + frame_bytes + prepared.order.len() as u64 * 4 + table.bytes();
        let project = ProjectStats {
            ms,
            setup_ms: self.projector.setup_ms(),
            project_ms: prepared.project_ms,
            order,
            draw_ms: ms - prepare_ms,
            tets,
            culled_tets: binned.counts[0],
            empty_tets: binned.counts[1],
            clipped_tets: binned.counts[2],
            three_triangle_tets: counts.three as u64,
            four_triangle_tets: counts.four as u64,
            flat_tets: counts.flat as u64,
            degenerate_tets: counts.degenerate as u64,
            fragments: (counts.fragments_high as u64) << 32 | counts.fragments_low as u64,
            million_tets_per_s: tets as f64 / (gpu_ms.unwrap_or(ms) * 1e3),
            bytes_per_tet: host as f64 / tets.max(1) as f64,
        };
        let stats = GpuProjectStats {
            project,
            adapter: gpu.describe(),
            gpu_ms,
            prepare_ms,
            upload_ms: self.upload_ms,
            device_bytes_per_tet: (self.mesh_bytes + frame_bytes) as f64 / tets.max(1) as f64,
            gpu_table: table.kind.name(),
        };
        Ok((out, stats))
    }
}

/// The frame's uniform: `ScreenTransform`'s view, relative to the mesh origin.
fn frame(camera: &Camera, origin: glam::DVec3, table: &GpuTable, settings: ProjectSettings, tiles_x: u32, association: Association) -> ProjectFrame {
    let (forward, right, up) = camera.basis();
    let (perspective, scale) = match camera.projection {
        Projection::Perspective { fov_y_deg } => (true, (fov_y_deg.to_radians() * 0.5).tan()),
        Projection::Orthographic { half_height } => (false, half_height),
    };
    let mut flags = if association == Association::Cell { layout::PROJECT_CELL_FIELD } else { 0 };
    if perspective && settings.interpolation == Interpolation::Perspective {
        flags |= layout::PROJECT_PERSPECTIVE_CORRECT;
    }
    let f = |v: glam::DVec3| v.as_vec3().to_array();
    ProjectFrame {
        table: table.header,
        eye: f(camera.eye - origin),
        perspective: perspective as u32,
        forward: f(forward),
        scale: scale as f32,
        right: f(right),
        aspect: (camera.width as f64 / camera.height as f64) as f32,
        up: f(up),
        early_termination: settings.early_termination as f32,
        width: camera.width,
        height: camera.height,
        tiles_x,
        flags,
    }
}
