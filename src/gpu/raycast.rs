//! Host side of `shaders/raycast.wgsl`: the GPU twin of the CPU ray caster (`crate::raycast`).
//!
//! The CPU builds what both walks need (face adjacency, boundary BVH, the exact convexity test, the
//! tet the eye is in) once, through `Raycaster`; this file packs it into the layouts of
//! `crate::layout`, uploads it, runs one invocation per pixel and reads back the image and the
//! counters. Every buffer is checked against the device's limits first, so a mesh too large for one
//! binding is refused with the sizes and the limit named, never a validation panic.

use super::GpuContext;
use crate::camera::Camera;
use crate::image::Image;
use crate::layout::{self, BoundaryFace, IsoLayerLayout, WalkCamera, WalkCounters, WalkParams, WalkVertex};
use crate::mesh::split::TET_FACES;
use crate::mesh::Association;
use crate::optics::context::ContextKind;
use crate::optics::{PreintegrationTable, MAX_ISO_LAYERS};
use crate::raycast::{eye_start, RaycastSettings, Raycaster, RenderStats, Start};
use crate::{Error, Result};
use std::time::{Duration, Instant};
use wgpu::util::DeviceExt;

/// How the walk reads the pre-integration table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableKind {
    /// A storage buffer of the CPU's f32 entries, interpolated with the CPU's arithmetic (the default:
    /// the same picture as the CPU to f32 rounding).
    Buffer,
    /// A 3D Rgba16Float texture, interpolated by the sampler (filterable on every device).
    TextureF16,
    /// A 3D Rgba32Float texture, interpolated by the sampler (needs FLOAT32_FILTERABLE).
    TextureF32,
}

