//! What `render`, `compare` and `bench` share: the mesh, the field, the transfer function and the camera.

use super::{load_input, print_warnings, Input};
use std::path::PathBuf;
use tetvr::camera::{Camera, Projection};
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::{PreintegrationTable, TransferFunction};
use tetvr::FieldSelection;

#[derive(clap::Args)]
pub struct SceneArgs {
    /// Mesh file. Without one, the built-in default scene (wavelet field on a 5-tets-per-cube grid).
    pub file: Option<PathBuf>,
    /// Field to render (default: the first field in the file).
    #[arg(long)]
    pub field: Option<String>,
    /// Transfer function: a preset (viridis, cool-warm, grayscale) or a ParaView colormap .json.
    #[arg(long, default_value = "viridis")]
    pub tf: String,
    /// Opacity at the top of the field range for presets (and JSON maps without opacity points).
    #[arg(long, default_value_t = 0.6)]
    pub max_opacity: f64,
    /// The length a transfer-function opacity refers to, in world units [default: bounding-box diagonal / 20].
    #[arg(long)]
    pub opacity_unit: Option<f64>,
    /// Image size WIDTHxHEIGHT.
    #[arg(long, default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Degrees around +z; 0 looks along +y.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub azimuth: f64,
    /// Degrees above the xy plane.
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    pub elevation: f64,
    /// Vertical field of view in degrees (perspective).
    #[arg(long, default_value_t = 30.0)]
    pub fov: f64,
    /// Orthographic instead of perspective projection.
    #[arg(long)]
    pub ortho: bool,
}

/// A loaded scene: the mesh, which field, its range, the transfer function and the camera.
pub struct Scene {
    pub input: Input,
    pub field: String,
    pub range: (f64, f64),
    pub tf: TransferFunction,
    pub camera: Camera,
}

impl SceneArgs {
    pub fn load(&self) -> anyhow::Result<Scene> {
        let selection = match &self.field {
            Some(f) => FieldSelection::Names(vec![f.clone()]),
            None => FieldSelection::All,
        };
        let input = load_input(self.file.as_deref(), &selection)?;
        let mesh = &input.mesh;
        print_warnings(mesh);
        let field = match &self.field {
            Some(f) => f.clone(),
            None => mesh.fields().first().map(|f| f.name.clone()).ok_or_else(|| anyhow::anyhow!("{}: the mesh has no fields to render", input.label))?,
        };
        let (lo, hi) = mesh.field(&field)?.range();
        let range = (lo as f64, hi as f64);
        let bounds = mesh.bounds();
        let unit = self.opacity_unit.unwrap_or((bounds.1 - bounds.0).length() / 20.0);
        let tf = transfer_function(&self.tf, range, self.max_opacity, unit)?;
        let projection = if self.ortho { Projection::Orthographic { half_height: 1.0 } } else { Projection::Perspective { fov_y_deg: self.fov } };
        let camera = Camera::framing(bounds, self.azimuth, self.elevation, projection, self.size.0, self.size.1);
        Ok(Scene { input, field, range, tf, camera })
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
