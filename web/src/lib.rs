//! `tetvr-web`: the library in the browser. Compiled to WebAssembly (`wasm32-unknown-unknown`,
//! `web/build.sh`), it is what the page's Web Worker (`web/page/worker.js`) calls: it reads one file's
//! bytes, keeps the mesh, its face adjacency and the last scene, turns the view with the window's
//! orbit, and renders through `tetvr::render`, the pipeline the command line takes. It holds no
//! rendering logic: the page's options become `SceneOptions` and `RenderOptions` here ([`View`]), and
//! every frame comes back with the `tetvr render` command that draws the same picture.
//!
//! It builds natively too, for its tests.

use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::Arc;
use tetvr::camera::{Camera, Projection};
use tetvr::optics::context::ContextKind;
use tetvr::orbit::Orbit;
use tetvr::progress::Quiet;
use tetvr::raycast::EmptySpaceMode;
use tetvr::render::command::{render_command, shell_line};
use tetvr::render::scene::{parse_context, parse_iso};
use tetvr::render::{Backend, BackendChoice, CameraSpec, Input, Method, RangeEnd, RenderOptions, Renderer, Scale, Scene, SceneOptions};
use tetvr::{FaceAdjacency, FieldSelection};
use wasm_bindgen::prelude::*;
use web_time::Instant;

/// What the page asks for, as its controls hold it (JSON from the worker). Missing keys take the
/// command line's defaults.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct View {
    /// The field; None for the file's first.
    pub field: Option<String>,
    /// A preset colour map: viridis, cool-warm, grayscale.
    pub colour_map: String,
    /// `MIN:MAX`, each a value or a percentile (`p2:p98`); None for the field's min:max.
    pub range: Option<String>,
    pub log: bool,
    /// Opacity at the top of the range.
    pub opacity: f64,
    /// Isosurfaces as `--iso` takes them: `VALUE[:COLOUR[:OPACITY]]`.
    pub isosurfaces: Vec<String>,
    /// none, surface or outline.
    pub context: String,
    /// raycast or project.
    pub method: String,
    /// cpu, or gpu (the browser's WebGPU, once `open_gpu` has opened it).
    pub backend: String,
    pub width: u32,
    pub height: u32,
    pub legend: bool,
}

impl Default for View {
    fn default() -> Self {
        let scene = SceneOptions::default();
        View {
            field: None,
            colour_map: scene.tf,
            range: None,
            log: false,
            opacity: scene.max_opacity,
            isosurfaces: Vec::new(),
            context: "none".into(),
            method: Method::Raycast.name().into(),
            backend: "cpu".into(),
            width: 640,
            height: 480,
            legend: true,
        }
    }
}

impl View {
    pub fn from_json(json: &str) -> tetvr::Result<View> {
        serde_json::from_str(json).map_err(|e| tetvr::Error::Usage(format!("the page's options: {e}")))
    }

    /// The scene these controls describe.
    pub fn scene_options(&self) -> tetvr::Result<SceneOptions> {
        let range = self.range.as_deref().map(str::trim).filter(|r| !r.is_empty()).map(RangeEnd::parse_range).transpose()?;
        let isosurfaces = self.isosurfaces.iter().map(|s| parse_iso(s)).collect::<tetvr::Result<Vec<_>>>()?;
        Ok(SceneOptions {
            field: self.field.clone(),
            tf: self.colour_map.clone(),
            max_opacity: self.opacity,
            range,
            scale: if self.log { Scale::Log } else { Scale::Linear },
            isosurfaces: (!isosurfaces.is_empty()).then_some(isosurfaces),
            // `none` is a file's default: said only where it differs, as the command line does.
            context: Some(parse_context(&self.context)?).filter(|&c| c != ContextKind::None),
            ..SceneOptions::default()
        })
    }

