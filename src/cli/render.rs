use super::scene::{parse_rgb, parse_table, SceneArgs};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;
use tetvr::optics::context::ContextKind;
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::shading::Lighting;
use tetvr::project::{Interpolation, VisibilitySort};
use tetvr::raycast::IsoLayer;
use tetvr::raycast::EmptySpaceMode;
use tetvr::render::{Backend, BackendChoice, Frame, Integration, Method, RenderOptions, Renderer, Scene, SceneOptions};

/// `--font-size`: pixels, as `text::check_size` allows.
pub fn parse_font_size(s: &str) -> Result<f32, String> {
    let size: f32 = s.parse().map_err(|_| format!("'{s}': give a size in pixels, as 14"))?;
    tetvr::text::check_size(size).map_err(|e| e.to_string())?;
    Ok(size)
}

/// `--backend`'s help, shared by the commands that have it.
pub const BACKEND_HELP: &str = "Where ray casting or projection runs: cpu (rayon), gpu (the wgpu compute shaders; an error if no \
                                adapter opens), or auto (the GPU when a hardware adapter opens, else the CPU, saying which and \
                                why). The GPU integrates with the pre-integration table; --reference and --samples run on the CPU";

pub const GPU_TABLE_HELP: &str = "How the GPU reads the pre-integration table: buffer (the CPU's f32 entries and arithmetic: \
                                  the CPU's picture), texture-f16 or texture-f32 (a 3D texture and the sampler's trilinear \
                                  filter; f32 needs FLOAT32_FILTERABLE). `tetvr bench --backend gpu` measures each";

#[derive(clap::Args, Clone, Debug, PartialEq)]
#[command(after_help = "Optical model: emission-absorption; a transfer-function opacity a means a slab --opacity-unit thick \
                        has opacity a. Colours are linear RGB (preset colours are decoded from sRGB); PNG output is \
                        sRGB over --background, EXR output is linear premultiplied RGBA.\n\n\
                        Examples:\n  tetvr render                                   the built-in default scene, with two isosurfaces -> tetvr.png\n  \
                        tetvr render mesh.vtu --field p --tf cool-warm --size 1024x768 -o p.png --stats p.json\n  \
                        tetvr render mesh.vtu --field p --reference -o ref.exr      f64 ground truth\n  \
                        tetvr render mesh.vtu --field p --samples 4 -o s4.exr        post-classification baseline\n  \
                        tetvr diff s4.exr ref.exr --heatmap err.png")]
