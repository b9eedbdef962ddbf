//! What `render`, `compare` and `bench` share: the flags of the mesh, the field, the transfer function
//! and the camera, turned into the library's `SceneOptions` and `CameraSpec`.

use super::print_warnings;
use std::path::PathBuf;
use tetvr::camera::Camera;
use tetvr::mesh::order::Ordering;
use tetvr::optics::context::ContextKind;
use tetvr::optics::preintegration::TableSize;
use tetvr::render::{CameraSpec, Compositing, Input, OpacityModel, Scale, Scene, SceneOptions};

#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct SceneArgs {
    /// Mesh file. Without one, the built-in default scene (wavelet field on a 5-tets-per-cube grid).
    pub file: Option<PathBuf>,
    #[command(flatten)]
    pub steps: super::StepArgs,
    /// Field to render (default: the first field in the file); quality:volume, quality:radius_ratio,
    /// quality:min_dihedral, quality:max_dihedral or quality:edge_ratio computes a mesh-quality metric
    /// as a cell field.
    #[arg(long)]
    pub field: Option<String>,
    /// Transfer function: a preset (viridis, cool-warm, grayscale) or a ParaView colormap .json.
    #[arg(long, default_value = "viridis")]
    pub tf: String,
    /// Opacity at the top of the field range for presets (and JSON maps without opacity points).
    #[arg(long, default_value_t = 0.6)]
    pub max_opacity: f64,
    /// The length a transfer-function opacity refers to, in world units [default: the length for which a
    /// ray through the mesh's mean chord (4 x volume / boundary area) reaches opacity 0.5, with the
    /// field's volume-weighted mean extinction; diagonal / 20 where the field is transparent everywhere].
    #[arg(long)]
    pub opacity_unit: Option<f64>,
    #[command(flatten)]
    pub view: CameraArgs,
    /// The field range the transfer function spans, MIN:MAX in the field's units, either end a value or
    /// a percentile of the field's values (p2:p98 leaves out the extreme 2% at each end; `tetvr info`
    /// prints percentiles) [default: the field's min:max].
    #[arg(long, value_name = "MIN:MAX", value_parser = parse_range, allow_hyphen_values = true)]
    pub range: Option<(RangeEnd, RangeEnd)>,
    /// linear: decode colour maps from sRGB and blend in linear light (physically right: twice the
    /// emission is twice the light); display: interpolate and blend the colour map's values as given,
    /// as VTK and ParaView do, so a ParaView colour map gives ParaView's look.
    #[arg(long, default_value = "linear", value_parser = ["linear", "display"])]
    pub compositing: String,
    /// slab: an opacity a means a slab --opacity-unit thick has opacity a (extinction -ln(1 - a) / unit);
    /// vtk: extinction a / unit, as VTK's unstructured-grid mappers and ParaView take it, to reproduce
    /// their pictures (the same opacity then looks fainter: 0.5 per unit gives 0.39 through one unit).
    #[arg(long, default_value = "slab", value_parser = ["slab", "vtk"])]
    pub opacity_model: String,
    /// Render a cell field as a point field, interpolated inside the tets (so it can have isosurfaces):
    /// each point takes the volume-weighted mean of the cells around it (ParaView's Cell Data to Point
    /// Data, which weights the cells equally).
    #[arg(long)]
    pub cell_to_point: bool,
    /// linear, or log: render log10 of a positive field (stress, energy, density), interpolated
    /// linearly in the log inside each tet; --range stays in the field's own units.
    #[arg(long, default_value = "linear", value_parser = ["linear", "log"])]
    pub scale: String,
    /// How the renderer numbers the mesh's tets and points: morton renumbers them once along a Morton
    /// curve of their centroids, so that a ray's next tet and its vertices lie near in memory; file
    /// keeps the file's order; auto renumbers where the file's order is scattered in space
    /// (consecutive tets or points over 4 edge lengths apart, in the median). Every index a user
    /// sees is the file's either way.
    #[arg(long, default_value = "auto", value_parser = ["auto", "morton", "file"])]
    pub mesh_order: String,
}

/// The camera and image size: shared by `render`, `compare`, `bench`, `view` and `quality --show`.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct CameraArgs {
    /// Image size WIDTHxHEIGHT.
    #[arg(long, default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Degrees around +z; 0 looks along +y.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub azimuth: f64,
    /// Degrees above the xy plane.
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    pub elevation: f64,
    /// Vertical field of view in degrees (perspective; VTK's ViewAngle).
    #[arg(long, visible_alias = "view-angle", default_value_t = 30.0)]
    pub fov: f64,
    /// Camera position X,Y,Z in world units (VTK's Position); with it the view is VTK's look-at camera
    /// instead of --azimuth/--elevation framing.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub position: Option<glam::DVec3>,
    /// The point the camera looks at (VTK's FocalPoint) [default: the centre of the bounds].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub focal_point: Option<glam::DVec3>,
    /// The camera's up direction (VTK's ViewUp) [default: +z, or +y looking along z].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub view_up: Option<glam::DVec3>,
    /// VTK's Zoom: above 1 narrows the view (the view angle's tangent, or the parallel scale, divided).
    #[arg(long, default_value_t = 1.0, value_parser = parse_zoom)]
    pub zoom: f64,
    /// Orthographic instead of perspective projection.
    #[arg(long)]
    pub ortho: bool,
}

