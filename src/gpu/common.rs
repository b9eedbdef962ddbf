//! What every GPU stage's host side does the same way: device errors as messages, buffers checked
//! against the device's limits, reading results back with a timeout, and timestamp queries.

use super::GpuContext;
use crate::{Error, Result};
use wgpu::util::DeviceExt;

/// Errors the device reports while the shader is built or run, as one message.
#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn scoped<T>(gpu: &GpuContext, what: &str, work: impl FnOnce() -> T) -> Result<T> {
    let validation = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let memory = gpu.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let value = work();
    let errors = [pollster::block_on(memory.pop()), pollster::block_on(validation.pop())];
    match errors.into_iter().flatten().next() {
        Some(e) => Err(Error::Gpu(format!("{} ({what}): {e}", gpu.describe()))),
        None => Ok(value),
    }
}

/// `scoped` in the browser, where waiting for the scopes would block the event loop that answers
/// them: their errors are kept on the context, and the next read-back (`FrameOutput::read_async`)
/// reports the first.
#[cfg(target_arch = "wasm32")]
pub(crate) fn scoped<T>(gpu: &GpuContext, what: &str, work: impl FnOnce() -> T) -> Result<T> {
    let validation = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let memory = gpu.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let value = work();
    let (memory, validation) = (memory.pop(), validation.pop());
    let (errors, prefix) = (gpu.deferred_errors.clone(), format!("{} ({what})", gpu.describe()));
    wasm_bindgen_futures::spawn_local(async move {
        for e in [memory.await, validation.await].into_iter().flatten() {
            errors.lock().unwrap_or_else(|poisoned| poisoned.into_inner()).push(format!("{prefix}: {e}"));
        }
    });
    Ok(value)
}

/// One binding may hold at most `max_storage_buffer_binding_size` bytes (128 MiB on portable
/// WebGPU and lavapipe; more on most discrete GPUs).
pub(crate) fn check_size(gpu: &GpuContext, what: &str, bytes: u64) -> Result<()> {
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
pub(crate) fn storage<T: bytemuck::Pod + bytemuck::Zeroable>(gpu: &GpuContext, label: &str, data: &[T]) -> Result<wgpu::Buffer> {
    let one = [T::zeroed()];
    let data = if data.is_empty() { &one[..] } else { data };
    let bytes: &[u8] = bytemuck::cast_slice(data);
    check_size(gpu, label, bytes.len() as u64)?;
    scoped(gpu, &format!("uploading {label}"), || {
        gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: bytes, usage: wgpu::BufferUsages::STORAGE })
    })
}

/// How long a frame may take before the device is declared hung (the walk's loops are all bounded,
/// so only a broken driver gets here).
#[cfg(not(target_arch = "wasm32"))]
const DEVICE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(600);

/// Map `buffer` for reading and wait, with the device's errors (a lost device, a timeout) as messages.
#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn map_read(gpu: &GpuContext, buffer: &wgpu::Buffer) -> Result<wgpu::BufferView> {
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

/// In the browser nothing may wait for the device: only the stages that read back asynchronously
/// (`FrameOutput::read_async`: the ray-casting frame) run there, and the others say so.
#[cfg(target_arch = "wasm32")]
pub(crate) fn map_read(gpu: &GpuContext, _buffer: &wgpu::Buffer) -> Result<wgpu::BufferView> {
    Err(Error::Gpu(format!("{}: in the browser this stage cannot wait for the GPU; it runs on the CPU backend there", gpu.describe())))
}

/// `map_read` through the event loop (the browser), then the errors the device reported since the
/// last read-back (`scoped`).
#[cfg(target_arch = "wasm32")]
pub(crate) async fn map_read_async(gpu: &GpuContext, buffer: &wgpu::Buffer) -> Result<wgpu::BufferView> {
    let mapped = Mapped::default();
    let signal = mapped.clone();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| signal.set(r));
    let result = mapped.await;
    if let Some(e) = gpu.deferred_errors.lock().unwrap_or_else(|poisoned| poisoned.into_inner()).drain(..).next() {
        return Err(Error::Gpu(e));
    }
    result.map_err(|e| Error::Gpu(format!("{}: reading the image back failed: {e}", gpu.describe())))?;
    buffer.slice(..).get_mapped_range().map_err(|e| Error::Gpu(format!("{}: reading the image back failed: {e}", gpu.describe())))
}