pub struct Args {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// raycast: cell-to-cell ray casting; project: Shirley-Tuchman cell projection.
    #[arg(long, default_value = "raycast", value_parser = ["raycast", "project"])]
    pub method: String,
    /// Visibility order for --method project: mpvo (exact, with gap constraints for non-convex meshes
    /// and cycle detection) or centroid (by cell-centre depth, approximate, needs no adjacency).
    #[arg(long, default_value = "mpvo", value_parser = ["mpvo", "centroid"])]
    pub sort: String,
    /// Interpolation across projected triangles for --method project: perspective (exact) or linear
    /// (the classic screen-space approximation, for comparison).
    #[arg(long, default_value = "perspective", value_parser = ["perspective", "linear"])]
    pub interpolation: String,
    #[arg(long, default_value = "cpu", value_parser = super::choices(BackendChoice::NAMES), help = BACKEND_HELP)]
    pub backend: String,
    #[arg(long, default_value = "buffer", value_parser = tetvr::render::options::GPU_TABLES, help = GPU_TABLE_HELP)]
    pub gpu_table: String,
    /// Skip the tets the transfer function makes wholly transparent (and no --iso crosses): rays jump
    /// from where they leave the visible part to where they enter it next, projection leaves them
    /// out; the same picture with fewer tet steps or fragments. auto: where at least a tenth of the
    /// tets are hidden and, for ray casting, 16 or more per face between a visible and a hidden
    /// tet (a jump costs a search: a thin hidden layer is cheaper walked); on: wherever any is; off: every tet. Never
    /// with --context or a distributed render
    #[arg(long, default_value = "auto", value_parser = super::choices(EmptySpaceMode::NAMES))]
    pub empty_space: String,
    /// For timing: render this many frames after one warm-up frame; the stats report the fastest
    /// (`ms`, `gpu_ms`) and the median (`median_ms`).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub frames: u32,
    /// The largest error per channel of the linear premultiplied RGBA against the f64 reference, as a
    /// number or 1/N: it sets where rays stop and how fine the pre-integration table is (the stats'
    /// `accuracy` says what was kept). The default is one 8-bit display level.
    #[arg(long, value_name = "E", default_value = "1/255", value_parser = super::scene::parse_tolerance)]
    pub tolerance: f64,
    /// A fixed pre-integration table size SCALARxSCALARxLENGTH instead of the one the tolerance needs
    /// (which is then not guaranteed): scalar nodes fitted to the transfer function (one on each
    /// control point, more if it has more), lengths spaced uniformly up to the longest edge.
    #[arg(long, value_parser = parse_table, conflicts_with_all = ["samples", "reference"])]
    pub preint: Option<TableSize>,
    /// Post-classification sampling with N samples per tet segment instead of pre-integration.
    #[arg(long, value_name = "N", conflicts_with = "reference", value_parser = clap::value_parser!(u32).range(1..))]
    pub samples: Option<u32>,
    /// The f64 ground truth: exact segment integrals, no early ray termination.
    #[arg(long)]
    pub reference: bool,
    /// Stop a ray at this opacity instead of where the tolerance says (1 - 3/4 of it); costs at most
    /// 1 - value of each pixel's colour, and the tolerance is then not guaranteed.
    #[arg(long, value_name = "OPACITY")]
    pub early_termination: Option<f64>,
    /// Background behind the volume in PNG output, as R,G,B in 0..1 (sRGB).
    #[arg(long, default_value = "1,1,1", value_parser = parse_rgb)]
    pub background: [f32; 3],
    /// Draw an isosurface inside the volume: VALUE[:COLOUR[:OPACITY]], colour as #rrggbb or a name
    /// (white, gray, red, green, blue, orange, yellow), opacity 0..1 (default 1). Repeatable.
    #[arg(long = "iso", value_name = "V[:COLOUR[:OPACITY]]", value_parser = parse_iso, allow_hyphen_values = true)]
    pub isos: Vec<IsoLayer>,
    /// Shade isosurfaces with one normal per tet, the gradient of its linear field, so each tet's
    /// facet shows. By default they are smooth: each vertex has the volume-weighted mean of its tets'
    /// gradients, interpolated inside each tet at the crossing (as ParaView's point normals).
    #[arg(long)]
    pub flat_shading: bool,
    /// The mesh's boundary drawn as context, in depth order with the volume, so the part's shape shows
    /// where the field is transparent: surface, a faint grey shaded surface where rays enter and leave
    /// the mesh; outline, its feature edges (where boundary faces turn by more than 30 degrees, as
    /// ParaView's Feature Edges) as dark lines; none, the volume alone. Every method and backend.
    /// [default: outline for the built-in scene, none for a file]
    #[arg(long, value_parser = parse_context)]
    pub context: Option<ContextKind>,
    /// Shade the volume by its field's gradient (Blinn-Phong, two-sided): the gradient is constant in
    /// each tet, so each segment's emission is scaled by one factor, exactly. Flat regions are left
    /// unlit: shading fades in with the gradient, full where the field would cross the colour range
    /// over the mesh's diagonal. A cell field needs --cell-to-point. Every method and backend.
    #[arg(long)]
    pub shade: bool,
    /// Ambient coefficient of --shade (ParaView's Ambient; VTK's volume default).
    #[arg(long, value_name = "K", default_value_t = 0.1, requires = "shade")]
    pub ambient: f64,
    /// Diffuse coefficient of --shade.
    #[arg(long, value_name = "K", default_value_t = 0.7, requires = "shade")]
    pub diffuse: f64,
    /// Specular coefficient of --shade (a white highlight).
    #[arg(long, value_name = "K", default_value_t = 0.2, requires = "shade")]
    pub specular: f64,
    /// Specular exponent of --shade (ParaView's Specular Power).
    #[arg(long, value_name = "P", default_value_t = 10.0, requires = "shade")]
    pub shininess: f64,
    /// The light's direction for --shade relative to the camera, in degrees: AZ to the right of the
    /// view direction, EL above it. [default: 0,0, a headlight]
    #[arg(long, value_name = "AZ,EL", value_parser = parse_light, allow_hyphen_values = true, requires = "shade")]
    pub light: Option<(f64, f64)>,
    /// Volumetric shadows for --shade: the light's transmittance through the volume at every vertex
    /// (one shadow ray each, the same walk; `light_ms` in the stats, once per light direction), taken
    /// as linear in each tet and integrated with each segment exactly. Light that is not direct
    /// (--ambient) is not shadowed. --reference traces a shadow ray from every quadrature node instead.
    #[arg(long, requires = "shade")]
    pub shadows: bool,
    /// The light's angular diameter in degrees for soft --shadows: 16 shadow rays per vertex over the
    /// light's cone, averaged. 0: a point-like light.
    #[arg(long, value_name = "DEG", default_value_t = 0.0, requires = "shadows")]
    pub light_size: f64,
    /// Ambient occlusion for --shade within R mesh units: at every vertex, the mean transmittance of
    /// the volume within R over 16 directions of the hemisphere around the field's gradient (turned
    /// to where the volume thins), built once (`occlusion` in the stats), linear in each tet. It
    /// darkens the --ambient light only: raise --ambient (0.3..0.5) to see crevices and cavities.
    #[arg(long, value_name = "R", requires = "shade")]
    pub ambient_occlusion: Option<f64>,
    /// No colour legend in PNG output (EXR output, for measuring, never has one).
    #[arg(long)]
    pub no_legend: bool,
    /// The legend's text size in pixels [default: a fortieth of the image height, 11 to 32].
    #[arg(long, value_name = "PX", value_parser = parse_font_size)]
    pub font_size: Option<f32>,
    /// Output image: .png (8-bit sRGB, with a colour legend) or .exr (linear float).
    #[arg(short, long, default_value = "tetvr.png")]
    pub output: PathBuf,
    /// Write render statistics as JSON here.
    #[arg(long, value_name = "OUT.json")]
    pub stats: Option<PathBuf>,
}

