//! What a renderer is asked for: the method, where it runs, how it integrates, the view and the
//! picture's background. `RenderOptions::default()` is `tetvr render`'s defaults.

use crate::camera::{Camera, Projection};
use crate::optics::preintegration::TableSize;
use crate::optics::shading::Lighting;
use crate::optics::tolerance::{ErrorBudget, DEFAULT_TOLERANCE};
use crate::project::{Interpolation, VisibilitySort};
use crate::raycast::EmptySpaceMode;
use crate::{Error, Result};
use glam::DVec3;

/// An option whose values have names (as the CLI and Python spell them): `parse` and `name` are
/// inverses, and `NAMES` lists them for messages and `--help`.
macro_rules! named {
    ($(#[$doc:meta])* $ty:ident { $($(#[$vdoc:meta])* $variant:ident = $name:literal),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum $ty { $($(#[$vdoc])* $variant),+ }

        impl $ty {
            /// Every value's name, in order.
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The value named `name`, or an error listing the names.
            pub fn parse(name: &str) -> $crate::Result<Self> {
                match name {
                    $($name => Ok($ty::$variant),)+
                    other => Err($crate::Error::Usage(format!("'{other}': use {}", Self::NAMES.join(", ")))),
                }
            }

            /// The name `parse` reads back as this value.
            pub fn name(self) -> &'static str {
                match self { $($ty::$variant => $name),+ }
            }
        }
    };
}
pub(crate) use named;

named!(
    /// How the volume is drawn.
    Method {
        /// Cell-to-cell ray casting through the face adjacency.
        Raycast = "raycast",
        /// Shirley–Tuchman cell projection in visibility order.
        Project = "project",
    }
);

named!(
    /// Where a renderer or an extraction runs.
    BackendChoice {
        /// rayon on the CPU's cores.
        Cpu = "cpu",
        /// The wgpu compute shaders (an error if no adapter opens).
        Gpu = "gpu",
        /// The GPU where a hardware adapter opens, else the CPU, saying which and why.
        Auto = "auto",
    }
);

named!(
    /// How colour maps are interpolated and blended.
    Compositing {
        /// Decoded from sRGB, blended in linear light (twice the emission is twice the light).
        Linear = "linear",
        /// As given, as VTK and ParaView blend them.
        Display = "display",
    }
);

named!(
    /// What an opacity in the transfer function means.
    OpacityModel {
        /// A slab one opacity unit thick has that opacity (extinction -ln(1 - a) / unit).
        Slab = "slab",
        /// Extinction a / unit, as VTK's unstructured-grid mappers take it.
        Vtk = "vtk",
    }
);

named!(
    /// The scale the field is rendered on.
    Scale {
        Linear = "linear",
        /// log10 of a positive field, interpolated linearly in the log inside each tet.
        Log = "log",
    }
);

/// How the GPU reads the pre-integration table (`--gpu-table`).
pub const GPU_TABLES: [&str; 3] = ["buffer", "texture-f16", "texture-f32"];

/// How each segment's emission and absorption is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integration {
    /// The 3D pre-integration table (s_front, s_back, length): of this size, or with None the
    /// smallest that keeps the tolerance (`optics::tolerance`).
    Table(Option<TableSize>),
    /// Post-classification: this many samples per tet segment.
    Samples(u32),
    /// The f64 ground truth: exact segment integrals, no early ray termination.
    Reference,
}

impl Integration {
    /// The integrator's name as the summary line and the statistics give it.
    pub fn name(self) -> String {
        match self {
            Integration::Reference => "reference (exact f64 segments, no early termination)".to_string(),
            Integration::Samples(n) => format!("post-classification, {n} samples per segment"),
            Integration::Table(Some(p)) => format!("pre-integrated {}x{}x{}", p.scalar, p.scalar, p.length),
            Integration::Table(None) => "pre-integrated, fitted to the tolerance".to_string(),
        }
    }
}

/// The view in VTK's terms, or framed from an azimuth and elevation; and the image size.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraSpec {
    /// Image width and height in pixels (1 to 16384 each).
    pub size: (u32, u32),
    /// Degrees around +z; 0 looks along +y (used when no position, focal point or view up is given).
    pub azimuth: f64,
    /// Degrees above the xy plane.
    pub elevation: f64,
    /// Vertical view angle in degrees (perspective; VTK's ViewAngle).
    pub view_angle: f64,
    /// VTK's Position; with it (or a focal point or view up) the view is VTK's look-at camera.
    pub position: Option<DVec3>,
    /// VTK's FocalPoint [default: the centre of the bounds].
    pub focal_point: Option<DVec3>,
    /// VTK's ViewUp [default: +z, or +y looking along z].
    pub view_up: Option<DVec3>,
    /// VTK's Zoom: above 1 narrows the view.
    pub zoom: f64,
    /// Orthographic instead of perspective.
    pub ortho: bool,
}

impl Default for CameraSpec {
    fn default() -> Self {
        CameraSpec { size: (512, 512), azimuth: 30.0, elevation: 20.0, view_angle: 30.0, position: None, focal_point: None, view_up: None, zoom: 1.0, ortho: false }
    }
}

/// The largest image side.
pub const MAX_SIZE: u32 = 16384;

