//! GPU backend (feature `gpu`): wgpu device set-up. Every compute stage in `shaders/` gets a host file
//! here and a CPU twin of the same name; the data layouts both read live in one module.

mod context;

pub use context::{adapters, GpuContext};
