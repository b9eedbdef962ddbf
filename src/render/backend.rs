//! Where rendering and extraction run: the CPU (rayon), or a GPU device opened once and kept (its
//! compiled shaders with it) for any number of renderers.

use super::options::BackendChoice;
use crate::camera::Camera;
use crate::image::Image;
use crate::optics::PreintegrationTable;
use crate::progress::Progress;
use crate::project::{ProjectSettings, ProjectStats, Projector};
use crate::raycast::occlusion::{Occlusion, OcclusionStart};
use crate::raycast::{Integrator, RaycastSettings, Raycaster, RenderStats};
use super::deep::DeepImage;
use crate::{Error, Result};

/// An opened backend.
pub enum Backend {
    Cpu,
    #[cfg(feature = "gpu")]
    Gpu(Box<crate::gpu::GpuContext>),
}

/// A backend as chosen, with the line that says which and why where the choice was not plain
/// (`auto`, or a GPU's name): `tetvr: backend cpu (llvmpipe is a software driver, ...)`.
pub struct Chosen {
    pub backend: Backend,
    pub note: Option<String>,
}

impl Backend {
    /// Open the backend `choice` names. `cpu_only`: why this request cannot run on the GPU, if it
    /// cannot (`RenderOptions::cpu_only`): a GPU is then refused, `auto` falls back to the CPU.
    pub fn choose(choice: BackendChoice, cpu_only: Option<&str>) -> Result<Chosen> {
        match (choice, cpu_only) {
            (BackendChoice::Cpu, _) => Ok(Chosen { backend: Backend::Cpu, note: None }),
            (BackendChoice::Gpu, Some(why)) => Err(Error::Usage(format!("--backend gpu: {why} runs on the CPU only; use --backend cpu or auto"))),
            (BackendChoice::Auto, Some(why)) => Ok(Chosen { backend: Backend::Cpu, note: Some(format!("backend cpu ({why} runs on the CPU only)")) }),
            (choice, None) => open_gpu(choice == BackendChoice::Auto),
        }
    }

    /// `choose` without the note.
    pub fn open(choice: BackendChoice, cpu_only: Option<&str>) -> Result<Backend> {
        Backend::choose(choice, cpu_only).map(|c| c.backend)
    }

    pub fn is_gpu(&self) -> bool {
        !matches!(self, Backend::Cpu)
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
    pub fn iso(&self, mesh: &crate::TetMesh, values: &[f32], isovalues: &[f32], colour: Option<&[f32]>, repeat: usize) -> Result<Option<(crate::iso::IsoSurface, f64, serde_json::Value)>> {
        let _ = (mesh, values, isovalues, colour, repeat);
        match self {
            Backend::Cpu => Ok(None),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu) => {
                let extractor = crate::gpu::GpuIsoExtractor::new(gpu, mesh, values, colour)?;
                let mut best: Option<(crate::iso::IsoSurface, f64, crate::gpu::GpuIsoStats)> = None;
                for _ in 0..repeat.max(1) {
                    let start = web_time::Instant::now();
                    let (surface, stats) = extractor.extract(isovalues)?;
                    let ms = start.elapsed().as_secs_f64() * 1e3;
                    if best.as_ref().is_none_or(|b| ms < b.1) {
                        best = Some((surface, ms, stats));
                    }
                }
                let (surface, ms, stats) = best.expect("at least one extraction");
                Ok(Some((surface, ms, serde_json::to_value(&stats).expect("plain statistics serialise"))))
            }
        }
    }

    /// Prepare `caster`'s mesh for this backend (on the GPU: pack and upload it, once).
    pub fn walk<'a>(&'a self, caster: &Raycaster<'a>) -> Result<Walk<'a>> {
        let _ = caster;
        match self {
            Backend::Cpu => Ok(Walk::Cpu),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu) => Ok(Walk::Gpu(gpu, Box::new(crate::gpu::GpuRaycaster::new(gpu, caster)?))),
        }
    }

    /// Project `projector`'s mesh with `table` on this backend (read as `gpu_table` says on the GPU);
    /// the GPU's own statistics come as JSON next to the shared ones.
    pub fn project(&self, projector: &Projector, camera: &Camera, table: &PreintegrationTable, gpu_table: &str, settings: ProjectSettings, progress: &dyn Progress) -> Result<(Image, ProjectStats, MethodStats)> {
        self.projection(projector)?.render(projector, camera, table, gpu_table, settings, progress)
    }

    /// Prepare `projector`'s mesh for this backend (on the GPU: pack and upload it, once), for a
    /// caller that projects many frames.
    pub fn projection<'a>(&'a self, projector: &Projector) -> Result<Projection<'a>> {
        let _ = projector;
        match self {
            Backend::Cpu => Ok(Projection::Cpu),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu) => Ok(Projection::Gpu(gpu, Box::new(crate::gpu::GpuProjector::new(gpu, projector)?))),
        }
    }
}