impl TableKind {
    pub const NAMES: [&'static str; 3] = ["buffer", "texture-f16", "texture-f32"];

    pub fn parse(name: &str) -> Option<TableKind> {
        Some(match name {
            "buffer" => TableKind::Buffer,
            "texture-f16" => TableKind::TextureF16,
            "texture-f32" => TableKind::TextureF32,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    fn is_texture(self) -> bool {
        self != TableKind::Buffer
    }
}

/// The shader: the shared layouts and stages, then the walk (WGSL has no includes).
pub fn shader_source(table: TableKind) -> String {
    [
        include_str!("../../shaders/common/layout.wgsl"),
        include_str!("../../shaders/common/plucker.wgsl"),
        include_str!("../../shaders/common/preintegration.wgsl"),
        if table.is_texture() { include_str!("../../shaders/common/table_texture.wgsl") } else { include_str!("../../shaders/common/table_buffer.wgsl") },
        include_str!("../../shaders/common/iso_layer.wgsl"),
        include_str!("../../shaders/common/context.wgsl"),
        include_str!("../../shaders/common/bvh.wgsl"),
        include_str!("../../shaders/raycast.wgsl"),
    ]
    .join("\n")
}

/// The pre-integration table on the device.
pub struct GpuTable {
    header: layout::TableHeader,
    kind: TableKind,
    binding: TableBinding,
}

enum TableBinding {
    Buffer(wgpu::Buffer),
    Texture(wgpu::TextureView, wgpu::Sampler),
}

impl GpuTable {
    pub fn upload(gpu: &GpuContext, table: &PreintegrationTable, kind: TableKind) -> Result<GpuTable> {
        let binding = match kind {
            TableKind::Buffer => TableBinding::Buffer(storage(gpu, "the pre-integration table", &table.data)?),
            TableKind::TextureF16 | TableKind::TextureF32 => scoped(gpu, "uploading the pre-integration table", || texture(gpu, table, kind))??,
        };
        Ok(GpuTable { header: table.header, kind, binding })
    }

    pub fn kind(&self) -> TableKind {
        self.kind
    }

    fn bytes(&self) -> u64 {
        match &self.binding {
            TableBinding::Buffer(b) => b.size(),
            TableBinding::Texture(v, _) => {
                let t = v.texture();
                let texel = if self.kind == TableKind::TextureF16 { 8 } else { 16 };
                (t.width() * t.height() * t.depth_or_array_layers()) as u64 * texel
            }
        }
    }
}

/// The largest optical depth an f16 texel holds (f16's largest finite value is 65504).
const F16_MAX_DEPTH: f32 = 65000.0;

/// The table as a filtered 3D texture: x the length, y s_back, z s_front, as `data` is laid out.
fn texture(gpu: &GpuContext, table: &PreintegrationTable, kind: TableKind) -> Result<TableBinding> {
    let (ns, nl) = (table.header.n_scalar, table.header.n_length);
    let f32_texture = kind == TableKind::TextureF32;
    if f32_texture && !gpu.device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
        return Err(Error::Gpu(format!("{} cannot filter Rgba32Float textures (no FLOAT32_FILTERABLE): use --gpu-table texture-f16 or buffer", gpu.info.name)));
    }
    let max = gpu.device.limits().max_texture_dimension_3d;
    if ns.max(nl) > max {
        return Err(Error::Gpu(format!("a {ns}x{ns}x{nl} table is past {}'s largest 3D texture ({max} per side): use --gpu-table buffer", gpu.info.name)));
    }
    let size = wgpu::Extent3d { width: nl, height: ns, depth_or_array_layers: ns };
    let (format, bytes): (wgpu::TextureFormat, Vec<u8>) = if f32_texture {
        (wgpu::TextureFormat::Rgba32Float, bytemuck::cast_slice(&table.data).to_vec())
    } else {
        // Depths past f16's range (65504) clamp: at that depth nothing behind shows anyway, and an
        // infinity would make the filter's zero weights NaN.
        let halves: Vec<u16> = table.data.iter().flat_map(|e| [e[0], e[1], e[2], e[3].min(F16_MAX_DEPTH)]).map(|v| half::f16::from_f32(v).to_bits()).collect();
        (wgpu::TextureFormat::Rgba16Float, bytemuck::cast_slice(&halves).to_vec())
    };
    let texel = if f32_texture { 16 } else { 8 };
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("table"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D3,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    gpu.queue.write_texture(
        texture.as_image_copy(),
        &bytes,
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(nl * texel), rows_per_image: Some(ns) },
        size,
    );
    let sampler = gpu.device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("table"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    Ok(TableBinding::Texture(texture.create_view(&Default::default()), sampler))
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
    node_count: u32,
    flags: u32,
    isos: Vec<IsoLayerLayout>,
    host_bytes: usize,
    device_bytes: u64,
    setup_ms: f64,
    upload_ms: f64,
    reentry_slack: f32,
}

/// Errors the device reports while the shader is built or run, as one message.
fn scoped<T>(gpu: &GpuContext, what: &str, work: impl FnOnce() -> T) -> Result<T> {
    let validation = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let memory = gpu.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let value = work();
    let errors = [pollster::block_on(memory.pop()), pollster::block_on(validation.pop())];
    match errors.into_iter().flatten().next() {
        Some(e) => Err(Error::Gpu(format!("{} ({what}): {e}", gpu.describe()))),
        None => Ok(value),
    }
}

/// One binding may hold at most `max_storage_buffer_binding_size` bytes (128 MiB on portable
/// WebGPU and lavapipe; more on most discrete GPUs).
fn check_size(gpu: &GpuContext, what: &str, bytes: u64) -> Result<()> {
    let limit = gpu.limits.max_storage_buffer_binding_size.min(gpu.limits.max_buffer_size);
    if bytes > limit {
        return Err(Error::Gpu(format!(
            "{what} needs {bytes} bytes ({:.1} MiB) in one binding, but {} allows {limit} bytes ({:.1} MiB, \
             max_storage_buffer_binding_size): render a smaller mesh or image, or use --backend cpu",
            bytes as f64 / 1048576.0,
            gpu.info.name,
            limit as f64 / 1048576.0
        )));
    }
    Ok(())
}

/// A storage buffer holding `data` (at least one element: empty bindings are invalid).
fn storage<T: bytemuck::Pod + bytemuck::Zeroable>(gpu: &GpuContext, label: &str, data: &[T]) -> Result<wgpu::Buffer> {
    let one = [T::zeroed()];
    let data = if data.is_empty() { &one[..] } else { data };
    let bytes: &[u8] = bytemuck::cast_slice(data);
    check_size(gpu, label, bytes.len() as u64)?;
    scoped(gpu, &format!("uploading {label}"), || {
        gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: bytes, usage: wgpu::BufferUsages::STORAGE })
    })
}

impl<'a> GpuRaycaster<'a> {
    /// Pack `caster`'s mesh, field, BVH and isosurfaces for the GPU walk and upload them.
    pub fn new(gpu: &'a GpuContext, caster: &Raycaster<'a>) -> Result<GpuRaycaster<'a>> {
        let start = Instant::now();
        let (mesh, field, adjacency, bvh, convex, isos) = caster.parts();
        let point_field = field.association == Association::Point;
        let vertices: Vec<WalkVertex> = mesh
            .positions()
            .iter()
            .enumerate()
            .map(|(i, &position)| WalkVertex { position, value: if point_field { field.values[i] } else { 0.0 } })
            .collect();
        let cells = layout::walk_cells(mesh.tets(), adjacency.neighbors(), caster.feature_edges());
        let boundary: Vec<BoundaryFace> = bvh
            .faces
            .iter()
            .map(|&tf| {
                let (tet, face) = ((tf / 4) as usize, (tf % 4) as usize);
                let t = mesh.tets()[tet];
                BoundaryFace { ids: TET_FACES[face].map(|k| t[k]), tet: tet as u32 }
            })
            .collect();
        let cell_values: &[f32] = if point_field { &[] } else { &field.values };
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
        let isos = isos
            .iter()
            .map(|i| IsoLayerLayout { color: i.color.map(|c| c as f32), value: i.value as f32, opacity: i.opacity as f32, _pad: [0.0; 3] })
            .collect();
        let device_bytes = [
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
        };
        Ok(GpuRaycaster { upload_ms: start.elapsed().as_secs_f64() * 1e3, ..out })
    }

    /// Render `camera` with `table` (uploaded by `GpuTable::upload`).
    pub fn render(&self, camera: &Camera, table: &GpuTable, settings: RaycastSettings) -> Result<(Image, GpuRenderStats)> {
        let gpu = self.gpu;
        let begin = Instant::now();
        let pixels = camera.width as u64 * camera.height as u64;
        let image_bytes = pixels * 16;
        check_size(gpu, "the image", image_bytes)?;
        let start = match eye_start(self.mesh, camera) {
            Start::Inside { tet, weights } => Some((tet, self.mesh.tets()[tet as usize], weights)),
            Start::Outside => None,
        };
        let mut isos: [IsoLayerLayout; MAX_ISO_LAYERS] = [bytemuck::Zeroable::zeroed(); MAX_ISO_LAYERS];
        isos[..self.isos.len()].copy_from_slice(&self.isos);
        let params = WalkParams {
            table: table.header,
            early_termination: settings.early_termination as f32,
            max_steps: settings.max_steps,
            reentry_slack: self.reentry_slack,
            flags: self.flags,
            iso_count: self.isos.len() as u32,
            node_count: self.node_count,
            _pad: [0; 2],
            isos,
        };
        let timer = scoped(gpu, "creating the timestamp queries", || Timer::new(gpu))?;
        let (camera_buffer, params_buffer, image, counters, readback) = scoped(gpu, "allocating the frame's buffers", || {
            let uniform = |label: &str, bytes: &[u8]| gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: bytes, usage: wgpu::BufferUsages::UNIFORM });
            let storage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
            (
                uniform("camera", bytemuck::bytes_of(&WalkCamera::new(camera, self.mesh.origin(), start))),
                uniform("walk", bytemuck::bytes_of(&params)),
                gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some("image"), size: image_bytes, usage: storage, mapped_at_creation: false }),
                gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("counters"), contents: bytemuck::bytes_of(&WalkCounters::default()), usage: storage }),
                gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size: image_bytes + 16 + Timer::BYTES,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
            )
        })?;
        let buffers = [&camera_buffer, &params_buffer, &self.vertices, &self.cells, &self.cell_values, &self.nodes, &self.boundary];
        let pipeline = pipeline(gpu, table.kind)?;
        scoped(gpu, "running the raycast shader", || {
            let mut entries: Vec<wgpu::BindGroupEntry> = buffers.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
            match &table.binding {
                TableBinding::Buffer(b) => entries.push(wgpu::BindGroupEntry { binding: 7, resource: b.as_entire_binding() }),
                TableBinding::Texture(view, sampler) => {
                    entries.push(wgpu::BindGroupEntry { binding: 7, resource: wgpu::BindingResource::TextureView(view) });
                    entries.push(wgpu::BindGroupEntry { binding: 10, resource: wgpu::BindingResource::Sampler(sampler) });
                }
            }
            entries.push(wgpu::BindGroupEntry { binding: 8, resource: image.as_entire_binding() });
            entries.push(wgpu::BindGroupEntry { binding: 9, resource: counters.as_entire_binding() });
            let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("raycast"), layout: &pipeline.get_bind_group_layout(0), entries: &entries });
            let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("raycast") });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("raycast"), timestamp_writes: timer.as_ref().map(Timer::writes) });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(camera.width.div_ceil(8), camera.height.div_ceil(8), 1);
            }
            encoder.copy_buffer_to_buffer(&image, 0, &readback, 0, image_bytes);
            encoder.copy_buffer_to_buffer(&counters, 0, &readback, image_bytes, 16);
            if let Some(t) = &timer {
                t.resolve(&mut encoder, &readback, image_bytes + 16);
            }
            gpu.queue.submit([encoder.finish()]);
        })?;
        let bytes = map_read(gpu, &readback)?;
        let mut out = Image::new(camera.width, camera.height);
        out.pixels.copy_from_slice(bytemuck::cast_slice(&bytes[..image_bytes as usize]));
        let counts: WalkCounters = bytemuck::pod_read_unaligned(&bytes[image_bytes as usize..image_bytes as usize + 16]);
        let gpu_ms = timer.map(|t| t.ms(gpu, &bytes[image_bytes as usize + 16..]));
        drop(bytes);
        readback.unmap();
        let ms = begin.elapsed().as_secs_f64() * 1e3;
        let steps = counts.tet_steps();
        let render = RenderStats {
            ms,
            rays: pixels,
            tet_steps: steps,
            lost_rays: counts.lost_rays as u64,
            stuck_rays: counts.stuck_rays as u64,
            million_steps_per_s: steps as f64 / (gpu_ms.unwrap_or(ms) * 1e3),
            bytes_per_tet: (self.host_bytes as u64 + table.bytes()) as f64 / self.mesh.tet_count() as f64,
            setup_ms: self.setup_ms,
            convex: self.flags & layout::FLAG_CONVEX != 0,
        };
        let stats = GpuRenderStats {
            render,
            adapter: gpu.describe(),
            gpu_ms,
            upload_ms: self.upload_ms,
            device_bytes_per_tet: self.device_bytes as f64 / self.mesh.tet_count() as f64,
            gpu_table: table.kind.name(),
        };
        Ok((out, stats))
    }
}