    /// The render of these controls from `eye` toward `focal_point`, on the CPU (the browser's).
    pub fn render_options(&self, eye: DVec3, focal_point: DVec3, up: DVec3) -> tetvr::Result<RenderOptions> {
        let options = RenderOptions {
            method: Method::parse(&self.method)?,
            backend: BackendChoice::Cpu,
            camera: CameraSpec { size: (self.width, self.height), position: Some(eye), focal_point: Some(focal_point), view_up: Some(up), ..CameraSpec::default() },
            legend: self.legend,
            empty_space: EmptySpaceMode::Auto,
            ..RenderOptions::default()
        };
        options.check()?;
        Ok(options)
    }
}

/// The formats the page reads (single files, read in Rust), for its hint line.
#[wasm_bindgen]
pub fn formats() -> String {
    tetvr::io::BYTES_FORMATS.to_string()
}

fn js_error(e: tetvr::Error) -> JsError {
    JsError::new(&e.to_string())
}

/// A panic's message on the console (the page then starts a new worker: the module is dead).
#[wasm_bindgen(start)]
pub fn start() {
    #[cfg(target_arch = "wasm32")]
    std::panic::set_hook(Box::new(|info| console_error(&format!("tetvr panicked: {info}"))));
}

#[cfg(target_arch = "wasm32")]
#[wasm_bindgen]
extern "C" {
    #[wasm_bindgen(js_namespace = console, js_name = error)]
    fn console_error(message: &str);
}

/// How long each stage of getting a mesh to its first picture took, in ms.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Preparation {
    pub read_ms: f64,
    pub adjacency_ms: f64,
    /// The scene: the field's range, the pre-integration table.
    pub scene_ms: f64,
    /// The renderer: the walk's boundary BVH, the empty space, the projector's classification, and
    /// on the GPU the mesh's upload.
    pub renderer_ms: f64,
}

/// A renderer kept while the scene, the method and the backend stay: another camera or size
/// renders with it.
struct Prepared {
    // Declared first, so dropped first: it borrows `_scene` (held, never read) and `backend`, which
    // their Arc and Rc keep at one address for as long as this lives.
    renderer: Renderer<'static>,
    /// The method, and whether on the GPU (the scene is the state's: a new one drops this).
    key: (Method, bool),
    _scene: Arc<Scene>,
    backend: Rc<Backend>,
}

impl Prepared {
    fn new(scene: Arc<Scene>, backend: Rc<Backend>, options: &RenderOptions, key: (Method, bool)) -> tetvr::Result<Prepared> {
        let renderer = Renderer::new(&scene, options, &backend)?;
        // SAFETY: the renderer borrows only the Scene and the Backend behind these two pointers,
        // which this struct owns and drops after it (field order), and which nothing moves or mutates.
        let renderer = unsafe { std::mem::transmute::<Renderer<'_>, Renderer<'static>>(renderer) };
        Ok(Prepared { renderer, key, _scene: scene, backend })
    }
}

thread_local! {
    /// The browser's WebGPU device, once `open_gpu` has opened it (one for every file).
    static GPU: std::cell::RefCell<Option<Rc<Backend>>> = const { std::cell::RefCell::new(None) };
}

/// Open the browser's WebGPU device for the views that ask for `backend: "gpu"`: JSON with its
/// description and whether it is a software driver (SwiftShader: correct, but slower than the CPU
/// walk, so the page, like `--backend auto`, draws on the CPU there unless told otherwise); or why
/// there is none.
#[cfg(target_arch = "wasm32")]
#[wasm_bindgen]
pub async fn open_gpu() -> Result<String, JsError> {
    let gpu = tetvr::gpu::GpuContext::open().await.map_err(js_error)?;
    let opened = serde_json::json!({"adapter": gpu.describe(), "software": gpu.is_software()});
    GPU.with(|g| *g.borrow_mut() = Some(Rc::new(Backend::Gpu(Box::new(gpu)))));
    Ok(opened.to_string())
}

fn gpu_backend() -> Option<Rc<Backend>> {
    GPU.with(|g| g.borrow().clone())
}

