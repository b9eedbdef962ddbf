//! Host side of GPU projection: the GPU twin of the CPU projector (`crate::project`).
//!
//! The CPU puts the vertices on the screen (`Projector::screen_vertices`), computes an MPVO order
//! (gap constraints and cycle breaking included: `Projector::order`) and places the few tets with a
//! clipped vertex exactly in f64 (`Projector::clipped_placements`). The GPU does the rest: a centroid
//! order (shaders/sort_keys.wgsl, sort_radix.wgsl), binning the order into 16 x 16 pixel tiles in
//! drawing order (project_bin.wgsl, with scan.wgsl and the radix sort), classifying each tet once
//! (project_classify.wgsl) and drawing one tile per workgroup (project.wgsl). The mesh (positions and
//! values, tet indices, with `--context` each tet's boundary faces) is uploaded once; a frame uploads
//! the screen vertices (and an MPVO order), and waits once mid-frame for the number of tile entries,
//! which sizes the tile lists.

use super::common::{bind_group, cached_pipeline, dispatch_linear, map_read, numbered_entries, readback, scoped, stage_pipeline, stage_source, storage, uniform, zeroed, FrameOutput, Timer};
use super::scan::exclusive_scan;
use super::sort::{key_bits, SortPairs};
use super::table::{GpuTable, TableKind};
use super::GpuContext;
use crate::camera::{Camera, Projection};
use crate::image::Image;
use crate::layout::{self, BinParams, ClippedPlacement, ProjectCounters, ProjectFrame, PROJECT_CYCLE_CELL, PROJECT_MAX_CYCLE_RUN, PROJECT_TILE};
use crate::mesh::Association;
use crate::optics::context::ContextKind;
use crate::project::{Bounds, Interpolation, OrderStats, Ordered, Placement, ProjectSettings, ProjectStats, Projector, VisibilitySort};
use crate::{Error, Result};
use web_time::Instant;

/// The CPU projector's statistics and what only the GPU has.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GpuProjectStats {
    #[serde(flatten)]
    pub project: ProjectStats,
    /// The adapter, its driver and backend.
    pub adapter: String,
    /// The GPU's passes (a centroid sort, binning, classification and drawing), from timestamp queries
    /// (absent where the adapter has none).
    pub gpu_ms: Option<f64>,
    /// Preparing the frame on the CPU: screen vertices, an MPVO order, the clipped tets' bounds (part
    /// of `ms`).
    pub prepare_ms: f64,
    /// Where the visibility order was sorted: "gpu" (centroid, shaders/sort_*.wgsl) or "cpu" (MPVO).
    pub sorted_on: &'static str,
    /// Binning the order into tiles on the GPU, from timestamp queries.
    pub bin_gpu_ms: Option<f64>,
    /// Uploading the mesh (once per mesh, not part of `ms`).
    pub upload_ms: f64,
    /// Device memory of the mesh and the frame (vertices, tets, values, screen vertices, bins), per tet.
    pub device_bytes_per_tet: f64,
    pub gpu_table: &'static str,
}

/// Make the MPVO order the GPU reads: mark the cells of visibility cycles (`PROJECT_CYCLE_CELL`)
/// where they lie in runs of adjacent cycles no longer than `PROJECT_MAX_CYCLE_RUN`, so the drawing
/// sorts their fragments per pixel. Returns the cycles of longer runs, drawn in their order
/// instead, and the relations that order violates.
fn mark_cycles(ordered: &mut Ordered) -> (u64, u64) {
    let order = &mut ordered.order;
    let (mut breaks, mut conflicts) = (0, 0);
    let blocks = &ordered.blocks;
    let mut first = 0;
    while first < blocks.len() {
        let mut last = first + 1;
        while last < blocks.len() && blocks[last].start == blocks[last - 1].end {
            last += 1;
        }
        let cells = blocks[first].start..blocks[last - 1].end;
        if cells.len() <= PROJECT_MAX_CYCLE_RUN {
            order[cells].iter_mut().for_each(|t| *t |= PROJECT_CYCLE_CELL);
        } else {
            breaks += (last - first) as u64;
            conflicts += ordered.block_conflicts[first..last].iter().sum::<u64>();
        }
        first = last;
    }
    (breaks, conflicts)
}

