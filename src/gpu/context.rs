//! One wgpu device for all GPU stages, with the adapter's own limits (wgpu's defaults cap storage
//! buffers at 128 MiB; a 5M-tet mesh needs more).

use crate::{Error, Result};

pub struct GpuContext {
    pub info: wgpu::AdapterInfo,
    /// The limits buffers are checked against (the adapter's own; a test may lower them).
    pub limits: wgpu::Limits,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// Compiled once per device: a driver may take seconds to compile the walk (lavapipe does).
    /// The walk reading its table from a buffer, and from a texture.
    pub(crate) raycast_pipelines: [std::sync::OnceLock<wgpu::ComputePipeline>; 2],
    /// The deep walk's (`raycast_runs`), the same way.
    pub(crate) raycast_runs_pipelines: [std::sync::OnceLock<wgpu::ComputePipeline>; 2],
    /// The projector's classification and drawing, likewise.
    pub(crate) project_pipelines: [[std::sync::OnceLock<wgpu::ComputePipeline>; 2]; 2],
    /// The small stages (scan, sort, binning, isosurfaces) by entry point, compiled on first use.
    pub(crate) stage_pipelines: std::sync::Mutex<std::collections::HashMap<&'static str, wgpu::ComputePipeline>>,
    /// In the browser, the device's errors arrive later than the work that caused them: they are
    /// kept here and reported by the next read-back (`common::scoped`).
    #[cfg(target_arch = "wasm32")]
    pub(crate) deferred_errors: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

#[cfg(not(target_arch = "wasm32"))]
const NO_GPU: &str = "install a Vulkan driver (on Debian: apt-get install mesa-vulkan-drivers, which includes the \
                      lavapipe software driver) or use the CPU backend (--backend cpu, or auto to fall back)";
#[cfg(target_arch = "wasm32")]
const NO_GPU: &str = "this browser offers no WebGPU adapter (Chromium: start it with --enable-unsafe-webgpu)";

impl GpuContext {
    /// The highest-performance adapter there is, or an error saying what to install.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new() -> Result<GpuContext> {
        pollster::block_on(GpuContext::open())
    }

    /// `new` where nothing may block (the browser: its WebGPU answers through the event loop).
    pub async fn open() -> Result<GpuContext> {
        let adapter = instance()
            .request_adapter(&wgpu::RequestAdapterOptions { power_preference: wgpu::PowerPreference::HighPerformance, ..Default::default() })
            .await
            .map_err(|e| Error::Gpu(if cfg!(target_arch = "wasm32") { NO_GPU.to_string() } else { format!("no GPU adapter found ({e}): {NO_GPU}") }))?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        // Timestamps, where the adapter has them, time the shaders alone (`gpu_ms`); f32 textures can
        // hold the pre-integration table where they can be filtered.
        let features = adapter.features() & (wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::FLOAT32_FILTERABLE);
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor { label: Some("tetvr"), required_features: features, required_limits: limits.clone(), ..Default::default() })
            .await
            .map_err(|e| Error::Gpu(format!("{} ({:?}): cannot open a device: {e}", info.name, info.backend)))?;
        Ok(GpuContext {
            info,
            limits,
            device,
            queue,
            raycast_pipelines: Default::default(),
            raycast_runs_pipelines: Default::default(),
            project_pipelines: Default::default(),
            stage_pipelines: Default::default(),
            #[cfg(target_arch = "wasm32")]
            deferred_errors: Default::default(),
        })
    }

    /// A device for a test, or None with the reason on stderr where no adapter opens. Where CI installs
    /// lavapipe it sets TETVR_REQUIRE_GPU=1, and a missing adapter panics instead of skipping.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn for_tests() -> Option<GpuContext> {
        match GpuContext::new() {
            Ok(g) => Some(g),
            Err(e) => {
                assert!(std::env::var_os("TETVR_REQUIRE_GPU").is_none(), "TETVR_REQUIRE_GPU is set: {e}");
                eprintln!("skipped: {e}");
                None
            }
        }
    }

    /// A software driver (lavapipe, SwiftShader): correct, but slower than the CPU backend.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// One line naming the adapter, its driver and backend.
    pub fn describe(&self) -> String {
        describe(&self.info)
    }
}

pub fn describe(info: &wgpu::AdapterInfo) -> String {
    // A browser's WebGPU names neither the adapter nor its driver.
    let name = if info.name.is_empty() { "unnamed adapter" } else { &info.name };
    let driver = format!("{} {}", info.driver, info.driver_info);
    let driver = if driver.trim().is_empty() { String::new() } else { format!(", driver {driver}") };
    format!("{name} ({:?}, {:?}{driver})", info.device_type, info.backend)
}

/// Every adapter wgpu can see, described.
#[cfg(not(target_arch = "wasm32"))]
pub fn adapters() -> Vec<String> {
    pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all())).iter().map(|a| describe(&a.get_info())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where CI installs lavapipe it sets TETVR_REQUIRE_GPU=1, so a missing adapter fails there; on a
    /// machine without a Vulkan driver the test says so and passes.
    #[test]
    fn a_device_opens_with_the_adapters_limits_or_the_error_says_what_to_install() {
        match GpuContext::new() {
            Ok(gpu) => {
                assert!(gpu.device.limits().max_storage_buffer_binding_size >= 128 << 20, "{}", gpu.describe());
                assert!(!adapters().is_empty());
            }
            Err(e) => {
                assert!(std::env::var_os("TETVR_REQUIRE_GPU").is_none(), "TETVR_REQUIRE_GPU is set: {e}");
                assert!(e.to_string().contains("mesa-vulkan-drivers"), "{e}");
                eprintln!("skipped: {e}");
            }
        }
    }
}