/// The outcome of a `map_async`, as a future: set by its callback, which wakes the task waiting.
#[cfg(target_arch = "wasm32")]
#[derive(Clone, Default)]
struct Mapped(std::rc::Rc<std::cell::RefCell<MapState>>);

/// A map's outcome once its callback ran, and the task to wake then.
#[cfg(target_arch = "wasm32")]
type MapState = (Option<std::result::Result<(), wgpu::BufferAsyncError>>, Option<std::task::Waker>);

#[cfg(target_arch = "wasm32")]
impl Mapped {
    fn set(&self, result: std::result::Result<(), wgpu::BufferAsyncError>) {
        let waker = {
            let mut state = self.0.borrow_mut();
            state.0 = Some(result);
            state.1.take()
        };
        if let Some(w) = waker {
            w.wake();
        }
    }
}

#[cfg(target_arch = "wasm32")]
impl std::future::Future for Mapped {
    type Output = std::result::Result<(), wgpu::BufferAsyncError>;
    fn poll(self: std::pin::Pin<&mut Self>, cx: &mut std::task::Context<'_>) -> std::task::Poll<Self::Output> {
        let mut state = self.0.borrow_mut();
        match state.0.take() {
            Some(result) => std::task::Poll::Ready(result),
            None => {
                state.1 = Some(cx.waker().clone());
                std::task::Poll::Pending
            }
        }
    }
}

/// Two timestamps around each of a frame's compute passes, where the device has TIMESTAMP_QUERY.
pub(crate) struct Timer {
    queries: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    passes: u32,
}

impl Timer {
    /// Bytes one pass's two timestamps take.
    pub(crate) const BYTES: u64 = 16;

    pub(crate) fn new(gpu: &GpuContext, passes: u32) -> Option<Timer> {
        if !gpu.device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let queries = gpu.device.create_query_set(&wgpu::QuerySetDescriptor { label: Some("pass times"), ty: wgpu::QueryType::Timestamp, count: 2 * passes });
        let resolved = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamps"),
            size: Self::BYTES * passes as u64,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Some(Timer { queries, resolved, passes })
    }

    pub(crate) fn bytes(&self) -> u64 {
        Self::BYTES * self.passes as u64
    }

    /// The timestamp writes of pass `k`.
    pub(crate) fn pass(&self, k: u32) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites { query_set: &self.queries, beginning_of_pass_write_index: Some(2 * k), end_of_pass_write_index: Some(2 * k + 1) }
    }

    pub(crate) fn writes(&self) -> wgpu::ComputePassTimestampWrites<'_> {
        self.pass(0)
    }

    pub(crate) fn resolve(&self, encoder: &mut wgpu::CommandEncoder, into: &wgpu::Buffer, offset: u64) {
        encoder.resolve_query_set(&self.queries, 0..2 * self.passes, &self.resolved, 0);
        encoder.copy_buffer_to_buffer(&self.resolved, 0, into, offset, self.bytes());
    }

    /// Milliseconds of each pass, from the resolved timestamps in `bytes`.
    pub(crate) fn pass_ms(&self, gpu: &GpuContext, bytes: &[u8]) -> Vec<f64> {
        let period = gpu.queue.get_timestamp_period() as f64 * 1e-6;
        (0..self.passes as usize)
            .map(|k| {
                let t: [u64; 2] = bytemuck::pod_read_unaligned(&bytes[16 * k..16 * k + 16]);
                t[1].saturating_sub(t[0]) as f64 * period
            })
            .collect()
    }

    pub(crate) fn ms(&self, gpu: &GpuContext, bytes: &[u8]) -> f64 {
        self.pass_ms(gpu, bytes).iter().sum()
    }
}