/// A projector's mesh and field on the GPU. It draws with the CPU `Projector` it was made from (the
/// screen vertices and an MPVO order come from there), passed again to `render`.
pub struct GpuProjector<'a> {
    gpu: &'a GpuContext,
    /// The tets uploaded: a projector of another mesh is refused by `render`.
    tet_count: usize,
    vertices: wgpu::Buffer,
    tets: wgpu::Buffer,
    cell_values: wgpu::Buffer,
    /// Each tet's classification (shaders/project_classify.wgsl's SplatRecord), rewritten every frame.
    splats: wgpu::Buffer,
    /// With `--context`, each tet's boundary faces and their feature edges (`layout::project_boundary`).
    boundary: wgpu::Buffer,
    /// With smooth isosurfaces, the vertex gradients (12 bytes a vertex); else one placeholder.
    vertex_gradients: wgpu::Buffer,
    mesh_bytes: u64,
    upload_ms: f64,
}

/// Bytes of one tet's classification (shaders/project_classify.wgsl's SplatRecord).
const SPLAT_RECORD_BYTES: u64 = 32;

/// Storage buffers the drawing pass reads: screen vertices, vertices, tets, cell values, bins, the
/// boundary, the table (or its axis), the image, counters, classifications, the vertex light and the
/// vertex gradients.
const DRAW_STORAGE_BUFFERS: u32 = 12;

/// Whether `projector` draws isosurfaces shaded by vertex gradients (a point field's).
fn smooth_isos(projector: &Projector) -> bool {
    projector.iso_normals().vertex_gradients().is_some() && !projector.isosurfaces().is_empty() && projector.field().association == Association::Point
}

/// The shaders: the shared layouts and stages, the classification, then the drawing.
pub fn shader_source(table: TableKind) -> String {
    [
        include_str!("../../shaders/common/layout.wgsl"),
        include_str!("../../shaders/common/dispatch.wgsl"),
        include_str!("../../shaders/common/preintegration.wgsl"),
        include_str!("../../shaders/common/scalar_axis.wgsl"),
        if table.is_texture() { include_str!("../../shaders/common/table_texture.wgsl") } else { include_str!("../../shaders/common/table_buffer.wgsl") },
        include_str!("../../shaders/common/shading.wgsl"),
        include_str!("../../shaders/common/basis.wgsl"),
        include_str!("../../shaders/common/iso_layer.wgsl"),
        include_str!("../../shaders/common/context.wgsl"),
        include_str!("../../shaders/project_classify.wgsl"),
        include_str!("../../shaders/project.wgsl"),
    ]
    .join("\n")
}

