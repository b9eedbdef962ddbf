//! What `render`, `compare` and `bench` share: the mesh, the field, the transfer function and the camera.

use super::{load_input, print_warnings, Input};
use std::path::PathBuf;
use tetvr::camera::{Camera, Projection};
use tetvr::optics::preintegration::TableSize;
use tetvr::mesh::quality::{MeshQuality, METRICS};
use tetvr::optics::opacity_unit::chord_unit;
use tetvr::optics::{PreintegrationTable, TransferFunction};
use tetvr::FieldSelection;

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
    /// The camera these flags describe for a mesh with these bounds: framed from --azimuth and
    /// --elevation, or VTK's look-at where --position, --focal-point or --view-up is given; zoomed.
    pub fn camera(&self, bounds: (glam::DVec3, glam::DVec3)) -> anyhow::Result<Camera> {
        let projection = if self.ortho { Projection::Orthographic { half_height: 1.0 } } else { Projection::Perspective { fov_y_deg: self.fov } };
        let framed = Camera::framing(bounds, self.azimuth, self.elevation, projection, self.size.0, self.size.1);
        let camera = match (self.position, self.focal_point, self.view_up) {
            (None, None, None) => framed,
            (position, focal, up) => {
                let up = up.unwrap_or(framed.up);
                Camera::look_at(position.unwrap_or(framed.eye), focal.unwrap_or(framed.target), up, framed.projection, self.size.0, self.size.1).map_err(|e| anyhow::anyhow!(e))?
            }
        };
        Ok(camera.zoomed(self.zoom))
    }
}

/// One end of `--range`: a value or a percentile of the field's values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RangeEnd {
    Value(f64),
    Percentile(f64),
}

pub fn parse_range(s: &str) -> Result<(RangeEnd, RangeEnd), String> {
    let (a, b) = s.split_once(':').ok_or("expected MIN:MAX, e.g. 0:350 or p2:p98")?;
    let end = |t: &str| -> Result<RangeEnd, String> {
        let t = t.trim();
        match t.strip_prefix('p') {
            Some(p) => p.parse::<f64>().ok().filter(|p| (0.0..=100.0).contains(p)).map(RangeEnd::Percentile).ok_or_else(|| format!("'{t}': a percentile is p0 to p100")),
            None => t.parse::<f64>().ok().filter(|v| v.is_finite()).map(RangeEnd::Value).ok_or_else(|| format!("'{t}' is not a number or a percentile (p2)")),
        }
    };
    Ok((end(a)?, end(b)?))
}

/// `--range` against `field` (already on the render's scale; `log`: values are given in the field's
/// units and taken to log10).
fn resolve_range(range: Option<(RangeEnd, RangeEnd)>, field: &tetvr::Field, log: bool) -> anyhow::Result<(f64, f64)> {
    let (lo, hi) = field.range();
    let Some((a, b)) = range else { return Ok((lo as f64, hi as f64)) };
    let at = |e: RangeEnd| -> anyhow::Result<f64> {
        match e {
            RangeEnd::Percentile(p) => Ok(field.percentile(p).unwrap_or(0.0) as f64),
            RangeEnd::Value(v) if log && v <= 0.0 => anyhow::bail!("--range {v}: a log scale needs positive range ends"),
            RangeEnd::Value(v) if log => Ok(v.log10()),
            RangeEnd::Value(v) => Ok(v),
        }
    };
    let (lo, hi) = (at(a)?, at(b)?);
    if lo > hi {
        anyhow::bail!("--range: the minimum ({lo}) is above the maximum ({hi}){}", if log { " (log10)" } else { "" });
    }
    Ok((lo, hi))
}

/// A loaded scene: the mesh, which field, its range, the transfer function and the camera.
#[derive(Clone)]
pub struct Scene {
    pub input: Input,
    pub field: String,
    /// The transfer function's span, on the render's scale (log10 of the field when `log`).
    pub range: (f64, f64),
    /// The field is rendered as its log10 (`--scale log`).
    pub log: bool,
    /// The length a transfer-function opacity refers to (world units).
    pub opacity_unit: f64,
    pub tf: TransferFunction,
    pub camera: Camera,
    /// The face adjacency, where the default opacity unit needed it: renderers take it instead of
    /// building their own.
    pub adjacency: Option<tetvr::FaceAdjacency>,
}