/// What one method measured on one backend: a frame's own statistics, serialised flat beside the
/// scene's (the keys `tetvr render --stats` writes).
#[derive(Debug, Clone, serde::Serialize)]
#[serde(untagged)]
pub enum MethodStats {
    Raycast(RenderStats),
    Project(ProjectStats),
    /// The CPU's ray-casting statistics and what only the GPU has (its timings, the upload).
    #[cfg(feature = "gpu")]
    GpuRaycast(crate::gpu::GpuRenderStats),
    #[cfg(feature = "gpu")]
    GpuProject(crate::gpu::GpuProjectStats),
}

/// A projector's mesh ready to project on one backend; each frame is drawn with the projector it
/// was made from.
pub enum Projection<'a> {
    Cpu,
    #[cfg(feature = "gpu")]
    Gpu(&'a crate::gpu::GpuContext, Box<crate::gpu::GpuProjector<'a>>),
    /// Holds the lifetime in a build without the `gpu` feature; never made.
    #[cfg(not(feature = "gpu"))]
    #[doc(hidden)]
    NoGpu(std::convert::Infallible, std::marker::PhantomData<&'a ()>),
}

impl Projection<'_> {
    /// Project for `camera` with `table` (read as `gpu_table` says on the GPU); the GPU's own
    /// statistics come as JSON next to the shared ones.
    pub fn render(&self, projector: &Projector, camera: &Camera, table: &PreintegrationTable, gpu_table: &str, settings: ProjectSettings, progress: &dyn Progress) -> Result<(Image, ProjectStats, MethodStats)> {
        match self {
            Projection::Cpu => {
                let _ = gpu_table;
                let (image, stats) = projector.render(camera, Integrator::Table(table), settings, progress);
                Ok((image, stats.clone(), MethodStats::Project(stats)))
            }
            #[cfg(feature = "gpu")]
            Projection::Gpu(gpu, on_gpu) => {
                let (image, stats) = on_gpu.render(projector, camera, &crate::gpu::GpuTable::upload(gpu, table, table_kind(gpu_table)?)?, settings)?;
                Ok((image, stats.project.clone(), MethodStats::GpuProject(stats)))
            }
            #[cfg(not(feature = "gpu"))]
            Projection::NoGpu(never, _) => match *never {},
        }
    }
}

#[cfg(feature = "gpu")]
fn table_kind(gpu_table: &str) -> Result<crate::gpu::TableKind> {
    crate::gpu::TableKind::parse(gpu_table).ok_or_else(|| Error::Usage(format!("--gpu-table {gpu_table}: use one of {}", super::options::GPU_TABLES.join(", "))))
}

/// A ray caster's mesh ready to walk on one backend; each frame is cast with the caster it was made
/// from.
pub enum Walk<'a> {
    Cpu,
    #[cfg(feature = "gpu")]
    Gpu(&'a crate::gpu::GpuContext, Box<crate::gpu::GpuRaycaster<'a>>),
    /// Holds the lifetime in a build without the `gpu` feature; never made.
    #[cfg(not(feature = "gpu"))]
    #[doc(hidden)]
    NoGpu(std::convert::Infallible, std::marker::PhantomData<&'a ()>),
}

impl Walk<'_> {
    /// Ray cast `camera` with `table` (read as `gpu_table` says on the GPU); the GPU's own statistics
    /// come as JSON next to the shared ones.
    pub fn render(&self, caster: &Raycaster, camera: &Camera, table: &PreintegrationTable, gpu_table: &str, settings: RaycastSettings, progress: &dyn Progress) -> Result<(Image, RenderStats, MethodStats)> {
        match self {
            Walk::Cpu => {
                let _ = gpu_table;
                let (image, stats) = caster.render(camera, Integrator::Table(table), settings, progress);
                Ok((image, stats.clone(), MethodStats::Raycast(stats)))
            }
            #[cfg(feature = "gpu")]
            Walk::Gpu(gpu, walk) => {
                let (image, stats) = walk.render(camera, &crate::gpu::GpuTable::upload(gpu, table, table_kind(gpu_table)?)?, settings)?;
                Ok((image, stats.render.clone(), MethodStats::GpuRaycast(stats)))
            }
            #[cfg(not(feature = "gpu"))]
            Walk::NoGpu(never, _) => match *never {},
        }
    }
}