impl<'a> GpuProjector<'a> {
    /// Upload `projector`'s mesh and field, and with `--context` its boundary.
    pub fn new(gpu: &'a GpuContext, projector: &Projector) -> Result<GpuProjector<'a>> {
        let start = Instant::now();
        let (mesh, field) = (projector.mesh(), projector.field());
        if gpu.limits.max_storage_buffers_per_shader_stage < DRAW_STORAGE_BUFFERS {
            return Err(Error::Gpu(format!("{}: GPU projection needs {DRAW_STORAGE_BUFFERS} storage buffers per shader stage, the adapter allows {}: use --backend cpu", gpu.describe(), gpu.limits.max_storage_buffers_per_shader_stage)));
        }
        let boundary = projector.context_boundary().map(|(_, adjacency, features)| layout::project_boundary(mesh.tets(), adjacency.neighbors(), features));
        let boundary_bytes = boundary.as_ref().map_or(0, |b| std::mem::size_of_val(b.as_slice()));
        let (vertices, cell_values) = (layout::walk_vertices(mesh, field), layout::cell_values(field));
        let gradients = smooth_isos(projector).then(|| projector.iso_normals().vertex_gradients()).flatten();
        let gradient_bytes = gradients.map_or(0, std::mem::size_of_val);
        let splat_bytes = mesh.tet_count() as u64 * SPLAT_RECORD_BYTES;
        super::common::check_size(gpu, "the tets' classifications (32 bytes per tet)", splat_bytes)?;
        let splats = scoped(gpu, "allocating the tets' classifications", || {
            gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some("splats"), size: splat_bytes.max(SPLAT_RECORD_BYTES), usage: wgpu::BufferUsages::STORAGE, mapped_at_creation: false })
        })?;
        let out = GpuProjector {
            gpu,
            tet_count: mesh.tet_count(),
            splats,
            vertices: storage(gpu, "the vertices", &vertices)?,
            tets: storage(gpu, "the tets", mesh.tets())?,
            cell_values: storage(gpu, "the cell field", cell_values)?,
            boundary: storage(gpu, "the boundary faces (4 bytes per tet)", boundary.as_deref().unwrap_or(&[0]))?,
            vertex_gradients: storage(gpu, "the vertex gradients (12 bytes per vertex)", gradients.unwrap_or(&[[0.0; 3]]))?,
            mesh_bytes: (std::mem::size_of_val(vertices.as_slice()) + std::mem::size_of_val(mesh.tets()) + std::mem::size_of_val(cell_values) + boundary_bytes + gradient_bytes) as u64 + splat_bytes,
            upload_ms: 0.0,
        };
        Ok(GpuProjector { upload_ms: start.elapsed().as_secs_f64() * 1e3, ..out })
    }

    /// Render one frame with `projector`, the one this was made from: screen vertices (and an MPVO
    /// order) on the CPU; a centroid order, the tile bins, classification and drawing on the GPU.
    pub fn render(&self, projector: &Projector, camera: &Camera, table: &GpuTable, settings: ProjectSettings) -> Result<(Image, GpuProjectStats)> {
        let (gpu, mesh) = (self.gpu, projector.mesh());
        if mesh.tet_count() != self.tet_count {
            return Err(Error::Usage(format!("GPU projection of {} tets given a projector of {}: render with the projector it was made from", self.tet_count, mesh.tet_count())));
        }
        let begin = Instant::now();
        let (view, screen_vertices, project_ms) = projector.screen_vertices(camera);
        let mut cpu_order = (projector.sort() == VisibilitySort::Mpvo).then(|| projector.order(&view, &screen_vertices));
        let broken = cpu_order.as_mut().map(mark_cycles);
        let clipped: Vec<ClippedPlacement> = projector.clipped_placements(&screen_vertices, &view).into_iter().map(|(t, p)| clipped_placement(t, p)).collect();
        let prepare_ms = begin.elapsed().as_secs_f64() * 1e3;

        let n = mesh.tet_count() as u32;
        let (tiles_x, tiles_y) = (camera.width.div_ceil(PROJECT_TILE), camera.height.div_ceil(PROJECT_TILE));
        let tiles = tiles_x * tiles_y;
        let vertex_light = storage(gpu, "the vertex light", settings.light.per_vertex().unwrap_or(&[[1.0; 2]]))?;
        let frame = frame(camera, mesh.origin(), table, &settings, tiles_x, projector);
        let frame_buffer = uniform(gpu, "frame", &frame);
        let screen = storage(gpu, "the screen vertices", &screen_vertices)?;
        let clipped_buffer = storage(gpu, "the clipped tets' placements", &clipped)?;
        let params = uniform(gpu, "binning", &BinParams { n, tiles_y, clipped_count: clipped.len() as u32, skips_hidden: projector.hidden_words().is_some() as u32 });
        let hidden = storage(gpu, "the hidden tets (1 bit per tet)", projector.hidden_words().unwrap_or(&[0]))?;
        let position_counts = zeroed(gpu, "the tets' tile counts (4 bytes per tet)", (n as u64 + 1) * 4)?;
        let tile_counts = zeroed(gpu, "the tiles' counts", (tiles as u64 + 1) * 4)?;
        let bin_counters = zeroed(gpu, "the binning counters", 16)?;
        let times = Timer::new(gpu, 3);
        let mut frame_bytes = (std::mem::size_of_val(screen_vertices.as_slice()) + std::mem::size_of_val(clipped.as_slice())) as u64 + (n as u64 + tiles as u64 + 2) * 4;

        // First submission: the order (sorted here for a centroid order), each tet's tiles counted and
        // scanned; the total sizes the tile lists.
        let (uploaded, sorted) = match &cpu_order {
            Some(ordered) => (Some(storage(gpu, "the visibility order", &ordered.order)?), None),
            None => (None, Some(SortPairs::new(gpu, "the centroid sort", n)?)),
        };
        let submitted = Instant::now();
        let (order_buffer, counts, gpu_order) = scoped(gpu, "binning the tets into tiles", || -> Result<_> {
            let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("project bin") });
            let order_buffer = match (&uploaded, &sorted) {
                (Some(order), _) => order,
                (None, Some(pairs)) => {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("centroid sort"), timestamp_writes: times.as_ref().map(|t| t.pass(0)) });
                    let keys = stage_pipeline(gpu, "sort_keys.wgsl", "centroid_keys", sort_keys_source)?;
                    pass.set_pipeline(&keys);
                    pass.set_bind_group(0, &bind_group(gpu, "centroid keys", &keys, &[(0, &frame_buffer), (2, &self.vertices), (3, &self.tets), (4, &pairs.keys[0]), (5, &pairs.values[0])]), &[]);
                    dispatch_linear(gpu, &mut pass, n.div_ceil(64));
                    &pairs.values[pairs.sort(gpu, &mut pass, 32)?]
                }
                (None, None) => unreachable!("an order is uploaded or sorted"),
            };
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("bin count"), timestamp_writes: times.as_ref().map(|t| t.pass(1)) });
                let count = stage_pipeline(gpu, "project_bin.wgsl", "bin_count", bin_source)?;
                let buffers = [(0, &frame_buffer), (1, &screen), (3, &self.tets), (4, order_buffer), (5, &params), (6, &position_counts), (7, &tile_counts), (8, &bin_counters), (12, &clipped_buffer), (13, &hidden)];
                pass.set_pipeline(&count);
                pass.set_bind_group(0, &bind_group(gpu, "bin count", &count, &buffers), &[]);
                dispatch_linear(gpu, &mut pass, n.div_ceil(64));
                let longest = stage_pipeline(gpu, "project_bin.wgsl", "bin_longest", bin_source)?;
                pass.set_pipeline(&longest);
                pass.set_bind_group(0, &bind_group(gpu, "bin longest", &longest, &[(0, &frame_buffer), (5, &params), (7, &tile_counts), (8, &bin_counters)]), &[]);
                dispatch_linear(gpu, &mut pass, tiles.div_ceil(64));
                exclusive_scan(gpu, &mut pass, &position_counts, n + 1)?;
            }
            let back = readback(gpu, "the binning counts", 20);
            encoder.copy_buffer_to_buffer(&bin_counters, 0, &back, 0, 16);
            encoder.copy_buffer_to_buffer(&position_counts, n as u64 * 4, &back, 16, 4);
            // The centroid order back to the CPU only to count its conflicts (compare and the tests ask).
            let order_back = (sorted.is_some() && projector.counts_conflicts()).then(|| readback(gpu, "the centroid order", n as u64 * 4));
            if let Some(b) = &order_back {
                encoder.copy_buffer_to_buffer(order_buffer, 0, b, 0, n as u64 * 4);
            }
            gpu.queue.submit([encoder.finish()]);
            let counts: [u32; 5] = bytemuck::pod_read_unaligned(&map_read(gpu, &back)?);
            let gpu_order = order_back.map(|b| map_read(gpu, &b).map(|bytes| bytemuck::cast_slice::<u8, u32>(&bytes).to_vec())).transpose()?;
            Ok((order_buffer, counts, gpu_order))
        })??;
        let binning_wall_ms = submitted.elapsed().as_secs_f64() * 1e3;
        let [culled, empty, clipped_tets, longest, entries] = counts;

        // Second submission: the tile lists written, sorted by tile and put after their offsets, then the
        // tets classified and drawn tile by tile in slices (shaders/project.wgsl's pass_slice says why).
        let lists = SortPairs::new(gpu, "the tile lists", entries)?;
        let bins = zeroed(gpu, "the tile bins", (tiles as u64 + 1 + entries as u64) * 4)?;
        frame_bytes += lists.bytes() + (tiles as u64 + 1 + entries as u64) * 4 + sorted.as_ref().map_or(n as u64 * 4, SortPairs::bytes);
        let output = FrameOutput::new(gpu, camera.width, camera.height, &ProjectCounters::default())?;
        let per_slice = if gpu.is_software() { layout::PROJECT_PASS_ENTRIES_SOFTWARE } else { layout::PROJECT_PASS_ENTRIES };
        let slices = longest.div_ceil(per_slice).max(1);
        let texture = table.kind.is_texture() as usize;
        let classify = cached_pipeline(gpu, &gpu.project_pipelines[texture][0], "project_classify.wgsl", "classify_tets", || shader_source(table.kind))?;
        let pipeline = cached_pipeline(gpu, &gpu.project_pipelines[texture][1], "project.wgsl", "project", || shader_source(table.kind))?;
        let times_back = times.as_ref().map(|t| readback(gpu, "the pass times", t.bytes()));
        scoped(gpu, "running the projection shaders", || -> Result<()> {
            let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("project") });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("bin emit"), timestamp_writes: times.as_ref().map(|t| t.pass(2)) });
                let emit = stage_pipeline(gpu, "project_bin.wgsl", "bin_emit", bin_source)?;
                let buffers = [(0, &frame_buffer), (1, &screen), (3, &self.tets), (4, order_buffer), (5, &params), (6, &position_counts), (9, &lists.keys[0]), (10, &lists.values[0]), (12, &clipped_buffer), (13, &hidden)];
                pass.set_pipeline(&emit);
                pass.set_bind_group(0, &bind_group(gpu, "bin emit", &emit, &buffers), &[]);
                dispatch_linear(gpu, &mut pass, n.div_ceil(64));
                let sorted_lists = lists.sort(gpu, &mut pass, key_bits(tiles))?;
                exclusive_scan(gpu, &mut pass, &tile_counts, tiles + 1)?;
                let offsets = stage_pipeline(gpu, "project_bin.wgsl", "bin_offsets", bin_source)?;
                pass.set_pipeline(&offsets);
                pass.set_bind_group(0, &bind_group(gpu, "bin offsets", &offsets, &[(0, &frame_buffer), (5, &params), (7, &tile_counts), (11, &bins)]), &[]);
                dispatch_linear(gpu, &mut pass, (tiles + 1).div_ceil(64));
                drop(pass);
                if entries > 0 {
                    encoder.copy_buffer_to_buffer(&lists.values[sorted_lists], 0, &bins, (tiles as u64 + 1) * 4, entries as u64 * 4);
                }
            }
            let mut shared = numbered_entries(&[&frame_buffer, &screen, &self.vertices, &self.tets, &self.cell_values]);
            shared.push(wgpu::BindGroupEntry { binding: 12, resource: self.splats.as_entire_binding() });
            let classify_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("classify"), layout: &classify.get_bind_group_layout(0), entries: &shared });
            let mut entries = shared.clone();
            entries.push(wgpu::BindGroupEntry { binding: 5, resource: bins.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 6, resource: self.boundary.as_entire_binding() });
            entries.extend(table.bind_entries());
            entries.push(wgpu::BindGroupEntry { binding: 8, resource: output.image.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 9, resource: output.counters.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 14, resource: vertex_light.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 19, resource: self.vertex_gradients.as_entire_binding() });
            let slice_buffers: Vec<wgpu::Buffer> = (0..slices).map(|k| uniform(gpu, "slice", &[k, per_slice, 0, 0])).collect();
            let layout = pipeline.get_bind_group_layout(0);
            let groups: Vec<wgpu::BindGroup> = slice_buffers
                .iter()
                .map(|slice| {
                    let mut entries = entries.clone();
                    entries.push(wgpu::BindGroupEntry { binding: 11, resource: slice.as_entire_binding() });
                    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("project"), layout: &layout, entries: &entries })
                })
                .collect();
            {
                // Dispatches of one pass run in order, each seeing the image the last one wrote.
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("project"), timestamp_writes: output.timer.as_ref().map(Timer::writes) });
                // Classify every tet once, then draw the tiles in slices (dispatches run in order).
                pass.set_pipeline(classify);
                pass.set_bind_group(0, &classify_group, &[]);
                dispatch_linear(gpu, &mut pass, n.div_ceil(64));
                pass.set_pipeline(pipeline);
                for group in &groups {
                    pass.set_bind_group(0, group, &[]);
                    pass.dispatch_workgroups(tiles_x, tiles_y, 1);
                }
            }
            output.copy_out(&mut encoder);
            if let (Some(t), Some(back)) = (&times, &times_back) {
                t.resolve(&mut encoder, back, 0);
            }
            gpu.queue.submit([encoder.finish()]);
            Ok(())
        })??;
        let (out, counters, draw_gpu_ms): (Image, ProjectCounters, Option<f64>) = output.read(gpu)?;
        let pass_ms = match (&times, &times_back) {
            (Some(t), Some(back)) => Some(t.pass_ms(gpu, &map_read(gpu, back)?)),
            _ => None,
        };
        let ms = begin.elapsed().as_secs_f64() * 1e3;

        let tets = n as u64;
        let (mut order, graph_bytes) = match cpu_order {
            Some(ordered) => {
                let (breaks, conflicts) = broken.expect("marked with the order");
                (OrderStats { cycle_breaks: breaks, order_conflicts: Some(conflicts), ..ordered.stats }, ordered.graph_bytes)
            }
            None => {
                // Timestamps time the sort pass alone; without them, the first submission's wall time.
                let sort_ms = pass_ms.as_ref().map_or(binning_wall_ms, |p| p[0]);
                (OrderStats { sort_ms, ..Default::default() }, 0)
            }
        };
        if let Some(gpu_order) = &gpu_order {
            order.order_conflicts = projector.centroid_conflicts(&view, &screen_vertices, gpu_order);
        }
        let host = projector.memory_bytes() as u64 + graph_bytes as u64 + table.bytes() + (std::mem::size_of_val(screen_vertices.as_slice()) + std::mem::size_of_val(clipped.as_slice())) as u64;
        let gpu_ms = match (&pass_ms, draw_gpu_ms) {
            (Some(p), Some(draw)) => Some(p.iter().sum::<f64>() + draw),
            _ => None,
        };
        let project = ProjectStats {
            ms,
            setup_ms: projector.setup_ms(),
            project_ms,
            order,
            draw_ms: ms - prepare_ms,
            tets,
            culled_tets: culled as u64,
            empty_tets: empty as u64,
            clipped_tets: clipped_tets as u64,
            three_triangle_tets: counters.three as u64,
            four_triangle_tets: counters.four as u64,
            flat_tets: counters.flat as u64,
            degenerate_tets: counters.degenerate as u64,
            fragments: (counters.fragments_high as u64) << 32 | counters.fragments_low as u64,
            million_tets_per_s: tets as f64 / (gpu_ms.unwrap_or(ms) * 1e3),
            bytes_per_tet: host as f64 / tets.max(1) as f64,
            empty_space: projector.empty_space().cloned(),
        };
        let stats = GpuProjectStats {
            project,
            adapter: gpu.describe(),
            gpu_ms,
            prepare_ms,
            sorted_on: if sorted.is_some() { "gpu" } else { "cpu" },
            bin_gpu_ms: pass_ms.map(|p| p[1] + p[2]),
            upload_ms: self.upload_ms,
            device_bytes_per_tet: (self.mesh_bytes + frame_bytes) as f64 / tets.max(1) as f64,
            gpu_table: table.kind.name(),
        };
        Ok((out, stats))
    }
}