impl CameraSpec {
    /// The camera for a mesh with these bounds: framed from the azimuth and elevation, or VTK's
    /// look-at where a position, focal point or view up is given; then zoomed.
    pub fn camera(&self, bounds: (DVec3, DVec3)) -> Result<Camera> {
        let (w, h) = self.size;
        if w == 0 || h == 0 || w > MAX_SIZE || h > MAX_SIZE {
            return Err(Error::Usage(format!("image size {w}x{h}: width and height must be 1..{MAX_SIZE}")));
        }
        if !(self.zoom > 0.0 && self.zoom.is_finite()) {
            return Err(Error::Usage(format!("zoom {}: the zoom is a positive factor", self.zoom)));
        }
        if !(self.view_angle > 0.0 && self.view_angle < 180.0) {
            return Err(Error::Usage(format!("view angle {}: give degrees between 0 and 180", self.view_angle)));
        }
        let projection = if self.ortho { Projection::Orthographic { half_height: 1.0 } } else { Projection::Perspective { fov_y_deg: self.view_angle } };
        let framed = Camera::framing(bounds, self.azimuth, self.elevation, projection, w, h);
        let camera = match (self.position, self.focal_point, self.view_up) {
            (None, None, None) => framed,
            (position, focal, up) => Camera::look_at(position.unwrap_or(framed.eye), focal.unwrap_or(framed.target), up.unwrap_or(framed.up), framed.projection, w, h).map_err(Error::Usage)?,
        };
        Ok(camera.zoomed(self.zoom))
    }
}

/// How a renderer renders: `tetvr render`'s options other than the scene's.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    pub method: Method,
    /// Visibility order for projection: MPVO (exact) or by centroid depth (approximate).
    pub sort: VisibilitySort,
    /// Interpolation across projected triangles: perspective (exact) or linear (screen space).
    pub interpolation: Interpolation,
    pub backend: BackendChoice,
    /// How the GPU reads the table: one of `GPU_TABLES`.
    pub gpu_table: String,
    pub integration: Integration,
    /// The largest per-channel error of the linear premultiplied RGBA against the f64 reference the
    /// render is to keep: it sets the early termination and the table's size (`optics::tolerance`).
    pub tolerance: f64,
    /// Stop a ray at this opacity instead of where the tolerance says (the tolerance is then not
    /// guaranteed; the reference never stops early).
    pub early_termination: Option<f64>,
    /// For timing: render this many frames after a warm-up; the statistics keep the fastest.
    pub frames: u32,
    pub camera: CameraSpec,
    /// Behind the volume in 8-bit output, linear RGB.
    pub background: [f32; 3],
    /// A colour legend in PNG output.
    pub legend: bool,
    /// The legend's text size in pixels [default: `text::size_for` the image height].
    pub font_size: Option<f32>,
    /// Gradient shading of the volume (`--shade`, `optics::shading`), or unlit.
    pub shade: Option<Lighting>,
    /// Whether ray casting and projection skip the tets the transfer function hides
    /// (`raycast::empty_space`).
    pub empty_space: EmptySpaceMode,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            method: Method::Raycast,
            sort: VisibilitySort::Mpvo,
            interpolation: Interpolation::Perspective,
            backend: BackendChoice::Cpu,
            gpu_table: "buffer".into(),
            integration: Integration::Table(None),
            tolerance: DEFAULT_TOLERANCE,
            early_termination: None,
            frames: 1,
            camera: CameraSpec::default(),
            background: [1.0; 3],
            legend: true,
            font_size: None,
            shade: None,
            empty_space: EmptySpaceMode::Auto,
        }
    }
}

impl RenderOptions {
    /// The opacity rays stop at: the one given, or the tolerance's (1 for the reference, which
    /// never stops early).
    pub fn early_termination(&self) -> Result<f64> {
        Ok(match (self.integration, self.early_termination) {
            (Integration::Reference, _) => 1.0,
            (_, Some(e)) => e,
            (_, None) => ErrorBudget::of(self.tolerance)?.early_termination,
        })
    }

    /// What in these options runs on the CPU only, if anything: a GPU backend is then refused, `auto`
    /// falls back.
    pub fn cpu_only(&self) -> Option<&'static str> {
        match self.integration {
            Integration::Reference => Some("the f64 reference (--reference)"),
            Integration::Samples(_) => Some("post-classification sampling (--samples)"),
            Integration::Table(_) => None,
        }
    }

    /// Refuse values no render can use, by name.
    pub fn check(&self) -> Result<()> {
        if let Some(e) = self.early_termination.filter(|e| !(0.0..=1.0).contains(e)) {
            return Err(Error::Usage(format!("early termination {e}: give an opacity in 0..1")));
        }
        ErrorBudget::of(self.tolerance)?;
        if let Some(size) = self.font_size {
            crate::text::check_size(size)?;
        }
        if let Some(lighting) = &self.shade {
            lighting.check()?;
        }
        if !(1..=1000).contains(&self.frames) {
            return Err(Error::Usage(format!("frames {}: give 1 to 1000", self.frames)));
        }
        if !GPU_TABLES.contains(&self.gpu_table.as_str()) {
            return Err(Error::Usage(format!("--gpu-table {}: use one of {}", self.gpu_table, GPU_TABLES.join(", "))));
        }
        match self.integration {
            Integration::Samples(0) => Err(Error::Usage("samples: give at least 1 per segment".into())),
            Integration::Table(Some(t)) if t.scalar < 2 || t.length < 2 => Err(Error::Usage("table size: each axis at least 2, e.g. 128x128x64".into())),
            _ if self.background.iter().any(|c| !(0.0..=1.0).contains(c)) => Err(Error::Usage("background: each of R, G, B in 0..1".into())),
            _ => Ok(()),
        }
    }
}