/// A mesh open in the page. Its state is shared with the frames being drawn (a GPU frame is read
/// back through the event loop, while the page goes on sending camera moves).
#[wasm_bindgen]
pub struct Viewer {
    state: Rc<RefCell<State>>,
}

struct State {
    input: Input,
    adjacency: Option<Arc<FaceAdjacency>>,
    scene: Option<(SceneOptions, Arc<Scene>)>,
    prepared: Option<Rc<Prepared>>,
    /// Why the GPU could not take this scene (a mesh past its limits): it is drawn on the CPU until
    /// the scene changes.
    gpu_refused: Option<String>,
    /// The view's camera; None until the first frame frames the mesh.
    orbit: Option<Orbit>,
    preparation: Preparation,
}

/// A frame about to be drawn: the renderer, the camera, the options its command is written from,
/// and why it is not on the backend asked for, where it is not.
struct Begun {
    prepared: Rc<Prepared>,
    camera: Camera,
    options: RenderOptions,
    note: Option<String>,
}

#[wasm_bindgen]
impl Viewer {
    /// Read files given together (one, or a TetGen `.node` and `.ele`); their names pick the reader
    /// and name them in errors and in the command line.
    #[wasm_bindgen(constructor)]
    pub fn new(names: Vec<String>, files: Vec<js_sys::Uint8Array>) -> Result<Viewer, JsError> {
        Viewer::open(names.into_iter().map(PathBuf::from).zip(files.iter().map(|f| f.to_vec())).collect()).map_err(js_error)
    }

    /// The mesh as JSON: its label, counts, bounds, fields with their ranges, and the load's warnings.
    pub fn info(&self) -> String {
        serde_json::to_string(&self.mesh_info()).expect("mesh info serialises")
    }

    /// Build what `view` (the page's options, JSON) needs before its first frame: the face
    /// adjacency, the scene, its table and the renderer (on the GPU: the mesh's upload). The stages'
    /// times are in every frame's statistics.
    pub fn prepare(&self, view: &str) -> Result<(), JsError> {
        let view = View::from_json(view).map_err(js_error)?;
        begin(&self.state, &view).map(drop).map_err(js_error)
    }

    /// Whether `view` (JSON) would be drawn with what is built already: `prepare` has nothing to do.
    pub fn is_prepared(&self, view: &str) -> Result<bool, JsError> {
        let view = View::from_json(view).map_err(js_error)?;
        self.state.borrow().is_prepared(&view).map_err(js_error)
    }

    /// Render `view` (JSON) from the orbit's camera: a promise of a `RenderedView`. On the GPU the
    /// frame is read back through the event loop; on the CPU it is drawn before the promise returns.
    #[cfg(target_arch = "wasm32")]
    pub fn render(&self, view: &str) -> js_sys::Promise {
        let (state, view) = (self.state.clone(), View::from_json(view));
        wasm_bindgen_futures::future_to_promise(async move {
            let view = view.map_err(js_error)?;
            let begun = begin(&state, &view).map_err(js_error)?;
            let frame = begun.prepared.renderer.render_async(&begun.camera).await.map_err(js_error)?;
            Ok(finish(&state, &view, begun, frame).into())
        })
    }

    /// Turn the camera by degrees around the up axis and tilt it.
    pub fn rotate(&self, azimuth: f64, elevation: f64) {
        if let Some(o) = &mut self.state.borrow_mut().orbit {
            o.rotate(azimuth, elevation);
        }
    }

    /// Move the focal point by pixels of a `height`-pixel view.
    pub fn pan(&self, dx: f64, dy: f64, height: u32) {
        if let Some(o) = &mut self.state.borrow_mut().orbit {
            o.pan(dx, dy, height, Projection::Perspective { fov_y_deg: CameraSpec::default().view_angle });
        }
    }

    /// Move toward the focal point (`factor` < 1) or away.
    pub fn dolly(&self, factor: f64) {
        if let Some(o) = &mut self.state.borrow_mut().orbit {
            o.dolly(factor);
        }
    }

    /// Back to the default framing.
    pub fn reset_camera(&self) {
        self.state.borrow_mut().orbit = None;
    }
}