/// A clipped tet's placement as project_bin.wgsl reads it.
fn clipped_placement(tet: u32, placement: Placement) -> ClippedPlacement {
    let pack = |x: u32, y: u32| x.min(0xffff) | y.min(0xffff) << 16;
    match placement.bounds {
        Bounds::Culled => ClippedPlacement { tet, kind: layout::BIN_CULLED, lo: 0, hi: 0 },
        Bounds::Empty => ClippedPlacement { tet, kind: layout::BIN_EMPTY, lo: 0, hi: 0 },
        Bounds::Pixels(x0, y0, x1, y1) => ClippedPlacement { tet, kind: layout::BIN_DRAWN, lo: pack(x0, y0), hi: pack(x1, y1) },
    }
}

fn sort_keys_source() -> String {
    stage_source(include_str!("../../shaders/sort_keys.wgsl"))
}

fn bin_source() -> String {
    stage_source(include_str!("../../shaders/project_bin.wgsl"))
}

/// The frame's uniform: `ScreenTransform`'s view, relative to the mesh origin.
fn frame(camera: &Camera, origin: glam::DVec3, table: &GpuTable, settings: &ProjectSettings, tiles_x: u32, projector: &Projector) -> ProjectFrame {
    let association = projector.field().association;
    let (forward, right, up) = camera.basis();
    let (perspective, scale) = match camera.projection {
        Projection::Perspective { fov_y_deg } => (true, (fov_y_deg.to_radians() * 0.5).tan()),
        Projection::Orthographic { half_height } => (false, half_height),
    };
    let mut flags = if association == Association::Cell { layout::PROJECT_CELL_FIELD } else { 0 };
    if perspective && settings.interpolation == Interpolation::Perspective {
        flags |= layout::PROJECT_PERSPECTIVE_CORRECT;
    }
    if settings.shading.is_some() {
        flags |= layout::PROJECT_SHADE;
    }
    if settings.light.per_vertex().is_some() {
        flags |= layout::PROJECT_SHADOWS;
    }
    if smooth_isos(projector) {
        flags |= layout::PROJECT_SMOOTH_ISOS;
    }
    flags |= match projector.context_boundary().map(|c| c.0) {
        Some(ContextKind::Surface) => layout::PROJECT_CONTEXT_SURFACE,
        Some(ContextKind::Outline) => layout::PROJECT_CONTEXT_OUTLINE,
        _ => 0,
    };
    let f = |v: glam::DVec3| v.as_vec3().to_array();
    let isos = projector.isosurfaces();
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
        light: layout::LightLayout::of(settings.shading.as_ref()),
        iso_count: if association == Association::Point { isos.len() as u32 } else { 0 },
        _pad: [0; 3],
        isos: std::array::from_fn(|k| isos.get(k).map_or(bytemuck::Zeroable::zeroed(), layout::IsoLayerLayout::of)),
    }
}
