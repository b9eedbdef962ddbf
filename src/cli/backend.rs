//! `--backend cpu|gpu|auto`, shared by `render`, `compare` and `bench`: where ray casting runs.

use tetvr::camera::Camera;
use tetvr::image::Image;
use tetvr::optics::PreintegrationTable;
use tetvr::project::{ProjectSettings, ProjectStats, Projector};
use tetvr::raycast::{Integrator, RaycastSettings, Raycaster, RenderStats};

pub const CHOICES: [&str; 3] = ["cpu", "gpu", "auto"];

pub const HELP: &str = "Where ray casting or projection runs: cpu (rayon), gpu (the wgpu compute shaders; an error if no \
                        adapter opens), or auto (the GPU when a hardware adapter opens, else the CPU, saying which and \
                        why). The GPU integrates with the pre-integration table; --reference, --samples, and projection \
                        with isosurfaces or --context layers run on the CPU";

/// `--gpu-table`: how the GPU walk reads the pre-integration table.
pub const GPU_TABLES: [&str; 3] = ["buffer", "texture-f16", "texture-f32"];

pub const GPU_TABLE_HELP: &str = "How the GPU reads the pre-integration table: buffer (the CPU's f32 entries and arithmetic: \
                                  the CPU's picture), texture-f16 or texture-f32 (a 3D texture and the sampler's trilinear \
                                  filter; f32 needs FLOAT32_FILTERABLE). `tetvr bench --backend gpu` measures each";

pub enum Backend {
    Cpu,
    #[cfg(feature = "gpu")]
    Gpu(Box<tetvr::gpu::GpuContext>),
}

impl Backend {
    /// Open the backend `choice` names. `cpu_only`: why this request cannot run on the GPU, if it cannot.
    pub fn open(choice: &str, cpu_only: Option<&str>) -> anyhow::Result<Backend> {
        match (choice, cpu_only) {
            ("cpu", _) => Ok(Backend::Cpu),
            ("gpu", Some(why)) => anyhow::bail!("--backend gpu: {why} runs on the CPU only; use --backend cpu or auto"),
            ("auto", Some(why)) => {
                eprintln!("tetvr: backend cpu ({why} runs on the CPU only)");
                Ok(Backend::Cpu)
            }
            _ => open_gpu(choice == "auto"),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            #[cfg(feature = "gpu")]
            Backend::Gpu(_) => "gpu",
        }
    }

    /// Extract the isosurfaces of `values` on the GPU `repeat` times (the first compiles the shaders),
    /// keeping the fastest: the surface, its wall milliseconds without the upload, the GPU's
    /// statistics as JSON. None on the CPU backend (the caller extracts there, with its interval tree
    /// when it has one).
    pub fn iso(&self, mesh: &tetvr::TetMesh, values: &[f32], isovalues: &[f32], colour: Option<&[f32]>, repeat: usize) -> anyhow::Result<Option<(tetvr::iso::IsoSurface, f64, serde_json::Value)>> {
        let _ = (mesh, values, isovalues, colour, repeat);
        match self {
            Backend::Cpu => Ok(None),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu) => {
                let extractor = tetvr::gpu::GpuIsoExtractor::new(gpu, mesh, values, colour)?;
                let mut best: Option<(tetvr::iso::IsoSurface, f64, tetvr::gpu::GpuIsoStats)> = None;
                for _ in 0..repeat.max(1) {
                    let start = std::time::Instant::now();
                    let (surface, stats) = extractor.extract(isovalues)?;
                    let ms = start.elapsed().as_secs_f64() * 1e3;
                    if best.as_ref().is_none_or(|b| ms < b.1) {
                        best = Some((surface, ms, stats));
                    }
                }
                let (surface, ms, stats) = best.expect("at least one extraction");
                Ok(Some((surface, ms, serde_json::to_value(&stats)?)))
            }
        }
    }

    /// Prepare `caster`'s mesh for this backend (on the GPU: pack and upload it, once).
    pub fn walk<'a>(&'a self, caster: &'a Raycaster<'a>) -> anyhow::Result<Walk<'a>> {
        match self {
            Backend::Cpu => Ok(Walk::Cpu(caster)),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu) => Ok(Walk::Gpu(gpu, Box::new(tetvr::gpu::GpuRaycaster::new(gpu, caster)?))),
        }
    }

    /// Project `projector`'s mesh with `table` on this backend (read as `gpu_table` says on the GPU);
    /// the GPU's own statistics come as JSON next to the shared ones.
    pub fn project(&self, projector: &Projector, camera: &Camera, table: &PreintegrationTable, gpu_table: &str, settings: ProjectSettings, progress: &(dyn Fn(u64) + Sync)) -> anyhow::Result<(Image, ProjectStats, serde_json::Value)> {
        self.projection(projector)?.render(camera, table, gpu_table, settings, progress)
    }

    /// Prepare `projector`'s mesh for this backend (on the GPU: pack and upload it, once), for a
    /// caller that projects many frames.
    pub fn projection<'a>(&'a self, projector: &'a Projector<'a>) -> anyhow::Result<Projection<'a>> {
        match self {
            Backend::Cpu => Ok(Projection::Cpu(projector)),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu) => Ok(Projection::Gpu(gpu, Box::new(tetvr::gpu::GpuProjector::new(gpu, projector)?))),
        }
    }
}

