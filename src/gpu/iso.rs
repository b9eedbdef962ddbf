//! Host side of GPU Marching Tetrahedra (shaders/iso_scan.wgsl, iso_surface.wgsl): the GPU twin of
//! `iso::marching_tets::extract`, giving the same indexed surface: one shared vertex per crossing edge,
//! numbered in the CPU's order, triangles in the CPU's order, so a closed surface is closed here too.
//!
//! Stages, every isovalue in one pass: count each (isovalue, tet)'s triangles, scan the counts into
//! offsets, emit the corner keys; sort the corners by key (three stable radix sorts, least significant
//! key first); mark, scan and number the runs of equal keys (the vertices); write each vertex. The host
//! waits twice mid-way, for the triangle count and the vertex count, which size what follows.

use super::common::{bind_group, dispatch_linear, map_read, readback, scoped, stage_pipeline, stage_source, storage, uniform, zeroed, Timer};
use super::scan::exclusive_scan;
use super::sort::{key_bits, SortPairs};
use super::GpuContext;
use crate::iso::marching_tets::tet_orientation;
use crate::iso::IsoSurface;
use crate::layout::{IsoParams, IsoVertex, WalkVertex, ISO_COLOUR, MAX_GPU_ISOVALUES};
use crate::mesh::TetMesh;
use crate::{Error, Result};
use rayon::prelude::*;
use web_time::Instant;

/// What a GPU extraction measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GpuIsoStats {
    pub adapter: String,
    /// The extraction's passes on the device, from timestamp queries (absent without them).
    pub gpu_ms: Option<f64>,
    /// The passes by stage: counting, emitting and sorting, numbering, vertices.
    pub stage_gpu_ms: Option<[f64; 4]>,
    /// Uploading the mesh and field (once per mesh, not part of an extraction's wall time).
    pub upload_ms: f64,
    /// Reading the surface back.
    pub download_ms: f64,
    /// Device memory of the mesh and the extraction's buffers, per tet.
    pub device_bytes_per_tet: f64,
}

pub struct GpuIsoExtractor<'a> {
    gpu: &'a GpuContext,
    mesh: &'a TetMesh,
    vertices: wgpu::Buffer,
    tets: wgpu::Buffer,
    orientation: wgpu::Buffer,
    colour: Option<wgpu::Buffer>,
    mesh_bytes: u64,
    upload_ms: f64,
}

fn scan_source() -> String {
    stage_source(include_str!("../../shaders/iso_scan.wgsl"))
}

fn surface_source() -> String {
    stage_source(include_str!("../../shaders/iso_surface.wgsl"))
}

/// Each tet's orientation as `tet_orientation` gives it, 2 bits per tet (1 positive, 2 negative, 0 flat).
fn orientation_codes(mesh: &TetMesh) -> Vec<u32> {
    (0..mesh.tet_count().div_ceil(16))
        .into_par_iter()
        .map(|w| {
            (16 * w..(16 * w + 16).min(mesh.tet_count())).fold(0u32, |word, t| {
                let code = match tet_orientation(mesh.corners(t)) {
                    1 => 1,
                    -1 => 2,
                    _ => 0,
                };
                word | code << (2 * (t % 16))
            })
        })
        .collect()
}