impl Walk<'_> {
    /// `render` where nothing may wait for the device (the browser's WebGPU): the GPU's frame is read
    /// back through the event loop; the CPU renders as `render` does.
    #[cfg(target_arch = "wasm32")]
    pub async fn render_async(&self, caster: &Raycaster<'_>, camera: &Camera, table: &PreintegrationTable, gpu_table: &str, settings: RaycastSettings) -> Result<(Image, RenderStats, MethodStats)> {
        match self {
            #[cfg(feature = "gpu")]
            Walk::Gpu(gpu, walk) => {
                let (image, stats) = walk.render_async(camera, &crate::gpu::GpuTable::upload(gpu, table, table_kind(gpu_table)?)?, settings).await?;
                Ok((image, stats.render.clone(), MethodStats::GpuRaycast(stats)))
            }
            _ => self.render(caster, camera, table, gpu_table, settings, &crate::progress::Quiet),
        }
    }

    /// `caster`'s runs per pixel (`Raycaster::render_runs`: no early termination) with `table` on
    /// this backend, and how many pixels overflowed the GPU's first pass (walked again; 0 on the CPU).
    #[allow(clippy::too_many_arguments)]
    pub fn render_runs(&self, caster: &Raycaster, camera: &Camera, table: &PreintegrationTable, gpu_table: &str, settings: RaycastSettings, progress: &dyn Progress) -> Result<(DeepImage, RenderStats, usize)> {
        match self {
            Walk::Cpu => {
                let _ = gpu_table;
                let (deep, stats) = caster.render_runs(camera, Integrator::Table(table), settings, progress);
                Ok((deep, stats, 0))
            }
            #[cfg(feature = "gpu")]
            Walk::Gpu(gpu, walk) => {
                let (deep, stats, overflowed) = walk.render_runs(camera, &crate::gpu::GpuTable::upload(gpu, table, table_kind(gpu_table)?)?, settings, crate::gpu::RUN_SLOTS)?;
                Ok((deep, stats.render, overflowed))
            }
            #[cfg(not(feature = "gpu"))]
            Walk::NoGpu(never, _) => match *never {},
        }
    }

    /// `caster`'s vertex light toward `directions` (`Raycaster::vertex_light`) on this backend,
    /// with `table`, shadow rays stopping at `max_alpha` (`shaders/raycast.wgsl`'s
    /// `vertex_light_pass` on the GPU).
    pub fn vertex_light(&self, caster: &Raycaster, directions: &[glam::DVec3], table: &PreintegrationTable, max_alpha: f64) -> Result<(Vec<f32>, crate::raycast::vertex_light::LightStats)> {
        match self {
            Walk::Cpu => Ok(caster.vertex_light(directions, Integrator::Table(table), max_alpha)),
            #[cfg(feature = "gpu")]
            Walk::Gpu(gpu, walk) => walk.vertex_light(&caster.light_points(), directions, &crate::gpu::GpuTable::upload(gpu, table, crate::gpu::TableKind::Buffer)?, max_alpha),
            #[cfg(not(feature = "gpu"))]
            Walk::NoGpu(never, _) => match *never {},
        }
    }

    /// `caster`'s ambient occlusion from `starts` (`Raycaster::vertex_occlusion`) on this backend,
    /// with `table` (`shaders/raycast.wgsl`'s `vertex_occlusion_pass` on the GPU).
    pub fn vertex_occlusion(&self, caster: &Raycaster, starts: &[OcclusionStart], occlusion: Occlusion, table: &PreintegrationTable) -> Result<(Vec<f32>, crate::raycast::vertex_light::LightStats)> {
        match self {
            Walk::Cpu => Ok(caster.vertex_occlusion(starts, occlusion, Integrator::Table(table))),
            #[cfg(feature = "gpu")]
            Walk::Gpu(gpu, walk) => walk.vertex_occlusion(starts, occlusion, &crate::gpu::GpuTable::upload(gpu, table, crate::gpu::TableKind::Buffer)?),
            #[cfg(not(feature = "gpu"))]
            Walk::NoGpu(never, _) => match *never {},
        }
    }
}

/// In the browser a device opens through the event loop: `GpuContext::open().await`, then
/// `Backend::Gpu`.
#[cfg(all(feature = "gpu", target_arch = "wasm32"))]
fn open_gpu(auto: bool) -> Result<Chosen> {
    let why = "in the browser the GPU opens asynchronously (GpuContext::open)";
    if auto {
        return Ok(Chosen { backend: Backend::Cpu, note: Some(format!("backend cpu ({why})")) });
    }
    Err(Error::Usage(format!("--backend gpu: {why}")))
}

#[cfg(all(feature = "gpu", not(target_arch = "wasm32")))]
fn open_gpu(auto: bool) -> Result<Chosen> {
    match crate::gpu::GpuContext::new() {
        Ok(gpu) if auto && gpu.is_software() => {
            let note = format!("backend cpu ({} is a software driver, slower than the CPU backend)", gpu.info.name);
            Ok(Chosen { backend: Backend::Cpu, note: Some(note) })
        }
        Ok(gpu) => Ok(Chosen { note: Some(format!("backend gpu ({})", gpu.describe())), backend: Backend::Gpu(Box::new(gpu)) }),
        Err(e) if auto => Ok(Chosen { backend: Backend::Cpu, note: Some(format!("backend cpu ({e})")) }),
        Err(e) => Err(e),
    }
}

#[cfg(not(feature = "gpu"))]
fn open_gpu(auto: bool) -> Result<Chosen> {
    let why = "this tetvr was built without the `gpu` feature";
    if auto {
        return Ok(Chosen { backend: Backend::Cpu, note: Some(format!("backend cpu ({why})")) });
    }
    Err(Error::Usage(format!("--backend gpu: {why}; rebuild with default features")))
}
