//! The render thread. Frames are made by the library's pipeline (`tetvr::render::Renderer`, then the
//! legend and the 8-bit encoding a PNG gets), so a screenshot is the file `tetvr render` writes for the
//! printed flags. Between frames it rebuilds only what a change needs: a camera or size change renders
//! at once; a method, backend, isosurface or context change rebuilds the renderer (and re-uploads the
//! mesh on the GPU); a field or transfer-function change rebuilds the scene. The face adjacency is built
//! once and the GPU device opened once. Requests that arrive while a frame renders are merged: only the
//! newest is rendered.

use crate::cli::quality::{self, Predicate, ShownCells};
use crate::cli::render;
use crate::cli::scene::SceneArgs;
use crate::cli::StepArgs;
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;
use std::time::Instant;
use tetvr::camera::Camera;
use tetvr::image::Image;
use tetvr::mesh::quality::MeshQuality;
use tetvr::progress::Quiet;
use tetvr::render::{Backend, Input, Integration, Method, Renderer, Scene};
use tetvr::FaceAdjacency;

pub struct Request {
    pub revision: u64,
    pub args: render::Args,
    pub quality: Option<Predicate>,
    /// 1: full resolution; n: 1/n of it along each axis (while the view moves), shown enlarged.
    pub scale: u32,
    /// Also render the f64 reference of this view and measure the frame against it.
    pub measure: bool,
    /// Also write the frame as `render` would: to `--output`, with the legend, and `--stats`.
    pub screenshot: bool,
}

/// A frame ready to show.
pub struct Shown {
    pub revision: u64,
    pub scale: u32,
    pub width: u32,
    pub height: u32,
    /// sRGB RGBA, opaque, with the legend: shown as it is.
    pub rgba: Vec<u8>,
    /// Wall milliseconds in this thread: render, enlarging, legend and encoding.
    pub ms: f64,
    pub summary: String,
    pub lost_rays: Option<u64>,
    /// The range the colours span, in the field's units (for the range controls).
    pub range: (f64, f64),
    pub measured: Option<Measured>,
    /// What a screenshot wrote (render's summary line).
    pub saved: Option<String>,
}

/// The frame against the f64 reference of the same view (linear premultiplied RGBA, no legend).
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    pub rmse: f64,
    pub max_abs: f64,
    pub reference_ms: f64,
}

pub enum Reply {
    Shown(Box<Shown>),
    Failed { revision: u64, message: String },
}

/// Start the thread on `input` (and its face adjacency, where the caller has built it); `wake` is
/// called after each reply (the window's event loop sleeps until then). It ends when the request sender is dropped, after the frame it is rendering.
pub fn spawn(input: Input, steps: StepArgs, adjacency: Option<Arc<FaceAdjacency>>, wake: impl Fn() + Send + 'static) -> anyhow::Result<(Sender<Request>, Receiver<Reply>, std::thread::JoinHandle<()>)> {
    let (requests, inbox) = std::sync::mpsc::channel();
    let (outbox, replies) = std::sync::mpsc::channel();
    let worker = Worker { input, steps, adjacency, inbox, outbox, wake: Box::new(wake), backends: Vec::new() };
    let thread = std::thread::Builder::new().name("tetvr-render".into()).spawn(move || worker.serve())?;
    Ok((requests, replies, thread))
}

struct Worker {
    input: Input,
    /// Which step of a time series `input` is (the time slider asks for others).
    steps: StepArgs,
    adjacency: Option<Arc<FaceAdjacency>>,
    inbox: Receiver<Request>,
    outbox: Sender<Reply>,
    wake: Box<dyn Fn() + Send>,
    /// Backends opened so far, by (choice, CPU-only reason): the GPU's device and compiled shaders live here.
    backends: Vec<(String, Option<&'static str>, Backend)>,
}

/// What the next request needs rebuilt.
enum Next {
    Scene(Box<Request>),
    Closed,
}

/// The options with everything a frame alone sets (camera, size, output) at its default: two requests
/// with equal keys share a renderer.
fn renderer_key(args: &render::Args) -> render::Args {
    let d = super::flags::defaults();
    let mut key = args.clone();
    key.scene = scene_key(&args.scene);
    (key.output, key.stats, key.frames, key.no_legend) = (d.output, d.stats, d.frames, d.no_legend);
    key
}

fn scene_key(scene: &SceneArgs) -> SceneArgs {
    let d = super::flags::defaults().scene;
    SceneArgs { view: d.view, ..scene.clone() }
}

impl Worker {
    fn serve(mut self) {
        let Some(mut request) = self.next() else { return };
        loop {
            let revision = request.revision;
            let next = match self.load_step(&request.args).and_then(|()| self.adjacency()) {
                Ok(adjacency) if request.quality.is_some() => self.quality(request, adjacency),
                Ok(adjacency) => self.scene(request, adjacency),
                Err(e) => Err(e),
            };
            request = match next {
                Ok(Next::Scene(r)) => *r,
                Ok(Next::Closed) => return,
                Err(e) => {
                    self.reply(Reply::Failed { revision, message: format!("{e:#}") });
                    match self.next() {
                        Some(r) => r,
                        None => return,
                    }
                }
            }
        }
    }