impl Viewer {
    /// `new`, from Rust.
    pub fn open(files: Vec<(PathBuf, Vec<u8>)>) -> tetvr::Result<Viewer> {
        let input = Input::from_files(files, &FieldSelection::All)?;
        let preparation = Preparation { read_ms: input.load_ms, ..Preparation::default() };
        Ok(Viewer { state: Rc::new(RefCell::new(State { input, adjacency: None, scene: None, prepared: None, gpu_refused: None, orbit: None, preparation })) })
    }

    pub fn mesh_info(&self) -> MeshInfo {
        let state = self.state.borrow();
        let mesh = &state.input.mesh;
        let (lo, hi) = mesh.bounds();
        let fields = mesh.fields().iter().map(|f| FieldInfo { name: f.name.clone(), association: f.association.to_string(), range: f.range() }).collect();
        let quality = tetvr::mesh::quality::METRICS.iter().map(|(name, _)| format!("quality:{name}")).collect();
        MeshInfo { label: state.input.label.clone(), points: mesh.point_count(), tets: mesh.tet_count(), bounds: (lo.to_array(), hi.to_array()), fields, quality, warnings: mesh.report().warnings.clone() }
    }

    /// `render`, drawn at once (the CPU backend; natively, for the tests).
    pub fn render_view(&self, view: &View) -> tetvr::Result<RenderedView> {
        let begun = begin(&self.state, view)?;
        let frame = begun.prepared.renderer.render(&begun.camera, &Quiet)?;
        Ok(finish(&self.state, view, begun, frame))
    }
}

impl State {
    fn adjacency(&mut self) -> tetvr::Result<Arc<FaceAdjacency>> {
        if let Some(a) = &self.adjacency {
            return Ok(a.clone());
        }
        let start = Instant::now();
        let built = Arc::new(FaceAdjacency::build(&self.input.mesh)?);
        self.preparation.adjacency_ms = ms_since(start);
        self.adjacency = Some(built.clone());
        Ok(built)
    }

    /// The scene `view` describes, the last one again where its scene options are the same.
    fn scene(&mut self, view: &View) -> tetvr::Result<Arc<Scene>> {
        let options = view.scene_options()?;
        if let Some((_, scene)) = self.scene.as_ref().filter(|(o, _)| *o == options) {
            return Ok(scene.clone());
        }
        let adjacency = self.adjacency()?;
        let start = Instant::now();
        let scene = Arc::new(Scene::with_adjacency(self.input.clone(), &options, Some(adjacency))?);
        self.preparation.scene_ms = ms_since(start);
        (self.scene, self.prepared, self.gpu_refused) = (Some((options, scene.clone())), None, None);
        Ok(scene)
    }

    /// Whether the scene, the method and the backend of `view` are those built.
    fn is_prepared(&self, view: &View) -> tetvr::Result<bool> {
        let options = view.scene_options()?;
        let key = (Method::parse(&view.method)?, self.backend_for(view)?.0.is_gpu());
        Ok(self.scene.as_ref().is_some_and(|(o, _)| *o == options) && self.prepared.as_ref().is_some_and(|p| p.key == key))
    }

    /// The backend `view` is drawn on, and why not the one it asked for, where not: the GPU's
    /// where there is one and it takes ray casting of this scene, else the CPU.
    fn backend_for(&self, view: &View) -> tetvr::Result<(Rc<Backend>, Option<String>)> {
        let cpu = |note: Option<&str>| Ok((Rc::new(Backend::Cpu), note.map(str::to_string)));
        match (view.backend.as_str(), gpu_backend()) {
            ("cpu", _) => cpu(None),
            ("gpu", _) if self.gpu_refused.is_some() => cpu(self.gpu_refused.as_deref()),
            ("gpu", Some(gpu)) if view.method == Method::Raycast.name() => Ok((gpu, None)),
            ("gpu", Some(_)) => cpu(Some("projection runs on the CPU in the browser (it reads the GPU back more than once a frame)")),
            ("gpu", None) => cpu(Some("no WebGPU device: drawn on the CPU")),
            (other, _) => Err(tetvr::Error::Usage(format!("backend '{other}': use cpu or gpu"))),
        }
    }

