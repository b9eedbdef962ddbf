//! Optics shared by every method: transfer function, the emission-absorption segment integral, and the
//! pre-integration table.

pub mod context;
pub mod integrator;
pub mod iso_layer;
pub mod iso_normals;
pub mod opacity_unit;
pub mod preintegration;
pub mod scalar_axis;
pub mod segment;
pub mod shading;
pub mod tolerance;
pub mod transfer_function;

pub use integrator::Integrator;
pub use iso_layer::{IsoLayer, MAX_ISO_LAYERS};
pub use preintegration::PreintegrationTable;
pub use transfer_function::TransferFunction;