pub fn parse_context(s: &str) -> Result<ContextKind, String> {
    tetvr::render::scene::parse_context(s).map_err(|e| e.to_string())
}

/// AZ,EL in degrees.
pub fn parse_light(s: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [az, el] => match (az.parse::<f64>(), el.parse::<f64>()) {
            (Ok(az), Ok(el)) if az.is_finite() && el.is_finite() => Ok((az, el)),
            _ => Err(format!("'{s}': give AZIMUTH,ELEVATION in degrees, e.g. 45,30")),
        },
        _ => Err(format!("'{s}': give AZIMUTH,ELEVATION in degrees, e.g. 45,30")),
    }
}

pub fn parse_iso(s: &str) -> Result<IsoLayer, String> {
    tetvr::render::scene::parse_iso(s).map_err(|e| e.to_string())
}

impl Args {
    /// The library's scene options of these flags: `--iso` and `--context` over the scene's flags
    /// (unset, the library's defaults: none, or the default scene's isosurfaces and outline).
    pub fn scene_options(&self) -> SceneOptions {
        SceneOptions { isosurfaces: (!self.isos.is_empty()).then(|| self.isos.clone()), flat_shading: self.flat_shading, context: self.context, ..self.scene.options() }
    }

    /// The library's render options of these flags.
    pub fn options(&self) -> RenderOptions {
        let integration = match (self.reference, self.samples) {
            (true, _) => Integration::Reference,
            (false, Some(n)) => Integration::Samples(n),
            (false, None) => Integration::Table(self.preint),
        };
        RenderOptions {
            method: if self.method == "project" { Method::Project } else { Method::Raycast },
            sort: if self.sort == "centroid" { VisibilitySort::Centroid } else { VisibilitySort::Mpvo },
            interpolation: if self.interpolation == "linear" { Interpolation::Linear } else { Interpolation::Perspective },
            backend: BackendChoice::parse(&self.backend).expect("clap checked the name"),
            gpu_table: self.gpu_table.clone(),
            integration,
            tolerance: self.tolerance,
            early_termination: self.early_termination,
            frames: self.frames,
            camera: self.scene.view.spec(),
            background: self.background,
            legend: !self.no_legend,
            font_size: self.font_size,
            shade: self.shade.then(|| self.lighting()),
            empty_space: EmptySpaceMode::parse(&self.empty_space).expect("clap checked the name"),
        }
    }