    /// The renderer on `backend`, the last one again where the method and the backend are the same
    /// (a new scene has dropped it).
    fn prepared(&mut self, scene: Arc<Scene>, backend: Rc<Backend>, options: &RenderOptions) -> tetvr::Result<Rc<Prepared>> {
        let key = (options.method, backend.is_gpu());
        if let Some(p) = self.prepared.as_ref().filter(|p| p.key == key) {
            return Ok(p.clone());
        }
        self.prepared = None;
        let start = Instant::now();
        let prepared = Rc::new(Prepared::new(scene, backend, options, key)?);
        self.preparation.renderer_ms = ms_since(start);
        self.prepared = Some(prepared.clone());
        Ok(prepared)
    }

    /// The orbit's camera for a `width` x `height` view, framing the mesh the first time.
    fn orbit(&mut self, scene: &Scene, width: u32, height: u32) -> tetvr::Result<Orbit> {
        if self.orbit.is_none() {
            let framing = CameraSpec { size: (width, height), ..CameraSpec::default() }.camera(scene.mesh().bounds())?;
            self.orbit = Some(Orbit::of(&framing));
        }
        Ok(self.orbit.expect("set above"))
    }
}

/// Everything a frame needs before it is drawn, with the state borrowed only here (not while a GPU
/// frame is awaited). A view that asks for the GPU where there is none, by projection (whose passes
/// read back more than once), or of a scene the GPU refused, is drawn on the CPU and says why.
fn begin(shared: &Rc<RefCell<State>>, view: &View) -> tetvr::Result<Begun> {
    let mut state = shared.borrow_mut();
    let scene = state.scene(view)?;
    let orbit = state.orbit(&scene, view.width, view.height)?;
    let (backend, note) = state.backend_for(view)?;
    let mut options = view.render_options(orbit.eye(), orbit.target, orbit.up)?;
    if backend.is_gpu() {
        options.backend = BackendChoice::Gpu;
    }
    let prepared = match state.prepared(scene.clone(), backend.clone(), &options) {
        Err(tetvr::Error::Gpu(why)) if backend.is_gpu() => {
            // A mesh past the device's limits (named in `why`): the scene is drawn on the CPU, this
            // frame and the next, without trying the GPU again.
            state.gpu_refused = Some(format!("{why}; drawn on the CPU"));
            drop(state);
            return begin(shared, view);
        }
        other => other?,
    };
    let camera = options.camera.camera(scene.mesh().bounds())?;
    Ok(Begun { camera, prepared, options, note })
}

/// The drawn frame with its command (of the options it was drawn with) and statistics.
fn finish(state: &Rc<RefCell<State>>, view: &View, begun: Begun, frame: tetvr::render::Frame) -> RenderedView {
    let state = state.borrow();
    let scene = state.scene.as_ref().map(|(o, _)| o).expect("a frame has a scene");
    let command = render_command(&state.input, scene, &begun.options).map(|words| shell_line(&words)).unwrap_or_default();
    let info = FrameInfo {
        command,
        backend: begun.prepared.backend.name(),
        note: begun.note,
        ms: frame.ms,
        lost_rays: frame.lost_rays,
        summary: frame.summary.clone(),
        preparation: state.preparation.clone(),
        stats: serde_json::to_value(&frame.stats).expect("statistics serialise"),
    };
    RenderedView { width: frame.image.width, height: frame.image.height, pixels: frame.rgba8(view.legend), stats: serde_json::to_string(&info).expect("frame info serialises") }
}

fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

#[derive(Debug, Clone, Serialize)]
pub struct FieldInfo {
    pub name: String,
    pub association: String,
    pub range: (f32, f32),
}