    /// The newest request (waiting for one); None once the window has closed.
    fn next(&self) -> Option<Request> {
        let mut newest = self.inbox.recv().ok()?;
        while let Ok(r) = self.inbox.try_recv() {
            // A screenshot or a measurement asked for is never dropped for a newer view.
            if newest.screenshot || newest.measure {
                break;
            }
            newest = r;
        }
        Some(newest)
    }

    fn reply(&self, reply: Reply) {
        if self.outbox.send(reply).is_ok() {
            (self.wake)();
        }
    }

    /// Read the step of a time series `args` asks for where it is not the one loaded: the mesh (every
    /// field, as at the start) and its adjacency anew.
    fn load_step(&mut self, args: &render::Args) -> anyhow::Result<()> {
        if args.scene.steps != self.steps {
            self.input = crate::cli::load_input(args.scene.file.as_deref(), &tetvr::FieldSelection::All, &args.scene.steps)?;
            (self.steps, self.adjacency) = (args.scene.steps.clone(), None);
        }
        Ok(())
    }

    fn adjacency(&mut self) -> anyhow::Result<Arc<FaceAdjacency>> {
        if self.adjacency.is_none() {
            self.adjacency = Some(Arc::new(FaceAdjacency::build(&self.input.mesh)?));
        }
        Ok(self.adjacency.clone().expect("built above"))
    }

    fn backend(&mut self, args: &render::Args) -> anyhow::Result<usize> {
        let why = args.options().cpu_only();
        if let Some(i) = self.backends.iter().position(|(c, w, _)| *c == args.backend && *w == why) {
            return Ok(i);
        }
        self.backends.push((args.backend.clone(), why, crate::cli::open_backend(&args.backend, why)?));
        Ok(self.backends.len() - 1)
    }

    /// Build the scene `request` asks for and serve frames until a request needs another. A
    /// renderer change (method, backend, isosurfaces, context) keeps the scene and its tables.
    fn scene(&mut self, mut request: Request, adjacency: Arc<FaceAdjacency>) -> anyhow::Result<Next> {
        let base = Scene::with_adjacency(self.input.clone(), &request.args.scene.options(), Some(adjacency))?;
        let key = scene_key(&request.args.scene);
        'renderer: loop {
            let scene = base.with_layers(request.args.scene_options().isosurfaces, request.args.context);
            let backend = self.backend(&request.args)?;
            let renderer = Renderer::new(&scene, &request.args.options(), &self.backends[backend].2)?;
            loop {
                if let Err(e) = self.frame(&renderer, &scene, &request) {
                    self.reply(Reply::Failed { revision: request.revision, message: format!("{e:#}") });
                }
                let Some(next) = self.next() else { return Ok(Next::Closed) };
                if next.quality.is_some() || scene_key(&next.args.scene) != key {
                    return Ok(Next::Scene(Box::new(next)));
                }
                let rebuild = renderer_key(&next.args) != renderer_key(&request.args);
                request = next;
                if rebuild {
                    continue 'renderer;
                }
            }
        }
    }