/// Dispatch `groups` workgroups of a stage that numbers them as shaders/common/dispatch.wgsl does: past
/// the device's per-dimension limit (65535 on most) the rest go in further rows, and the stage skips
/// workgroup numbers past its work.
pub(crate) fn dispatch_linear(gpu: &GpuContext, pass: &mut wgpu::ComputePass, groups: u32) {
    let row = gpu.limits.max_compute_workgroups_per_dimension.max(1);
    pass.dispatch_workgroups(groups.clamp(1, row), groups.div_ceil(row).max(1), 1);
}

/// A uniform buffer holding `value`.
pub(crate) fn uniform<T: bytemuck::Pod>(gpu: &GpuContext, label: &str, value: &T) -> wgpu::Buffer {
    gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: bytemuck::bytes_of(value), usage: wgpu::BufferUsages::UNIFORM })
}

/// A zeroed storage buffer of `bytes` (at least 4), checked against the device's limits; `COPY_SRC`
/// and `COPY_DST` so a stage's result can be copied on or read back.
pub(crate) fn zeroed(gpu: &GpuContext, label: &str, bytes: u64) -> Result<wgpu::Buffer> {
    check_size(gpu, label, bytes)?;
    scoped(gpu, &format!("allocating {label}"), || {
        gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes.max(4).next_multiple_of(4),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    })
}

/// A buffer to read `bytes` back into.
pub(crate) fn readback(gpu: &GpuContext, label: &str, bytes: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: bytes.max(4).next_multiple_of(4), usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false })
}

/// A bind group for `pipeline`'s group 0 from (binding, buffer) pairs.
pub(crate) fn bind_group(gpu: &GpuContext, label: &str, pipeline: &wgpu::ComputePipeline, buffers: &[(u32, &wgpu::Buffer)]) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers.iter().map(|&(binding, b)| wgpu::BindGroupEntry { binding, resource: b.as_entire_binding() }).collect();
    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout: &pipeline.get_bind_group_layout(0), entries: &entries })
}

/// A frame's outputs on the device, the same for every stage: the image (RGBA f32 per pixel), a
/// block of counters, and the buffer both come back through with the pass's timestamps.
pub(crate) struct FrameOutput {
    pub image: wgpu::Buffer,
    pub counters: wgpu::Buffer,
    readback: wgpu::Buffer,
    width: u32,
    height: u32,
    counter_bytes: u64,
    pub timer: Option<Timer>,
}

impl FrameOutput {
    pub fn new<C: bytemuck::Pod>(gpu: &GpuContext, width: u32, height: u32, counters: &C) -> Result<FrameOutput> {
        let image_bytes = width as u64 * height as u64 * 16;
        check_size(gpu, "the image", image_bytes)?;
        let counter_bytes = std::mem::size_of::<C>() as u64;
        let timer = scoped(gpu, "creating the timestamp queries", || Timer::new(gpu, 1))?;
        scoped(gpu, "allocating the frame's buffers", || {
            let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
            FrameOutput {
                image: gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some("image"), size: image_bytes, usage, mapped_at_creation: false }),
                counters: gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("counters"), contents: bytemuck::bytes_of(counters), usage }),
                readback: gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size: image_bytes + counter_bytes + Timer::BYTES,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                width,
                height,
                counter_bytes,
                timer,
            }
        })
    }

    fn image_bytes(&self) -> u64 {
        self.width as u64 * self.height as u64 * 16
    }

    /// The copies into the read-back buffer, after the frame's passes.
    pub fn copy_out(&self, encoder: &mut wgpu::CommandEncoder) {
        let image_bytes = self.image_bytes();
        encoder.copy_buffer_to_buffer(&self.image, 0, &self.readback, 0, image_bytes);
        encoder.copy_buffer_to_buffer(&self.counters, 0, &self.readback, image_bytes, self.counter_bytes);
        if let Some(t) = &self.timer {
            t.resolve(encoder, &self.readback, image_bytes + self.counter_bytes);
        }
    }

    /// Wait for the frame and read back the image, the counters and the pass's milliseconds.
    pub fn read<C: bytemuck::Pod>(self, gpu: &GpuContext) -> Result<(crate::image::Image, C, Option<f64>)> {
        let bytes = map_read(gpu, &self.readback)?;
        let read = self.unpack(gpu, &bytes);
        drop(bytes);
        self.readback.unmap();
        Ok(read)
    }

    /// `read` through the event loop (the browser).
    #[cfg(target_arch = "wasm32")]
    pub async fn read_async<C: bytemuck::Pod>(self, gpu: &GpuContext) -> Result<(crate::image::Image, C, Option<f64>)> {
        let bytes = map_read_async(gpu, &self.readback).await?;
        let read = self.unpack(gpu, &bytes);
        drop(bytes);
        self.readback.unmap();
        Ok(read)
    }

    /// The image, the counters and the pass's milliseconds from the read-back buffer's `bytes`.
    fn unpack<C: bytemuck::Pod>(&self, gpu: &GpuContext, bytes: &[u8]) -> (crate::image::Image, C, Option<f64>) {
        let (image_bytes, counter_bytes) = (self.image_bytes() as usize, self.counter_bytes as usize);
        let mut image = crate::image::Image::new(self.width, self.height);
        image.pixels.copy_from_slice(bytemuck::cast_slice(&bytes[..image_bytes]));
        let counts: C = bytemuck::pod_read_unaligned(&bytes[image_bytes..image_bytes + counter_bytes]);
        let ms = self.timer.as_ref().map(|t| t.ms(gpu, &bytes[image_bytes + counter_bytes..]));
        (image, counts, ms)
    }
}