#[derive(Debug, Clone, Serialize)]
pub struct MeshInfo {
    pub label: String,
    pub points: usize,
    pub tets: usize,
    pub bounds: ([f64; 3], [f64; 3]),
    pub fields: Vec<FieldInfo>,
    /// The quality metrics a view can render as cell fields (`quality:radius_ratio`, ...).
    pub quality: Vec<String>,
    pub warnings: Vec<String>,
}

/// A frame's statistics for the page: the command that remakes it, its time, lost rays, the
/// preparation's stages, and `tetvr render --stats`'s JSON.
#[derive(Debug, Clone, Serialize)]
struct FrameInfo {
    command: String,
    /// Where it was drawn: cpu or gpu.
    backend: &'static str,
    /// Why not where the view asked, where it was not.
    note: Option<String>,
    ms: f64,
    lost_rays: Option<u64>,
    summary: String,
    preparation: Preparation,
    stats: serde_json::Value,
}

/// A rendered view: 8-bit RGBA rows, top first (the PNG's pixels, legend included where asked), and
/// its statistics as JSON.
#[wasm_bindgen]
pub struct RenderedView {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
    stats: String,
}

#[wasm_bindgen]
impl RenderedView {
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        self.width
    }
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        self.height
    }
    /// The pixels, moved out (a second call gives none).
    pub fn take_pixels(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.pixels)
    }
    #[wasm_bindgen(getter)]
    pub fn stats(&self) -> String {
        self.stats.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> Vec<u8> {
        std::fs::read(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures").join(name)).unwrap()
    }

    fn small(method: &str) -> View {
        View { width: 40, height: 30, method: method.into(), isosurfaces: vec!["0.5:orange".into()], ..View::default() }
    }

    #[test]
    fn the_page_s_options_parse_with_defaults_and_unknown_ones_are_named() {
        assert_eq!(View::from_json("{}").unwrap(), View::default());
        let view = View::from_json(r#"{"range": "p2:p98", "log": true, "context": "outline", "isosurfaces": ["1:red:0.5"]}"#).unwrap();
        let scene = view.scene_options().unwrap();
        assert_eq!(scene.range, Some((RangeEnd::Percentile(2.0), RangeEnd::Percentile(98.0))));
        assert_eq!((scene.scale, scene.context), (Scale::Log, Some(ContextKind::Outline)));
        assert_eq!(View::default().scene_options().unwrap().context, None, "none is a file's default");
        let e = View::from_json(r#"{"colour": "red"}"#).unwrap_err().to_string();
        assert!(e.contains("unknown field `colour`"), "{e}");
        let e = View { range: Some("1:x".into()), ..View::default() }.scene_options().unwrap_err().to_string();
        assert!(e.contains("'x'"), "{e}");
        let e = View { method: "splat".into(), ..View::default() }.render_options(DVec3::ONE, DVec3::ZERO, DVec3::Z).unwrap_err().to_string();
        assert!(e.contains("raycast, project"), "{e}");
    }

    #[test]
    fn a_file_s_bytes_render_by_both_methods_and_the_command_follows_the_camera() {
        let viewer = Viewer::open(vec![("sphere.vtu".into(), fixture("sphere.vtu"))]).unwrap();
        let info = viewer.mesh_info();
        assert!(info.tets > 0 && !info.fields.is_empty());
        for method in ["raycast", "project"] {
            let frame = viewer.render_view(&small(method)).unwrap();
            assert_eq!((frame.width, frame.height, frame.pixels.len()), (40, 30, 40 * 30 * 4));
            let stats: serde_json::Value = serde_json::from_str(&frame.stats).unwrap();
            let command = stats["command"].as_str().unwrap();
            assert!(command.starts_with("tetvr render sphere.vtu ") && command.contains("--size=40x30") && command.contains("--iso=0.5:orange:1"), "{command}");
            assert_eq!(stats["stats"]["method"], method);
            if method == "raycast" {
                assert_eq!(stats["lost_rays"], 0);
            }
        }
        let before: serde_json::Value = serde_json::from_str(&viewer.render_view(&small("raycast")).unwrap().stats).unwrap();
        viewer.rotate(30.0, 10.0);
        let turned: serde_json::Value = serde_json::from_str(&viewer.render_view(&small("raycast")).unwrap().stats).unwrap();
        assert_ne!(before["command"], turned["command"]);
        viewer.reset_camera();
        let reset: serde_json::Value = serde_json::from_str(&viewer.render_view(&small("raycast")).unwrap().stats).unwrap();
        assert_eq!(before["command"], reset["command"]);
    }

    #[test]
    fn a_view_is_prepared_once_until_its_scene_or_method_changes() {
        let viewer = Viewer::open(vec![("sphere.vtu".into(), fixture("sphere.vtu"))]).unwrap();
        let (view, prepared) = (small("raycast"), |v: &View| viewer.state.borrow().is_prepared(v).unwrap());
        assert!(!prepared(&view));
        viewer.render_view(&view).unwrap();
        assert!(prepared(&view) && prepared(&View { width: 20, height: 10, legend: false, ..view.clone() }), "another size is the same renderer");
        assert!(!prepared(&View { opacity: 0.3, ..view.clone() }) && !prepared(&small("project")));
    }

    #[test]
    fn a_gpu_view_without_a_device_is_drawn_on_the_cpu_and_says_so() {
        let viewer = Viewer::open(vec![("sphere.vtu".into(), fixture("sphere.vtu"))]).unwrap();
        let frame = viewer.render_view(&View { backend: "gpu".into(), ..small("raycast") }).unwrap();
        let stats: serde_json::Value = serde_json::from_str(&frame.stats).unwrap();
        assert_eq!(stats["backend"], "cpu");
        assert!(stats["note"].as_str().unwrap().contains("no WebGPU device"), "{stats}");
        assert!(!stats["command"].as_str().unwrap().contains("--backend"), "the command says where it was drawn");
        let e = viewer.render_view(&View { backend: "tpu".into(), ..small("raycast") }).err().unwrap().to_string();
        assert!(e.contains("use cpu or gpu"), "{e}");
    }

    #[test]
    fn a_file_the_page_cannot_read_is_refused_by_name() {
        let truncated = fixture("sphere.vtu")[..3000].to_vec();
        for (name, bytes, says) in [("sphere.vtu", truncated, "truncated"), ("case.cgns", vec![0; 16], "CGNS library"), ("run.pvtu", vec![], "several files"), ("x.stl", vec![], "unknown file type"), ("sphere.ele", vec![], "give both")] {
            let e = Input::from_files(vec![(name.into(), bytes)], &FieldSelection::All).unwrap_err().to_string();
            assert!(e.contains(name) && e.contains(says), "{name}: {e}");
        }
        let e = Input::from_files(vec![("a.vtu".into(), vec![]), ("b.vtu".into(), vec![])], &FieldSelection::All).unwrap_err().to_string();
        assert!(e.contains("a.vtu, b.vtu: give one file, or a TetGen .node and .ele pair"), "{e}");
    }

    #[test]
    fn a_tetgen_pair_given_together_reads_as_the_command_line_reads_it() {
        let pair = ["sphere.node", "sphere.ele"].map(|n| (PathBuf::from(n), fixture(&format!("formats/{n}"))));
        let viewer = Viewer::open(pair.to_vec()).unwrap();
        // The pair holds no field: its cells' quality is one.
        let frame = viewer.render_view(&View { field: Some("quality:radius_ratio".into()), isosurfaces: Vec::new(), ..small("raycast") }).unwrap();
        let stats: serde_json::Value = serde_json::from_str(&frame.stats).unwrap();
        assert!(stats["command"].as_str().unwrap().starts_with("tetvr render sphere.ele --field=quality:radius_ratio "), "{stats}");
        let single = tetvr::io::load(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/formats/sphere.ele").as_path(), &FieldSelection::All).unwrap();
        assert_eq!(viewer.mesh_info().tets, single.tet_count());
    }
}