impl SceneArgs {
    /// Read the file (only the field asked for) and build the scene.
    pub fn load(&self) -> anyhow::Result<Scene> {
        // quality:<metric> is computed from the geometry, not read.
        let selection = match (&self.field, self.quality_metric()) {
            (Some(_), Some(_)) => FieldSelection::None,
            (Some(f), None) => FieldSelection::Names(vec![f.clone()]),
            (None, _) => FieldSelection::All,
        };
        let input = load_input(self.file.as_deref(), &selection, self.steps)?;
        print_warnings(&input.mesh);
        self.scene_of(input, None)
    }

    fn quality_metric(&self) -> Option<&str> {
        self.field.as_deref().and_then(|f| f.strip_prefix("quality:"))
    }

    /// The scene of a loaded `input`: the field (computed for quality:*, log10 for --scale log), its
    /// range, the opacity unit, the transfer function and the camera. `adjacency`: the mesh's face
    /// adjacency where the caller has it (the default opacity unit needs it; else it is built).
    pub fn scene_of(&self, mut input: Input, adjacency: Option<tetvr::FaceAdjacency>) -> anyhow::Result<Scene> {
        if let Some(name) = self.quality_metric() {
            let field = MeshQuality::compute(&input.mesh).field(name).ok_or_else(|| {
                let names: Vec<String> = METRICS.iter().map(|m| format!("quality:{}", m.0)).collect();
                anyhow::anyhow!("--field quality:{name}: no such metric; the quality fields are {}", names.join(", "))
            })?;
            input.mesh.add_field(field)?;
        }
        let field = match &self.field {
            Some(f) => f.clone(),
            None => input.mesh.fields().first().map(|f| f.name.clone()).ok_or_else(|| anyhow::anyhow!("{}: the mesh has no fields to render", input.label))?,
        };
        if self.cell_to_point {
            let on_points = input.mesh.cell_to_point(input.mesh.field(&field)?);
            input.mesh.add_field(on_points)?;
        }
        let log = self.scale == "log";
        if log {
            let logged = input.mesh.field(&field)?.log10()?;
            input.mesh.add_field(logged)?;
        }
        let mesh = &input.mesh;
        let range = resolve_range(self.range, mesh.field(&field)?, log)?;
        let (opacity_unit, adjacency) = match self.opacity_unit {
            Some(unit) => (unit, adjacency),
            None => {
                let adjacency = match adjacency {
                    Some(a) => a,
                    None => tetvr::FaceAdjacency::build(mesh)?,
                };
                let bounds = mesh.bounds();
                let per_unit_one = self.opacity_model(transfer_function(&self.tf, range, self.max_opacity, 1.0)?, 1.0);
                let unit = chord_unit(mesh, &adjacency, mesh.field(&field)?, &per_unit_one).unwrap_or((bounds.1 - bounds.0).length() / 20.0);
                (unit, Some(adjacency))
            }
        };
        let tf = self.opacity_model(transfer_function(&self.tf, range, self.max_opacity, opacity_unit)?, opacity_unit);
        let tf = if self.display_space() { tf.in_display_space() } else { tf };
        let camera = self.camera(mesh.bounds())?;
        Ok(Scene { input, field, range, log, opacity_unit, tf, camera, adjacency })
    }

    /// The camera the flags describe for a mesh with these bounds (`CameraArgs::camera`).
    pub fn camera(&self, bounds: (glam::DVec3, glam::DVec3)) -> anyhow::Result<Camera> {
        self.view.camera(bounds)
    }
}

impl SceneArgs {
    /// `--compositing display`: colours interpolated, blended and written as given.
    pub fn display_space(&self) -> bool {
        self.compositing == "display"
    }

    /// `tf` (built with opacity unit `unit`) under `--opacity-model`.
    fn opacity_model(&self, tf: TransferFunction, unit: f64) -> TransferFunction {
        if self.opacity_model == "vtk" {
            tf.in_vtk_opacity_model(unit)
        } else {
            tf
        }
    }
}

impl Scene {
    pub fn table(&self, size: TableSize) -> tetvr::Result<PreintegrationTable> {
        PreintegrationTable::build(&self.tf, self.range, self.input.mesh.longest_edge(), size)
    }
}

/// `--tf`: a ParaView colormap file when it ends in .json, else a preset name.
pub fn transfer_function(spec: &str, range: (f64, f64), max_opacity: f64, unit: f64) -> tetvr::Result<TransferFunction> {
    if spec.ends_with(".json") {
        TransferFunction::from_paraview_json(std::path::Path::new(spec), range, max_opacity, unit)
    } else {
        TransferFunction::preset(spec, range, max_opacity, unit)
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