/// The walk's pipeline for this kind of table, compiled on first use.
fn pipeline(gpu: &GpuContext, table: TableKind) -> Result<&wgpu::ComputePipeline> {
    let cached = &gpu.raycast_pipelines[table.is_texture() as usize];
    if let Some(p) = cached.get() {
        return Ok(p);
    }
    let module = scoped(gpu, "compiling shaders/raycast.wgsl", || {
        gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("raycast.wgsl"), source: wgpu::ShaderSource::Wgsl(shader_source(table).into()) })
    })?;
    let pipeline = scoped(gpu, "building the raycast pipeline", || {
        gpu.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("raycast"),
            layout: None,
            module: &module,
            entry_point: Some("raycast"),
            compilation_options: Default::default(),
            cache: None,
        })
    })?;
    Ok(cached.get_or_init(|| pipeline))
}

/// How long a frame may take before the device is declared hung (the walk's loops are all bounded,
/// so only a broken driver gets here).
const DEVICE_TIMEOUT: Duration = Duration::from_secs(600);

/// Map `buffer` for reading and wait, with the device's errors (a lost device, a timeout) as messages.
fn map_read(gpu: &GpuContext, buffer: &wgpu::Buffer) -> Result<wgpu::BufferView> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.device
        .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(DEVICE_TIMEOUT) })
        .map_err(|e| Error::Gpu(format!("{}: the device did not finish the frame: {e}", gpu.describe())))?;
    match rx.recv() {
        Ok(Ok(())) => buffer.slice(..).get_mapped_range().map_err(|e| Error::Gpu(format!("{}: reading the image back failed: {e}", gpu.describe()))),
        Ok(Err(e)) => Err(Error::Gpu(format!("{}: reading the image back failed: {e}", gpu.describe()))),
        Err(_) => Err(Error::Gpu(format!("{}: the device was lost before the image was read back", gpu.describe()))),
    }
}