/// The compute pipeline of `source`'s `entry`, compiled on first use and kept in `cache` (a driver may
/// take seconds to compile: lavapipe does).
pub(crate) fn cached_pipeline<'g>(gpu: &'g GpuContext, cache: &'g std::sync::OnceLock<wgpu::ComputePipeline>, file: &str, entry: &str, source: impl FnOnce() -> String) -> Result<&'g wgpu::ComputePipeline> {
    if let Some(p) = cache.get() {
        return Ok(p);
    }
    let module = scoped(gpu, &format!("compiling {file}"), || gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(file), source: wgpu::ShaderSource::Wgsl(source().into()) }))?;
    let pipeline = scoped(gpu, &format!("building the {entry} pipeline"), || {
        gpu.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor { label: Some(entry), layout: None, module: &module, entry_point: Some(entry), compilation_options: Default::default(), cache: None })
    })?;
    Ok(cache.get_or_init(|| pipeline))
}

/// A compute stage's source: the shared layouts, the workgroup numbering of `dispatch_linear`, then
/// the stage itself.
pub(crate) fn stage_source(stage: &str) -> String {
    [include_str!("../../shaders/common/layout.wgsl"), include_str!("../../shaders/common/dispatch.wgsl"), stage].join("\n")
}

/// The pipeline of a small stage's `entry` (scan, sort, binning, isosurfaces: entry names are unique
/// across `shaders/`), compiled from `source` on first use.
pub(crate) fn stage_pipeline(gpu: &GpuContext, file: &str, entry: &'static str, source: impl FnOnce() -> String) -> Result<wgpu::ComputePipeline> {
    if let Some(p) = gpu.stage_pipelines.lock().expect("no panics while compiling").get(entry) {
        return Ok(p.clone());
    }
    let module = scoped(gpu, &format!("compiling {file}"), || gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(file), source: wgpu::ShaderSource::Wgsl(source().into()) }))?;
    let pipeline = scoped(gpu, &format!("building the {entry} pipeline"), || {
        gpu.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor { label: Some(entry), layout: None, module: &module, entry_point: Some(entry), compilation_options: Default::default(), cache: None })
    })?;
    gpu.stage_pipelines.lock().expect("no panics while compiling").insert(entry, pipeline.clone());
    Ok(pipeline)
}

/// Bind-group entries for `buffers` at bindings 0, 1, 2, ... (each stage's leading bindings).
pub(crate) fn numbered_entries<'b>(buffers: &[&'b wgpu::Buffer]) -> Vec<wgpu::BindGroupEntry<'b>> {
    buffers.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect()
}