    /// Render `request`'s view, measure and save it where asked, and send it to the window.
    fn frame(&self, renderer: &Renderer, scene: &Scene, request: &Request) -> anyhow::Result<()> {
        let start = Instant::now();
        let args = &request.args;
        let scale = request.scale.max(1);
        let (camera, rendered) = frame_cameras(&args.scene, scene.mesh().bounds(), scale)?;
        let frame = renderer.render(&rendered, &Quiet)?;
        let measured = if request.measure && scale == 1 { Some(measure(args, scene, &camera, &frame.image)?) } else { None };
        let mut image = frame.image.enlarged(camera.width, camera.height);
        frame.draw_legend(&mut image);
        let (summary, lost_rays) = (frame.summary.clone(), frame.lost_rays);
        let (background, srgb) = frame.output_style();
        let saved = if request.screenshot && scale == 1 {
            render::save(args, frame)?;
            Some(format!("wrote {}", args.output.display()))
        } else {
            None
        };
        let rgba = rgba8(&image, background, srgb);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let shown = Shown { revision: request.revision, scale, width: camera.width, height: camera.height, rgba, ms, summary, lost_rays, range: scene.range_in_field_units(), measured, saved };
        self.reply(Reply::Shown(Box::new(shown)));
        Ok(())
    }

    /// Quality mode: the cells failing the test, drawn as `tetvr quality --show` draws them, from the
    /// window's camera, until a request leaves the mode or changes the test.
    fn quality(&mut self, request: Request, adjacency: Arc<FaceAdjacency>) -> anyhow::Result<Next> {
        let predicate = request.quality.clone().expect("asked for quality mode");
        let mesh = &self.input.mesh;
        let quality = MeshQuality::compute(mesh);
        let cells = ShownCells::new(mesh, &quality, &predicate, &adjacency)?;
        let caster = cells.caster(adjacency)?;
        let legend = cells.legend();
        let mut request = request;
        loop {
            let result = (|| -> anyhow::Result<()> {
                let start = Instant::now();
                let args = &request.args;
                let scale = request.scale.max(1);
                let (camera, rendered) = frame_cameras(&args.scene, mesh.bounds(), scale)?;
                let picture = cells.render(&caster, &rendered);
                let mut image = picture.enlarged(camera.width, camera.height);
                if let Some(l) = &legend {
                    l.draw(&mut image, &cells.tf, cells.unit, quality::SHOWN_BACKGROUND, None);
                }
                // The screenshot is written as `tetvr quality --show` writes its picture.
                let saved = if request.screenshot && scale == 1 {
                    cells.save(picture, &args.output)?;
                    Some(format!("wrote {}", args.output.display()))
                } else {
                    None
                };
                let summary = format!("{} of {} cells have {}", cells.indices.len(), mesh.tet_count(), predicate);
                let rgba = rgba8(&image, quality::SHOWN_BACKGROUND, true);
                let ms = start.elapsed().as_secs_f64() * 1e3;
                let shown = Shown { revision: request.revision, scale, width: camera.width, height: camera.height, rgba, ms, summary, lost_rays: None, range: cells.range, measured: None, saved };
                self.reply(Reply::Shown(Box::new(shown)));
                Ok(())
            })();
            if let Err(e) = result {
                self.reply(Reply::Failed { revision: request.revision, message: format!("{e:#}") });
            }
            let Some(next) = self.next() else { return Ok(Next::Closed) };
            if next.quality.as_ref() != Some(&predicate) {
                return Ok(Next::Scene(Box::new(next)));
            }
            request = next;
        }
    }
}

/// The view's camera, and the one its frame renders with: the same at 1/`scale` of the size per axis
/// (a preview, shown enlarged).
fn frame_cameras(scene: &SceneArgs, bounds: (glam::DVec3, glam::DVec3), scale: u32) -> anyhow::Result<(Camera, Camera)> {
    let camera = scene.camera(bounds)?;
    let mut small = scene.view.clone();
    small.size = (camera.width.div_ceil(scale), camera.height.div_ceil(scale));
    Ok((camera, small.camera(bounds)?))
}

/// The frame against the f64 reference of the same view (the CPU's exact segment integrals).
fn measure(args: &render::Args, scene: &Scene, camera: &Camera, image: &Image) -> anyhow::Result<Measured> {
    let start = Instant::now();
    let mut reference = args.options();
    (reference.integration, reference.method, reference.frames) = (Integration::Reference, Method::Raycast, 1);
    let truth = Renderer::new(scene, &reference, &Backend::Cpu)?.render(camera, &Quiet)?;
    let diff = image.diff(&truth.image)?;
    Ok(Measured { rmse: diff.rmse, max_abs: diff.max_abs, reference_ms: start.elapsed().as_secs_f64() * 1e3 })
}

fn rgba8(image: &Image, background: [f32; 3], srgb: bool) -> Vec<u8> {
    image.to_rgb8(background, srgb).into_iter().flat_map(|[r, g, b]| [r, g, b, 255]).collect()
}