    /// The light `--shade` and its coefficients describe.
    pub fn lighting(&self) -> Lighting {
        Lighting {
            ambient: self.ambient,
            diffuse: self.diffuse,
            specular: self.specular,
            shininess: self.shininess,
            light: self.light.unwrap_or((0.0, 0.0)),
            shadows: self.shadows,
            light_size: self.light_size,
            ambient_occlusion: self.ambient_occlusion.unwrap_or(0.0),
        }
    }

    /// What `--context` draws (outline for the built-in scene unless told): the window shows it.
    #[cfg_attr(not(feature = "view"), allow(dead_code))]
    pub fn context(&self) -> ContextKind {
        self.context.unwrap_or(tetvr::render::scene::default_context(self.scene.file.is_none()))
    }

    /// Read the file and build the scene of these flags.
    pub fn load(&self) -> anyhow::Result<Scene> {
        let options = self.scene_options();
        Ok(Scene::new(self.scene.input(&options)?, &options)?)
    }
}

/// Open the backend `options` ask for, saying which where the choice was not plain.
pub fn open_backend(options: &RenderOptions) -> anyhow::Result<Backend> {
    super::open_backend(options.backend.name(), options.cpu_only())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    #[cfg(feature = "mpi")]
    if let Some(world) = tetvr::distributed::mpi::world() {
        return super::distributed::render(&args, world);
    }
    let scene = args.load()?;
    let options = args.options();
    let backend = open_backend(&options)?;
    let renderer = Renderer::new(&scene, &options, &backend)?;
    let camera = renderer.camera()?;
    let rays = camera.width as u64 * camera.height as u64;
    let bar = ProgressBar::with_draw_target(Some(rays), ProgressDrawTarget::hidden());
    bar.set_style(ProgressStyle::with_template("{spinner} rendering [{bar:40}] {percent}% {eta}").expect("static template"));
    let started = Instant::now();
    let progress = |n: u64| {
        // Only renders that take over a second show a bar.
        if bar.is_hidden() && started.elapsed().as_secs_f64() > 1.0 {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.inc(n);
    };
    let frame = renderer.render(&camera, &progress)?;
    bar.finish_and_clear();
    save(&args, frame)
}

/// Write `frame` as `render` does: to `--output` (a PNG with the legend unless `--no-legend`), the
/// summary line on stdout, the statistics to `--stats`.
pub fn save(args: &Args, mut frame: Frame) -> anyhow::Result<()> {
    frame.save(&args.output)?;
    let s = &frame.stats;
    println!("{}: {}x{} {} {}: {}", args.output.display(), s.width, s.height, s.method, s.integrator, frame.summary);
    if let Some(path) = &args.stats {
        std::fs::write(path, serde_json::to_string_pretty(s)?).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use tetvr::render::command::render_command;
    use tetvr::render::Input;

    #[derive(Parser)]
    struct RenderCommand {
        #[command(flatten)]
        args: Args,
    }

    fn parse(words: &[String]) -> Args {
        RenderCommand::try_parse_from(std::iter::once("render".to_string()).chain(words.iter().cloned())).unwrap_or_else(|e| panic!("{words:?}: {e}")).args
    }

    /// The library's command of `given`'s options parses back to the same options (timing repeats
    /// aside: they change no pixel).
    fn round_trip(given: &[&str]) {
        let args = parse(&given.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        let mesh = tetvr::mesh::generate::structured_grid([1, 1, 1], tetvr::mesh::generate::GridSplit::Five, |_| 0.0);
        let input = match &args.scene.file {
            Some(file) => Input { source: Some((file.clone(), args.scene.steps.read_options())), ..Input::from_mesh(mesh, "file") },
            None => Input { default_scene: true, ..Input::from_mesh(mesh, "default") },
        };
        let words = render_command(&input, &args.scene_options(), &args.options()).expect("a file or the default scene");
        assert_eq!(words[..2], ["tetvr", "render"]);
        let again = parse(&words[2..]);
        let options = |a: &Args| (a.scene_options(), RenderOptions { frames: 1, ..a.options() }, a.scene.file.clone(), a.scene.steps.read_options());
        assert_eq!(options(&again), options(&args), "{given:?} written as {words:?}");
    }

    #[test]
    fn the_command_a_picture_carries_parses_back_to_its_options() {
        round_trip(&[]);
        round_trip(&["mesh.vtu", "--field", "p", "--tf", "cool-warm", "--max-opacity", "0.35", "--size", "320x200", "--frames", "3"]);
        round_trip(&["a b.vtk", "--position", "0.1,-2.5e-7,3", "--focal-point", "1,2,3", "--view-up", "0,0,1", "--fov", "41.5", "--zoom", "1.25"]);
        round_trip(&["--range", "p2:p98", "--scale", "log", "--compositing", "display", "--opacity-model", "vtk", "--ortho", "--background", "0.2,0.3,0.4"]);
        round_trip(&["--range=-3.5:1e-9", "--method", "project", "--sort", "centroid", "--interpolation", "linear", "--backend", "gpu", "--gpu-table", "texture-f16"]);
        round_trip(&["--iso", "0.25:#ff8000:0.5", "--iso=-1:#3366ff", "--iso=2:orange:0.35", "--iso=3:grey", "--context", "outline", "--preint", "64x64x32", "--no-legend", "--font-size=14"]);
        round_trip(&["--reference", "--early-termination", "0.9", "--opacity-unit", "0.02", "--tolerance", "1e-3"]);
        round_trip(&["--empty-space", "off"]);
        round_trip(&["--empty-space=on", "--mesh-order", "morton"]);
        round_trip(&["--shade", "--light=-30,45", "--ambient", "0.25", "--diffuse", "0.5", "--specular", "0", "--shininess", "32.5"]);
        round_trip(&["--shade", "--shadows", "--light-size", "12.5", "--ambient-occlusion", "0.25"]);
        round_trip(&["--iso", "0.5", "--flat-shading", "--cell-to-point"]);
        round_trip(&["run.e", "--step", "2", "--displacement-scale", "2.5"]);
        round_trip(&["run.e", "--time", "0.5", "--no-displacements"]);
        round_trip(&["case.foam", "--cell-data"]);
        round_trip(&["flow.cgns", "--base", "Base 2", "--solution", "FlowSolution"]);
        round_trip(&["--samples", "4", "--field", "quality:radius_ratio", "--azimuth=-45", "--elevation", "80"]);
    }
}
