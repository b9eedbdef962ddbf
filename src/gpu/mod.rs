//! GPU backend (feature `gpu`): wgpu device set-up and the host side of each shader. Every compute stage in `shaders/` gets a host file
//! here and a CPU twin of the same name; the data layouts both read live in one module.

mod common;
mod context;
pub mod iso;
pub mod project;
pub mod raycast;
mod scan;
mod sort;
pub mod table;

#[cfg(not(target_arch = "wasm32"))]
pub use context::adapters;
pub use context::{describe as describe_adapter, GpuContext};
pub use iso::{GpuIsoExtractor, GpuIsoStats};
pub use project::{GpuProjectStats, GpuProjector};
pub use raycast::{GpuRaycaster, GpuRenderStats, RUN_SLOTS};
pub use table::{GpuTable, TableKind};