/// A mesh ready to project on one backend.
pub enum Projection<'a> {
    Cpu(&'a Projector<'a>),
    #[cfg(feature = "gpu")]
    Gpu(&'a tetvr::gpu::GpuContext, Box<tetvr::gpu::GpuProjector<'a>>),
}

impl Projection<'_> {
    /// Project for `camera` with `table` (read as `gpu_table` says on the GPU); the GPU's own
    /// statistics come as JSON next to the shared ones.
    pub fn render(&self, camera: &Camera, table: &PreintegrationTable, gpu_table: &str, settings: ProjectSettings, progress: &(dyn Fn(u64) + Sync)) -> anyhow::Result<(Image, ProjectStats, serde_json::Value)> {
        match self {
            Projection::Cpu(projector) => {
                let _ = gpu_table;
                let (image, stats) = projector.render(camera, Integrator::Table(table), settings, progress);
                let json = serde_json::to_value(&stats)?;
                Ok((image, stats, json))
            }
            #[cfg(feature = "gpu")]
            Projection::Gpu(gpu, projector) => {
                let (image, stats) = projector.render(camera, &tetvr::gpu::GpuTable::upload(gpu, table, table_kind(gpu_table)?)?, settings)?;
                let json = serde_json::to_value(&stats)?;
                Ok((image, stats.project, json))
            }
        }
    }
}

#[cfg(feature = "gpu")]
fn table_kind(gpu_table: &str) -> anyhow::Result<tetvr::gpu::TableKind> {
    tetvr::gpu::TableKind::parse(gpu_table).ok_or_else(|| anyhow::anyhow!("--gpu-table {gpu_table}: use one of {}", GPU_TABLES.join(", ")))
}

/// A mesh ready to ray cast on one backend.
pub enum Walk<'a> {
    Cpu(&'a Raycaster<'a>),
    #[cfg(feature = "gpu")]
    Gpu(&'a tetvr::gpu::GpuContext, Box<tetvr::gpu::GpuRaycaster<'a>>),
}

impl Walk<'_> {
    /// Ray cast `camera` with `table` (read as `gpu_table` says on the GPU); the GPU's own statistics
    /// come as JSON next to the shared ones.
    pub fn render(&self, camera: &Camera, table: &PreintegrationTable, gpu_table: &str, settings: RaycastSettings, progress: &(dyn Fn(u64) + Sync)) -> anyhow::Result<(Image, RenderStats, serde_json::Value)> {
        match self {
            Walk::Cpu(caster) => {
                let _ = gpu_table;
                let (image, stats) = caster.render(camera, Integrator::Table(table), settings, progress);
                let json = serde_json::to_value(&stats)?;
                Ok((image, stats, json))
            }
            #[cfg(feature = "gpu")]
            Walk::Gpu(gpu, walk) => {
                let (image, stats) = walk.render(camera, &tetvr::gpu::GpuTable::upload(gpu, table, table_kind(gpu_table)?)?, settings)?;
                let json = serde_json::to_value(&stats)?;
                Ok((image, stats.render, json))
            }
        }
    }
}

#[cfg(feature = "gpu")]
fn open_gpu(auto: bool) -> anyhow::Result<Backend> {
    match tetvr::gpu::GpuContext::new() {
        Ok(gpu) if auto && gpu.info.device_type == wgpu::DeviceType::Cpu => {
            eprintln!("tetvr: backend cpu ({} is a software driver, slower than the CPU backend)", gpu.info.name);
            Ok(Backend::Cpu)
        }
        Ok(gpu) => {
            eprintln!("tetvr: backend gpu ({})", gpu.describe());
            Ok(Backend::Gpu(Box::new(gpu)))
        }
        Err(e) if auto => {
            eprintln!("tetvr: backend cpu ({e})");
            Ok(Backend::Cpu)
        }
        Err(e) => Err(e.into()),
    }
}

#[cfg(not(feature = "gpu"))]
fn open_gpu(auto: bool) -> anyhow::Result<Backend> {
    let why = "this tetvr was built without the `gpu` feature";
    if auto {
        eprintln!("tetvr: backend cpu ({why})");
        return Ok(Backend::Cpu);
    }
    anyhow::bail!("--backend gpu: {why}; rebuild with default features")
}