impl CameraArgs {
    /// The library's camera description of these flags.
    pub fn spec(&self) -> CameraSpec {
        CameraSpec {
            size: self.size,
            azimuth: self.azimuth,
            elevation: self.elevation,
            view_angle: self.fov,
            position: self.position,
            focal_point: self.focal_point,
            view_up: self.view_up,
            zoom: self.zoom,
            ortho: self.ortho,
        }
    }

    /// The camera these flags describe for a mesh with these bounds (`CameraSpec::camera`).
    pub fn camera(&self, bounds: (glam::DVec3, glam::DVec3)) -> anyhow::Result<Camera> {
        Ok(self.spec().camera(bounds)?)
    }
}

pub use tetvr::render::RangeEnd;

pub fn parse_range(s: &str) -> Result<(RangeEnd, RangeEnd), String> {
    RangeEnd::parse_range(s).map_err(|e| e.to_string())
}

impl SceneArgs {
    /// The library's scene options of these flags: the volume alone (`render` adds its isosurfaces
    /// and context).
    pub fn options(&self) -> SceneOptions {
        SceneOptions {
            field: self.field.clone(),
            tf: self.tf.clone(),
            max_opacity: self.max_opacity,
            opacity_unit: self.opacity_unit,
            range: self.range,
            compositing: if self.compositing == "display" { Compositing::Display } else { Compositing::Linear },
            opacity_model: if self.opacity_model == "vtk" { OpacityModel::Vtk } else { OpacityModel::Slab },
            cell_to_point: self.cell_to_point,
            scale: if self.scale == "log" { Scale::Log } else { Scale::Linear },
            isosurfaces: Some(Vec::new()),
            flat_shading: false,
            context: Some(ContextKind::None),
            mesh_order: match self.mesh_order.as_str() {
                "file" => Ordering::File,
                "morton" => Ordering::Morton,
                _ => Ordering::Auto,
            },
        }
    }

    /// Read the file (only the fields `options` need), or make the default scene.
    pub fn input(&self, options: &SceneOptions) -> anyhow::Result<Input> {
        let input = Input::load_or_default(self.file.as_deref(), &options.fields_to_read(), self.steps.read_options())?;
        print_warnings(&input.mesh);
        Ok(input)
    }

    /// Read the file and build the scene of these flags (the volume alone).
    pub fn load(&self) -> anyhow::Result<Scene> {
        let options = self.options();
        Ok(Scene::new(self.input(&options)?, &options)?)
    }

    /// The camera the flags describe for a mesh with these bounds (`CameraArgs::camera`).
    pub fn camera(&self, bounds: (glam::DVec3, glam::DVec3)) -> anyhow::Result<Camera> {
        self.view.camera(bounds)
    }
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once('x').ok_or("expected WIDTHxHEIGHT, e.g. 512x512")?;
    let (w, h): (u32, u32) = (w.parse().map_err(|_| "bad width")?, h.parse().map_err(|_| "bad height")?);
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err("width and height must be 1..16384".into());
    }
    Ok((w, h))
}

fn parse_vec3(s: &str) -> Result<glam::DVec3, String> {
    let v: Vec<f64> = s.split(',').map(|x| x.trim().parse::<f64>().map_err(|_| format!("bad number '{x}'"))).collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if [x, y, z].iter().all(|c| c.is_finite()) => Ok(glam::DVec3::new(x, y, z)),
        _ => Err("expected X,Y,Z, e.g. 0,-5,2".into()),
    }
}

fn parse_zoom(s: &str) -> Result<f64, String> {
    s.parse::<f64>().ok().filter(|z| *z > 0.0 && z.is_finite()).ok_or_else(|| format!("'{s}': the zoom is a positive factor"))
}

/// A tolerance as a number (0.001, 1e-4) or a fraction 1/N (1/255).
pub fn parse_tolerance(s: &str) -> Result<f64, String> {
    let value = match s.split_once('/') {
        Some((a, b)) => a.trim().parse::<f64>().ok().zip(b.trim().parse::<f64>().ok()).map(|(a, b)| a / b),
        None => s.trim().parse::<f64>().ok(),
    };
    let value = value.ok_or_else(|| format!("'{s}': give a number (0.001, 1e-4) or a fraction (1/255)"))?;
    tetvr::optics::tolerance::ErrorBudget::of(value).map(|b| b.tolerance).map_err(|e| e.to_string())
}

pub fn parse_table(s: &str) -> Result<TableSize, String> {
    let n: Vec<usize> = s.split('x').map(|v| v.parse().map_err(|_| format!("bad number '{v}'"))).collect::<Result<_, _>>()?;
    match n[..] {
        [a, b, l] if a == b && a >= 2 && l >= 2 => Ok(TableSize { scalar: a, length: l }),
        [a, b, _] if a != b => Err("the two scalar axes must have the same size".into()),
        _ => Err("expected SxSxL with each at least 2, e.g. 128x128x64".into()),
    }
}

pub fn parse_rgb(s: &str) -> Result<[f32; 3], String> {
    let v: Vec<f32> = s.split(',').map(|x| x.trim().parse::<f32>().map_err(|_| format!("bad number '{x}'"))).collect::<Result<_, _>>()?;
    match v[..] {
        [r, g, b] if [r, g, b].iter().all(|c| (0.0..=1.0).contains(c)) => {
            Ok([r, g, b].map(|c| tetvr::optics::transfer_function::srgb_to_linear(c as f64) as f32))
        }
        _ => Err("expected R,G,B with each in 0..1".into()),
    }
}