impl<'a> GpuIsoExtractor<'a> {
    /// Upload the mesh, the point field `values` to contour and a second point field `colour` to
    /// interpolate at the vertices.
    pub fn new(gpu: &'a GpuContext, mesh: &'a TetMesh, values: &[f32], colour: Option<&[f32]>) -> Result<GpuIsoExtractor<'a>> {
        if values.len() != mesh.point_count() || colour.is_some_and(|c| c.len() != mesh.point_count()) {
            return Err(Error::Usage("GPU isosurfaces need point fields (one value per vertex)".into()));
        }
        if mesh.point_count() >= u32::MAX as usize {
            return Err(Error::Usage(format!("{} points: GPU isosurfaces handle fewer than 2^32 - 1", mesh.point_count())));
        }
        let start = Instant::now();
        let walk: Vec<WalkVertex> = mesh.positions().iter().zip(values).map(|(&position, &value)| WalkVertex { position, value }).collect();
        let codes = orientation_codes(mesh);
        let vertices = storage(gpu, "the vertices", &walk)?;
        let tets = storage(gpu, "the tets", mesh.tets())?;
        let orientation = storage(gpu, "the tets' orientations", &codes)?;
        let colour = colour.map(|c| storage(gpu, "the colour field", c)).transpose()?;
        let mesh_bytes = (std::mem::size_of_val(walk.as_slice()) + std::mem::size_of_val(mesh.tets()) + codes.len() * 4 + colour.as_ref().map_or(0, |_| values.len() * 4)) as u64;
        Ok(GpuIsoExtractor { gpu, mesh, vertices, tets, orientation, colour, mesh_bytes, upload_ms: start.elapsed().as_secs_f64() * 1e3 })
    }

    /// The isosurfaces at `isovalues`, as `marching_tets::extract` gives them.
    pub fn extract(&self, isovalues: &[f32]) -> Result<(IsoSurface, GpuIsoStats)> {
        let (gpu, mesh) = (self.gpu, self.mesh);
        if isovalues.len() > MAX_GPU_ISOVALUES {
            return Err(Error::Usage(format!("{} isovalues: the GPU extracts at most {MAX_GPU_ISOVALUES} in one pass; use --backend cpu or fewer values", isovalues.len())));
        }
        let tets = mesh.tet_count() as u64;
        let items = tets * isovalues.len() as u64;
        if items >= u32::MAX as u64 {
            return Err(Error::Usage(format!("{tets} tets x {} isovalues is more (isovalue, tet) pairs than one GPU pass numbers (2^32 - 1): use fewer isovalues or --backend cpu", isovalues.len())));
        }
        let items = items as u32;
        let mut params = IsoParams {
            tets: tets as u32,
            isovalue_count: isovalues.len() as u32,
            points: mesh.point_count() as u32,
            corners: 0,
            vertex_count: 0,
            flags: if self.colour.is_some() { ISO_COLOUR } else { 0 },
            _pad: [0; 2],
            isovalues: [[0.0; 4]; MAX_GPU_ISOVALUES / 4],
        };
        for (k, &v) in isovalues.iter().enumerate() {
            params.isovalues[k / 4][k % 4] = v;
        }
        let times = Timer::new(gpu, 4);
        let one = [0f32];
        let colour = match &self.colour {
            Some(c) => c,
            None => &storage(gpu, "no colour field", &one)?,
        };

        // Count each (isovalue, tet)'s triangles and scan them into offsets; the host reads the total
        // and each isovalue's first triangle.
        let counts = zeroed(gpu, "the triangle counts (4 bytes per tet and isovalue)", (items as u64 + 1) * 4)?;
        let scan_params = uniform(gpu, "iso", &params);
        let firsts: Vec<u32> = scoped(gpu, "counting the isosurface triangles", || -> Result<Vec<u32>> {
            let count = stage_pipeline(gpu, "iso_scan.wgsl", "iso_count", scan_source)?;
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("iso count"), timestamp_writes: times.as_ref().map(|t| t.pass(0)) });
                pass.set_pipeline(&count);
                pass.set_bind_group(0, &bind_group(gpu, "iso count", &count, &[(0, &scan_params), (1, &self.vertices), (2, &self.tets), (3, &self.orientation), (4, &counts)]), &[]);
                dispatch_linear(gpu, &mut pass, items.div_ceil(64));
                exclusive_scan(gpu, &mut pass, &counts, items + 1)?;
            }
            let back = readback(gpu, "the isovalues' first triangles", (isovalues.len() as u64 + 1) * 4);
            for k in 0..=isovalues.len() as u64 {
                encoder.copy_buffer_to_buffer(&counts, k * tets * 4, &back, k * 4, 4);
            }
            gpu.queue.submit([encoder.finish()]);
            let firsts = bytemuck::cast_slice(&map_read(gpu, &back)?).to_vec();
            Ok(firsts)
        })??;
        let triangles = *firsts.last().expect("isovalues + 1 offsets") as u64;
        if triangles * 3 >= u32::MAX as u64 {
            return Err(Error::Usage(format!("{triangles} triangles: more corners than one GPU pass numbers (2^32 - 1); use --backend cpu")));
        }
        let corners = (triangles * 3) as u32;
        params.corners = corners;

        // Emit the corners, sort them by (isovalue, hi, lo), number the runs; the host reads the
        // vertex count.
        let corner_keys = zeroed(gpu, "the triangle corners' keys (12 bytes each)", corners as u64 * 12)?;
        let gradients = zeroed(gpu, "the triangles' gradients (12 bytes each)", triangles * 12)?;
        let pairs = SortPairs::new(gpu, "the triangle corners", corners)?;
        let heads = zeroed(gpu, "the vertex marks (4 bytes per corner)", (corners as u64 + 1) * 4)?;
        let triangle_buffer = zeroed(gpu, "the triangles (12 bytes each)", corners as u64 * 4)?;
        let run_starts = zeroed(gpu, "the vertices' first corners (4 bytes per corner)", (corners as u64 + 1) * 4)?;
        let surface_params = uniform(gpu, "iso", &params);
        let (sorted, vertex_count) = scoped(gpu, "numbering the isosurface vertices", || -> Result<(usize, u32)> {
            let emit = stage_pipeline(gpu, "iso_scan.wgsl", "iso_emit", scan_source)?;
            let heads_pipeline = stage_pipeline(gpu, "iso_surface.wgsl", "iso_heads", surface_source)?;
            let number = stage_pipeline(gpu, "iso_surface.wgsl", "iso_number", surface_source)?;
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            let sorted;
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("iso emit"), timestamp_writes: times.as_ref().map(|t| t.pass(1)) });
                let buffers = [(0, &surface_params), (1, &self.vertices), (2, &self.tets), (3, &self.orientation), (4, &counts), (5, &corner_keys), (6, &pairs.values[0]), (7, &gradients)];
                pass.set_pipeline(&emit);
                pass.set_bind_group(0, &bind_group(gpu, "iso emit", &emit, &buffers), &[]);
                dispatch_linear(gpu, &mut pass, items.div_ceil(64));
                // Least significant key first: lo (a vertex index, or `points` at a mesh vertex), hi,
                // then the isovalue.
                pairs.gather(gpu, &mut pass, 0, &corner_keys, 3, 1)?;
                let mut at = pairs.sort_from(gpu, &mut pass, key_bits(mesh.point_count() as u32 + 1), 0)?;
                pairs.gather(gpu, &mut pass, at, &corner_keys, 3, 0)?;
                at = pairs.sort_from(gpu, &mut pass, key_bits(mesh.point_count() as u32), at)?;
                if isovalues.len() > 1 {
                    pairs.gather(gpu, &mut pass, at, &corner_keys, 3, 2)?;
                    at = pairs.sort_from(gpu, &mut pass, key_bits(isovalues.len() as u32), at)?;
                }
                sorted = at;
            }
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("iso number"), timestamp_writes: times.as_ref().map(|t| t.pass(2)) });
                pass.set_pipeline(&heads_pipeline);
                pass.set_bind_group(0, &bind_group(gpu, "iso heads", &heads_pipeline, &[(0, &surface_params), (5, &corner_keys), (6, &pairs.values[sorted]), (8, &heads)]), &[]);
                dispatch_linear(gpu, &mut pass, corners.div_ceil(64));
                exclusive_scan(gpu, &mut pass, &heads, corners + 1)?;
                let buffers = [(0, &surface_params), (5, &corner_keys), (6, &pairs.values[sorted]), (8, &heads), (9, &triangle_buffer), (10, &run_starts)];
                pass.set_pipeline(&number);
                pass.set_bind_group(0, &bind_group(gpu, "iso number", &number, &buffers), &[]);
                dispatch_linear(gpu, &mut pass, (corners + 1).div_ceil(64));
            }
            let back = readback(gpu, "the vertex count", 4);
            encoder.copy_buffer_to_buffer(&heads, corners as u64 * 4, &back, 0, 4);
            gpu.queue.submit([encoder.finish()]);
            let count: [u32; 1] = bytemuck::pod_read_unaligned(&map_read(gpu, &back)?);
            Ok((sorted, count[0]))
        })??;
        params.vertex_count = vertex_count;

        // Write the vertices and read the surface back.
        let vertex_params = uniform(gpu, "iso", &params);
        let surface_vertices = zeroed(gpu, "the surface vertices (32 bytes each)", vertex_count.max(1) as u64 * 32)?;
        let times_back = times.as_ref().map(|t| readback(gpu, "the pass times", t.bytes()));
        let vertex_back = readback(gpu, "the surface vertices", vertex_count as u64 * 32);
        let triangle_back = readback(gpu, "the triangles", corners as u64 * 4);
        scoped(gpu, "writing the isosurface vertices", || -> Result<()> {
            let write = stage_pipeline(gpu, "iso_surface.wgsl", "iso_vertices", surface_source)?;
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("iso vertices"), timestamp_writes: times.as_ref().map(|t| t.pass(3)) });
                let buffers = [(0, &vertex_params), (1, &self.vertices), (2, colour), (5, &corner_keys), (6, &pairs.values[sorted]), (7, &gradients), (10, &run_starts), (11, &surface_vertices)];
                pass.set_pipeline(&write);
                pass.set_bind_group(0, &bind_group(gpu, "iso vertices", &write, &buffers), &[]);
                dispatch_linear(gpu, &mut pass, vertex_count.div_ceil(64));
            }
            if vertex_count > 0 {
                encoder.copy_buffer_to_buffer(&surface_vertices, 0, &vertex_back, 0, vertex_count as u64 * 32);
                encoder.copy_buffer_to_buffer(&triangle_buffer, 0, &triangle_back, 0, corners as u64 * 4);
            }
            if let (Some(t), Some(back)) = (&times, &times_back) {
                t.resolve(&mut encoder, back, 0);
            }
            gpu.queue.submit([encoder.finish()]);
            Ok(())
        })??;
        let download = Instant::now();
        let mut surface = IsoSurface { colour_values: self.colour.as_ref().map(|_| Vec::new()), ..Default::default() };
        if vertex_count > 0 {
            let records: Vec<IsoVertex> = bytemuck::cast_slice(&map_read(gpu, &vertex_back)?).to_vec();
            let corners: Vec<u32> = bytemuck::cast_slice(&map_read(gpu, &triangle_back)?).to_vec();
            surface.positions = records.iter().map(|v| v.position).collect();
            surface.normals = records.iter().map(|v| v.normal).collect();
            if let Some(c) = &mut surface.colour_values {
                *c = records.iter().map(|v| v.colour).collect();
            }
            surface.triangles = corners.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            surface.surface_of = (0..isovalues.len()).flat_map(|k| std::iter::repeat_n(k as u32, (firsts[k + 1] - firsts[k]) as usize)).collect();
        }
        let download_ms = download.elapsed().as_secs_f64() * 1e3;
        let stage_gpu_ms = match (&times, &times_back) {
            (Some(t), Some(back)) => {
                let ms = t.pass_ms(gpu, &map_read(gpu, back)?);
                Some([ms[0], ms[1], ms[2], ms[3]])
            }
            _ => None,
        };
        let frame_bytes = (items as u64 + 1) * 4 + corners as u64 * 12 + triangles * 12 + pairs.bytes() + (corners as u64 + 1) * 8 + corners as u64 * 4 + vertex_count as u64 * 32;
        let stats = GpuIsoStats {
            adapter: gpu.describe(),
            gpu_ms: stage_gpu_ms.map(|s| s.iter().sum()),
            stage_gpu_ms,
            upload_ms: self.upload_ms,
            download_ms,
            device_bytes_per_tet: (self.mesh_bytes + frame_bytes) as f64 / tets.max(1) as f64,
        };
        Ok((surface, stats))
    }
}