/// Two timestamps around the compute pass, where the device has TIMESTAMP_QUERY.
struct Timer {
    queries: wgpu::QuerySet,
    resolved: wgpu::Buffer,
}

impl Timer {
    const BYTES: u64 = 16;

    fn new(gpu: &GpuContext) -> Option<Timer> {
        if !gpu.device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let queries = gpu.device.create_query_set(&wgpu::QuerySetDescriptor { label: Some("raycast time"), ty: wgpu::QueryType::Timestamp, count: 2 });
        let resolved = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamps"),
            size: Self::BYTES,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Some(Timer { queries, resolved })
    }

    fn writes(&self) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites { query_set: &self.queries, beginning_of_pass_write_index: Some(0), end_of_pass_write_index: Some(1) }
    }

    fn resolve(&self, encoder: &mut wgpu::CommandEncoder, into: &wgpu::Buffer, offset: u64) {
        encoder.resolve_query_set(&self.queries, 0..2, &self.resolved, 0);
        encoder.copy_buffer_to_buffer(&self.resolved, 0, into, offset, Self::BYTES);
    }

    fn ms(&self, gpu: &GpuContext, bytes: &[u8]) -> f64 {
        let t: [u64; 2] = bytemuck::pod_read_unaligned(&bytes[..16]);
        t[1].saturating_sub(t[0]) as f64 * gpu.queue.get_timestamp_period() as f64 * 1e-6
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::*;
    use std::mem::{offset_of, size_of};
    use wgpu::naga;

    /// (size, [(member, offset)]) of a Rust layout, padding members left out.
    macro_rules! rust_layout {
        ($t:ty, $($f:ident),*) => { (stringify!($t), size_of::<$t>(), vec![$((stringify!($f), offset_of!($t, $f))),*]) };
    }

    #[test]
    fn the_wgsl_structs_have_the_rust_layouts_offsets() {
        let module = naga::front::wgsl::parse_str(&shader_source(TableKind::Buffer)).expect("the shader parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let layouts = [
            rust_layout!(BvhNode, min, first_or_right, max, count),
            rust_layout!(TableHeader, s_min, s_max, max_length, n_scalar, n_length, scalar_scale, length_scale),
            rust_layout!(WalkVertex, position, value),
            rust_layout!(WalkCell, xor_ids, next),
            rust_layout!(BoundaryFace, ids, tet),
            rust_layout!(WalkCamera, eye, projection, forward, scale, right, aspect, up, width, height, start_tet, inv_size, start_ids, start_weights),
            rust_layout!(IsoLayerLayout, color, value, opacity),
            rust_layout!(WalkParams, table, early_termination, max_steps, reentry_slack, flags, iso_count, node_count, isos),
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
        let gpu = match GpuContext::new() {
            Ok(g) => g,
            Err(e) => {
                assert!(std::env::var_os("TETVR_REQUIRE_GPU").is_none(), "TETVR_REQUIRE_GPU is set: {e}");
                eprintln!("skipped: {e}");
                return;
            }
        };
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
