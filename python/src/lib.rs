//! `tetvr._tetvr`: the compiled core of the Python package. It converts numpy arrays and Python
//! values into the library's types and calls `tetvr::render`, the pipeline the CLI and the window
//! take; it holds no rendering logic of its own. The Pythonic layer is `tetvr/__init__.py`.

use numpy::ndarray::{ArrayView2, ArrayView3};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;
use tetvr::image::Image;
use tetvr::iso::IsoSurface;
use tetvr::mesh::build::build;
use tetvr::mesh::raw_mesh::{point_index, tuples_to_scalar, RawField, RawMesh};
use tetvr::mesh::quality::{MeshQuality, METRICS};
use tetvr::optics::preintegration::TableSize;
use tetvr::optics::transfer_function::srgb_to_linear;
use tetvr::progress::Progress;
use tetvr::project::{Interpolation, VisibilitySort};
use tetvr::raycast::EmptySpaceMode;
use tetvr::render::animation::{self, Motion};
use tetvr::render::scene::{parse_context, parse_iso};
use tetvr::render::{
    isosurface, Backend, BackendChoice, CameraSpec, Compositing, Frame, Input, Integration, IsoOptions, Method, OpacityModel, RangeEnd, RenderOptions, Renderer, Scale, Scene,
    SceneOptions,
};
use tetvr::{Association, FaceAdjacency, FieldSelection};

pyo3::create_exception!(_tetvr, Error, PyException, "A mesh, a file or an option tetvr cannot use; the message names it.");

/// The library's error as `tetvr.Error` (a cancelled render never reaches Python: the
/// KeyboardInterrupt that cancelled it is raised instead).
fn error(e: tetvr::Error) -> PyErr {
    Error::new_err(e.to_string())
}

fn usage(message: impl Into<String>) -> PyErr {
    Error::new_err(message.into())
}

/// A `Progress` that cancels once Ctrl-C was seen.
struct Interruptible<'a>(&'a AtomicBool);

impl Progress for Interruptible<'_> {
    fn advance(&self, _: u64) {}
    fn cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Run `work` without the GIL on a thread of its own while this thread watches for Ctrl-C: a
/// signal cancels the work (the renderer skips its remaining tiles) and raises KeyboardInterrupt
/// once it has stopped, leaving the interpreter usable.
fn interruptible<T: Send>(py: Python<'_>, work: impl FnOnce(&dyn Progress) -> tetvr::Result<T> + Send) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    let (result, interrupted) = py.detach(|| {
        std::thread::scope(|scope| {
            let (done, finished) = std::sync::mpsc::channel();
            let cancel = &cancel;
            let worker = scope.spawn(move || {
                let out = work(&Interruptible(cancel));
                let _ = done.send(());
                out
            });
            let mut interrupted = None;
            while finished.recv_timeout(Duration::from_millis(50)).is_err() && !worker.is_finished() {
                if interrupted.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        cancel.store(true, Ordering::Relaxed);
                        interrupted = Some(e);
                    }
                }
            }
            (worker.join(), interrupted)
        })
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    match result {
        Ok(out) => out.map_err(error),
        Err(panic) => Err(usage(format!("tetvr: internal error: {}", panic.downcast_ref::<&str>().copied().or(panic.downcast_ref::<String>().map(String::as_str)).unwrap_or("a panic")))),
    }
}

/// The backend `choice` names, opened once per process: a GPU device and its compiled shaders are
/// kept for every later render, and so is `auto`'s choice of the CPU where only a software driver
/// opens. Returns it with the line saying which was chosen, where not plain.
fn opened_backend(choice: BackendChoice, cpu_only: Option<&str>) -> tetvr::Result<(&'static Backend, Option<String>)> {
    static CPU: Backend = Backend::Cpu;
    static GPU: OnceLock<(Backend, Option<String>)> = OnceLock::new();
    static AUTO_ON_CPU: OnceLock<Option<String>> = OnceLock::new();
    let hardware = |b: &Backend| matches!(b, Backend::Gpu(g) if !g.is_software());
    match (choice, cpu_only) {
        (BackendChoice::Cpu, _) => Ok((&CPU, None)),
        // A GPU is refused for what runs on the CPU only; `auto` says why it runs there.
        (_, Some(_)) => Backend::choose(choice, cpu_only).map(|c| (&CPU, c.note)),
        (BackendChoice::Auto, None) => {
            if let Some(note) = AUTO_ON_CPU.get() {
                return Ok((&CPU, note.clone()));
            }
            if let Some((gpu, note)) = GPU.get().filter(|(b, _)| hardware(b)) {
                return Ok((gpu, note.clone()));
            }
            let chosen = Backend::choose(choice, None)?;
            if !chosen.backend.is_gpu() {
                return Ok((&CPU, AUTO_ON_CPU.get_or_init(|| chosen.note).clone()));
            }
            let (gpu, note) = GPU.get_or_init(|| (chosen.backend, chosen.note));
            Ok((gpu, note.clone()))
        }
        (BackendChoice::Gpu, None) => {
            if let Some((gpu, note)) = GPU.get() {
                return Ok((gpu, note.clone()));
            }
            let chosen = Backend::choose(choice, None)?;
            let (gpu, note) = GPU.get_or_init(|| (chosen.backend, chosen.note));
            Ok((gpu, note.clone()))
        }
    }
}

/// A tetrahedral mesh and its fields, shared (never copied) by every render of it.
#[pyclass(module = "tetvr._tetvr", frozen)]
struct Mesh {
    input: Input,
    /// Built by the first render that needs it, kept for the next.
    adjacency: OnceLock<Arc<FaceAdjacency>>,
    /// The last scene rendered, with its options: a render with the same scene options (another
    /// camera, method or backend) reuses it and its pre-integration tables.
    scene: std::sync::Mutex<Option<(SceneOptions, Arc<Scene>)>>,
}

impl Mesh {
    fn of(input: Input) -> Mesh {
        Mesh { input, adjacency: OnceLock::new(), scene: std::sync::Mutex::new(None) }
    }

    /// The scene `options` describe, the last one again where the options are the same.
    fn scene(&self, options: &SceneOptions, adjacency: Option<Arc<FaceAdjacency>>) -> tetvr::Result<Arc<Scene>> {
        let last = self.scene.lock().unwrap_or_else(|poisoned| poisoned.into_inner()).clone();
        if let Some((_, scene)) = last.filter(|(o, _)| o == options) {
            return Ok(scene);
        }
        let scene = Arc::new(Scene::with_adjacency(self.input.clone(), options, adjacency)?);
        *self.scene.lock().unwrap_or_else(|poisoned| poisoned.into_inner()) = Some((options.clone(), scene.clone()));
        Ok(scene)
    }

    /// The face adjacency where these options need it: the opacity unit's mean chord, ray casting,
    /// projection's exact order.
    fn adjacency_for(&self, scene: &SceneOptions, options: &RenderOptions) -> PyResult<Option<Arc<FaceAdjacency>>> {
        let needed = scene.opacity_unit.is_none() || options.method == Method::Raycast || options.sort == VisibilitySort::Mpvo;
        needed.then(|| self.adjacency().map_err(error)).transpose()
    }

    fn adjacency(&self) -> tetvr::Result<Arc<FaceAdjacency>> {
        if let Some(a) = self.adjacency.get() {
            return Ok(a.clone());
        }
        let built = Arc::new(FaceAdjacency::build(&self.input.mesh)?);
        Ok(self.adjacency.get_or_init(|| built).clone())
    }
}

/// `tetvr.load`: any format the CLI reads, with the CLI's reading options.
#[pyfunction]
#[pyo3(signature = (path, fields=None, time=None, step=None, displacement_scale=1.0, cell_data=false, base=None, solution=None))]
#[allow(clippy::too_many_arguments)]
fn load(py: Python<'_>, path: PathBuf, fields: Option<Vec<String>>, time: Option<f64>, step: Option<usize>, displacement_scale: f64, cell_data: bool, base: Option<String>, solution: Option<String>) -> PyResult<Mesh> {
    let selection = fields.map_or(FieldSelection::All, FieldSelection::Names);
    let step = match (time, step) {
        (Some(_), Some(_)) => return Err(usage("give time or step, not both")),
        (Some(t), None) => tetvr::io::TimeStep::Time(t),
        (None, Some(n)) => tetvr::io::TimeStep::Index(n),
        (None, None) => tetvr::io::TimeStep::First,
    };
    if !displacement_scale.is_finite() {
        return Err(usage(format!("displacement_scale {displacement_scale} is not a finite number")));
    }
    let options = tetvr::io::ReadOptions { step, displacement_scale, foam_cell_data: cell_data, base, solution };
    let input = py.detach(|| Input::load(&path, &selection, options)).map_err(error)?;
    Ok(Mesh::of(input))
}

/// `tetvr animate --series`: every step of the time series at `path` rendered with `args` into the
/// movie at `output` at `fps`, each step read with the reading options given (and only the fields the
/// picture needs). Returns what recording took (JSON) and the backend's line.
#[pyfunction]
#[pyo3(signature = (path, args, output, fps, displacement_scale, cell_data, base, solution))]
#[allow(clippy::too_many_arguments)]
fn animate_series(py: Python<'_>, path: PathBuf, args: &RenderArgs, output: PathBuf, fps: f64, displacement_scale: f64, cell_data: bool, base: Option<String>, solution: Option<String>) -> PyResult<(String, Option<String>)> {
    if !displacement_scale.is_finite() {
        return Err(usage(format!("displacement_scale {displacement_scale} is not a finite number")));
    }
    let read = tetvr::io::ReadOptions { step: tetvr::io::TimeStep::First, displacement_scale, foam_cell_data: cell_data, base, solution };
    let (scene_options, options) = (args.scene.clone(), RenderOptions { frames: 1, ..args.render.clone() });
    interruptible(py, move |progress| {
        let times: Vec<f64> = tetvr::io::time_steps(&path)?.into_iter().map(|s| s.time).collect();
        let load = |k: usize| Input::load(&path, &scene_options.fields_to_read(), tetvr::io::ReadOptions { step: tetvr::io::TimeStep::Index(k), ..read.clone() });
        let (backend, note) = opened_backend(options.backend, options.cpu_only())?;
        let frames = u32::try_from(times.len()).unwrap_or(u32::MAX);
        let recording = animation::record(&output, &options, frames, fps, |sink| animation::animate_series(&load, &times, &scene_options, &options, backend, progress, sink))?;
        Ok((serde_json::to_string(&recording).expect("a recording serialises"), note))
    })
}

/// The CLI's built-in default scene (`tetvr render` with no file).
#[pyfunction]
fn default_scene(py: Python<'_>) -> Mesh {
    Mesh::of(py.detach(Input::default_scene))
}

/// One field's values as the readers keep them: one float per tuple (a vector's magnitude).
fn raw_field(name: String, association: Association, values: &PyReadonlyArray2<'_, f64>) -> PyResult<RawField> {
    let [tuples, components] = [values.shape()[0], values.shape()[1]];
    let flat = values.as_slice().map_err(|_| usage(format!("field '{name}': the array must be C-contiguous")))?;
    if let Some(i) = flat.iter().position(|v| !v.is_finite()) {
        return Err(usage(format!("field '{name}': value {} of tuple {} is not finite", flat[i], i / components.max(1))));
    }
    let _ = tuples;
    Ok(RawField { name, association, components, values: tuples_to_scalar(flat.iter().copied(), components) })
}

#[pymethods]
impl Mesh {
    /// Build from VTK-style arrays (the Python layer has made them contiguous and typed): points
    /// (N, 3) float64; cells as a flat connectivity with offsets (M + 1) and VTK cell types (M),
    /// split into tets exactly as the file readers split them; fields (n, components) float64.
    #[staticmethod]
    #[pyo3(signature = (points, connectivity, offsets, cell_types, point_data, cell_data, label))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        py: Python<'_>,
        points: PyReadonlyArray2<'_, f64>,
        connectivity: PyReadonlyArray1<'_, i64>,
        offsets: PyReadonlyArray1<'_, i64>,
        cell_types: PyReadonlyArray1<'_, u8>,
        point_data: Vec<(String, PyReadonlyArray2<'_, f64>)>,
        cell_data: Vec<(String, PyReadonlyArray2<'_, f64>)>,
        label: String,
    ) -> PyResult<Mesh> {
        let contiguous = |what: &str| usage(format!("{what}: the array must be C-contiguous"));
        if points.shape()[1] != 3 {
            return Err(usage(format!("points: expected shape (N, 3), got {:?}", points.shape())));
        }
        let flat = points.as_slice().map_err(|_| contiguous("points"))?;
        let (connectivity, offsets, types) = (connectivity.as_slice().map_err(|_| contiguous("cells"))?, offsets.as_slice().map_err(|_| contiguous("offsets"))?, cell_types.as_slice().map_err(|_| contiguous("cell_types"))?);
        if offsets.len() != types.len() + 1 || offsets.first() != Some(&0) || offsets.last().copied() != Some(connectivity.len() as i64) || offsets.windows(2).any(|w| w[1] < w[0]) {
            return Err(usage(format!("cells: {} offsets do not delimit {} cells in {} indices", offsets.len(), types.len(), connectivity.len())));
        }
        if let Some(i) = connectivity.iter().position(|&v| v < 0) {
            let cell = offsets.partition_point(|&o| o <= i as i64) - 1;
            return Err(usage(format!("cell {cell}: point index {} is negative", connectivity[i])));
        }
        let mut raw = RawMesh {
            points: flat.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
            cell_types: types.to_vec(),
            cell_offsets: offsets.iter().map(|&o| tetvr::mesh::raw_mesh::offset(o as usize)).collect(),
            connectivity: connectivity.iter().map(|&v| point_index(v as u64)).collect(),
            ..Default::default()
        };
        for (association, data) in [(Association::Point, point_data), (Association::Cell, cell_data)] {
            for (name, values) in data {
                raw.available_fields.push((name.clone(), association));
                raw.fields.push(raw_field(name, association, &values)?);
            }
        }
        let mesh = py.detach(|| build(raw)).map_err(error)?;
        Ok(Mesh::of(Input::from_mesh(mesh, label)))
    }

    #[getter]
    fn label(&self) -> &str {
        &self.input.label
    }

    #[getter]
    fn point_count(&self) -> usize {
        self.input.mesh.point_count()
    }

    #[getter]
    fn tet_count(&self) -> usize {
        self.input.mesh.tet_count()
    }

    /// ((xmin, ymin, zmin), (xmax, ymax, zmax)).
    #[getter]
    fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let (lo, hi) = self.input.mesh.bounds();
        (lo.to_array(), hi.to_array())
    }

    /// Warnings and repairs made while building the mesh, one line each.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        let report = self.input.mesh.report();
        let mut lines = report.warnings.clone();
        if report.inverted_fixed > 0 {
            lines.push(format!("{} tets were given with negative orientation and reoriented", report.inverted_fixed));
        }
        lines
    }

    /// World coordinates (N, 3) float64: a copy (the mesh keeps float32 offsets from its centre).
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let origin = self.input.mesh.origin();
        let world: Vec<f64> = self.input.mesh.positions().iter().flat_map(|p| (origin + glam_dvec3(p)).to_array()).collect();
        PyArray1::from_vec(py, world).reshape([self.input.mesh.point_count(), 3])
    }

    /// The tets (M, 4) uint32, positively oriented: a read-only view of the mesh's own array.
    fn tets<'py>(slf: Bound<'py, Self>) -> Bound<'py, PyArray2<u32>> {
        let this = slf.get();
        let flat: &[u32] = bytemuck::cast_slice(this.input.mesh.tets());
        let view = ArrayView2::from_shape((this.input.mesh.tet_count(), 4), flat).expect("4 per tet");
        // SAFETY: the array borrows the mesh's memory and keeps `slf` (which owns it, immutably) alive.
        unsafe { PyArray2::borrow_from_array(&view, slf.clone().into_any()) }
    }

    /// (name, "point" or "cell", components in the source) for each field.
    fn field_info(&self) -> Vec<(String, String, usize)> {
        self.input.mesh.fields().iter().map(|f| (f.name.clone(), f.association.to_string(), f.components)).collect()
    }

    /// A field's values, float32, one per point or tet: a read-only view of the mesh's own array.
    fn field<'py>(slf: Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let this = slf.get();
        let field = this.input.mesh.field(name).map_err(error)?;
        let view = numpy::ndarray::ArrayView1::from(field.values.as_slice());
        // SAFETY: as for `tets`.
        Ok(unsafe { PyArray1::borrow_from_array(&view, slf.clone().into_any()) })
    }

    /// Per-tet quality metrics (float64 each), named as the `quality:*` fields are.
    fn quality<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let quality = py.detach(|| MeshQuality::compute(&self.input.mesh));
        let out = PyDict::new(py);
        for (name, metric) in METRICS {
            let values: Vec<f64> = quality.per_tet.iter().map(metric).collect();
            out.set_item(name, PyArray1::from_vec(py, values))?;
        }
        Ok(out)
    }

    /// Render with `args` (`render_options`); returns the frame and the line saying which backend
    /// was chosen, where the choice was not plain.
    fn render(&self, py: Python<'_>, args: &RenderArgs) -> PyResult<(RenderedFrame, Option<String>)> {
        let (scene_options, options) = (args.scene.clone(), args.render.clone());
        let adjacency = self.adjacency_for(&scene_options, &options)?;
        interruptible(py, move |progress| {
            let start = std::time::Instant::now();
            let scene = self.scene(&scene_options, adjacency)?;
            let (backend, note) = opened_backend(options.backend, options.cpu_only())?;
            let renderer = Renderer::new(&scene, &options, backend)?;
            let frame = renderer.render(&renderer.camera()?, progress)?;
            Ok((RenderedFrame { frame, library_ms: start.elapsed().as_secs_f64() * 1e3 }, note))
        })
    }

    /// `tetvr animate` of this mesh with `args`: an orbit of `orbit` degrees or a sweep of one
    /// isosurface over `iso_sweep`, `frames` frames at `fps` into the movie at `output` (MP4, animated
    /// PNG or a `%04d` PNG sequence). Returns what recording took (JSON) and the backend's line.
    #[pyo3(signature = (args, output, orbit, iso_sweep, frames, fps))]
    #[allow(clippy::too_many_arguments)]
    fn animate(&self, py: Python<'_>, args: &RenderArgs, output: PathBuf, orbit: Option<f64>, iso_sweep: Option<(f64, f64)>, frames: u32, fps: f64) -> PyResult<(String, Option<String>)> {
        let motion = match (orbit, iso_sweep) {
            (Some(degrees), None) => Motion::Orbit { degrees, frames },
            (None, Some((from, to))) => Motion::IsoSweep { from, to, frames },
            _ => return Err(usage("give one motion: orbit=DEGREES or iso_sweep=(FROM, TO)")),
        };
        // `frames` counts the movie's frames here, not timing repeats.
        let (scene_options, options) = (args.scene.clone(), RenderOptions { frames: 1, ..args.render.clone() });
        let adjacency = self.adjacency_for(&scene_options, &options)?;
        interruptible(py, move |progress| {
            let scene = self.scene(&scene_options, adjacency)?;
            let (backend, note) = opened_backend(options.backend, options.cpu_only())?;
            let recording = animation::record(&output, &options, motion.frames(), fps, |sink| animation::animate(&scene, &options, backend, &motion, progress, sink))?;
            Ok((serde_json::to_string(&recording).expect("a recording serialises"), note))
        })
    }

    /// Marching Tetrahedra at `values` of point field `field` (vertices keyed by the field's
    /// values), as `tetvr iso` extracts them.
    #[pyo3(signature = (field, values, backend="cpu", index=false, colour_by=None))]
    fn isosurface(&self, py: Python<'_>, field: String, values: Vec<f32>, backend: &str, index: bool, colour_by: Option<String>) -> PyResult<(Surface, Option<String>)> {
        let choice = BackendChoice::parse(backend).map_err(|e| usage(format!("backend {e}")))?;
        let options = IsoOptions { index, repeat: 1, colour_by };
        let mesh = self.input.mesh.clone();
        options.fields(&mesh, &field).map_err(error)?;
        interruptible(py, move |_| {
            let (opened, note) = opened_backend(choice, options.cpu_only(values.len()))?;
            let (surface, stats) = isosurface(&mesh, &field, &values, &options, opened)?;
            let stats = serde_json::to_string(&stats).expect("statistics serialise");
            Ok((Surface { surface, origin: mesh.origin().to_array(), colour_by: options.colour_by, stats }, note))
        })
    }
}

/// `tetvr render`'s options (the Python layer documents them), checked, for `Mesh.render` and
/// `Mesh.animate`.
#[pyfunction]
#[pyo3(signature = (field, method, backend, size, position, focal_point, view_up, view_angle, azimuth, elevation, zoom, ortho, tf, range, scale, opacity, opacity_unit, iso, flat_shading, context, sort, interpolation, compositing, opacity_model, cell_to_point, tolerance, preint, samples, reference, early_termination, background, legend, font_size, frames, gpu_table, shade, ambient, diffuse, specular, shininess, light, shadows, light_size, ambient_occlusion, empty_space))]
#[allow(clippy::too_many_arguments)]
fn render_options(
    field: Option<String>,
    method: &str,
    backend: &str,
    size: (u32, u32),
    position: Option<[f64; 3]>,
    focal_point: Option<[f64; 3]>,
    view_up: Option<[f64; 3]>,
    view_angle: f64,
    azimuth: f64,
    elevation: f64,
    zoom: f64,
    ortho: bool,
    tf: String,
    range: Option<String>,
    scale: &str,
    opacity: f64,
    opacity_unit: Option<f64>,
    iso: Option<Vec<String>>,
    flat_shading: bool,
    context: Option<String>,
    sort: &str,
    interpolation: &str,
    compositing: &str,
    opacity_model: &str,
    cell_to_point: bool,
    tolerance: f64,
    preint: Option<(usize, usize, usize)>,
    samples: Option<u32>,
    reference: bool,
    early_termination: Option<f64>,
    background: [f64; 3],
    legend: bool,
    font_size: Option<f32>,
    frames: u32,
    gpu_table: String,
    shade: bool,
    ambient: f64,
    diffuse: f64,
    specular: f64,
    shininess: f64,
    light: (f64, f64),
    shadows: bool,
    light_size: f64,
    ambient_occlusion: f64,
    empty_space: &str,
) -> PyResult<RenderArgs> {
    let scene_options = SceneOptions {
        field,
        tf,
        max_opacity: opacity,
        opacity_unit,
        range: range.map(|r| RangeEnd::parse_range(&r)).transpose().map_err(error)?,
        compositing: Compositing::parse(compositing).map_err(|e| usage(format!("compositing {e}")))?,
        opacity_model: OpacityModel::parse(opacity_model).map_err(|e| usage(format!("opacity_model {e}")))?,
        cell_to_point,
        scale: Scale::parse(scale).map_err(|e| usage(format!("scale {e}")))?,
        isosurfaces: iso.map(|specs| specs.iter().map(|s| parse_iso(s)).collect::<tetvr::Result<Vec<_>>>()).transpose().map_err(error)?,
        flat_shading,
        context: context.map(|c| parse_context(&c)).transpose().map_err(error)?,
        ..SceneOptions::default()
    };
    if (shadows || light_size != 0.0 || ambient_occlusion != 0.0) && !shade {
        return Err(usage("shadows, light_size and ambient_occlusion light what shade=True lights: add shade=True"));
    }
    if preint.is_some_and(|p| p.0 != p.1) {
        return Err(usage("preint: the two scalar axes must have the same size"));
    }
    if !background.iter().all(|c| (0.0..=1.0).contains(c)) {
        return Err(usage(format!("background {background:?}: each of R, G, B in 0..1 (sRGB)")));
    }
    let integration = match (reference, samples) {
        (true, Some(_)) => return Err(usage("give reference=True or samples, not both")),
        (true, None) => Integration::Reference,
        (false, Some(n)) => Integration::Samples(n),
        (false, None) => Integration::Table(preint.map(|p| TableSize { scalar: p.0, length: p.2 })),
    };
    let options = RenderOptions {
        method: Method::parse(method).map_err(|e| usage(format!("method {e}")))?,
        sort: match sort {
            "mpvo" => VisibilitySort::Mpvo,
            "centroid" => VisibilitySort::Centroid,
            other => return Err(usage(format!("sort '{other}': use mpvo, centroid"))),
        },
        interpolation: match interpolation {
            "perspective" => Interpolation::Perspective,
            "linear" => Interpolation::Linear,
            other => return Err(usage(format!("interpolation '{other}': use perspective, linear"))),
        },
        backend: BackendChoice::parse(backend).map_err(|e| usage(format!("backend {e}")))?,
        gpu_table,
        integration,
        tolerance,
        early_termination,
        frames,
        camera: CameraSpec { size, azimuth, elevation, view_angle, position: position.map(glam_vec), focal_point: focal_point.map(glam_vec), view_up: view_up.map(glam_vec), zoom, ortho },
        background: background.map(|c| srgb_to_linear(c) as f32),
        legend,
        font_size,
        shade: shade.then_some(tetvr::optics::shading::Lighting { ambient, diffuse, specular, shininess, light, shadows, light_size, ambient_occlusion }),
        empty_space: EmptySpaceMode::parse(empty_space).map_err(|e| usage(format!("empty_space {e}")))?,
    };
    Ok(RenderArgs { scene: scene_options, render: options })
}

/// Checked render options (`render_options`).
#[pyclass(module = "tetvr._tetvr", frozen)]
struct RenderArgs {
    scene: SceneOptions,
    render: RenderOptions,
}

fn glam_vec(v: [f64; 3]) -> glam::DVec3 {
    glam::DVec3::from_array(v)
}

fn glam_dvec3(p: &[f32; 3]) -> glam::DVec3 {
    glam::DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// A rendered frame: the picture, its statistics, and how `tetvr render` would write it.
#[pyclass(module = "tetvr._tetvr", name = "Frame", frozen)]
struct RenderedFrame {
    frame: Frame,
    /// Wall milliseconds in the library for this call: scene, renderer and render, without the
    /// Python layer's conversions (what `benches/python.py` measures the overhead against).
    library_ms: f64,
}

#[pymethods]
impl RenderedFrame {
    /// (H, W, 4) float32: linear RGB premultiplied by alpha (display values with display
    /// compositing), no legend. A read-only view of the frame's own pixels.
    fn linear<'py>(slf: Bound<'py, Self>) -> Bound<'py, PyArray3<f32>> {
        let this = slf.get();
        let image = &this.frame.image;
        let flat: &[f32] = bytemuck::cast_slice(&image.pixels);
        let view = ArrayView3::from_shape((image.height as usize, image.width as usize, 4), flat).expect("4 per pixel");
        // SAFETY: as for `Mesh.tets`.
        unsafe { PyArray3::borrow_from_array(&view, slf.clone().into_any()) }
    }

    /// (H, W, 4) uint8: the PNG's pixels (sRGB over the background), with the legend if asked.
    fn rgba8<'py>(&self, py: Python<'py>, legend: bool) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let image = &self.frame.image;
        PyArray1::from_vec(py, self.frame.rgba8(legend)).reshape([image.height as usize, image.width as usize, 4])
    }

    /// The statistics, as the JSON `tetvr render --stats` writes.
    fn stats_json(&self) -> String {
        serde_json::to_string(&self.frame.stats).expect("statistics serialise")
    }

    #[getter]
    fn summary(&self) -> &str {
        &self.frame.summary
    }

    #[getter]
    fn library_ms(&self) -> f64 {
        self.library_ms
    }

    /// Write as `tetvr render -o PATH` does: PNG with the legend, or EXR.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let mut frame = self.frame.clone();
        py.detach(|| frame.save(&path)).map_err(error)
    }

    /// The PNG `save` writes, as bytes.
    fn png<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        let bytes = self.frame.png().map_err(error)?;
        Ok(pyo3::types::PyBytes::new(py, &bytes))
    }
}

/// An extracted isosurface.
#[pyclass(module = "tetvr._tetvr", frozen)]
struct Surface {
    surface: IsoSurface,
    origin: [f64; 3],
    colour_by: Option<String>,
    stats: String,
}

#[pymethods]
impl Surface {
    /// (V, 3) float64 world coordinates (a copy: the surface keeps float32 offsets).
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let o = self.origin;
        let world: Vec<f64> = self.surface.positions.iter().flat_map(|p| [o[0] + p[0] as f64, o[1] + p[1] as f64, o[2] + p[2] as f64]).collect();
        PyArray1::from_vec(py, world).reshape([self.surface.positions.len(), 3])
    }

    /// (T, 3) uint32 vertex indices, counter-clockwise seen from outside (toward lower values).
    fn triangles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        let flat: Vec<u32> = self.surface.triangles.iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([self.surface.triangles.len(), 3])
    }

    /// (V, 3) float32 unit normals from the field's gradient.
    fn normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let flat: Vec<f32> = self.surface.normals.iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([self.surface.normals.len(), 3])
    }

    /// (T,) uint32: which isovalue each triangle belongs to (an index into the values given).
    fn surface_of<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_vec(py, self.surface.surface_of.clone())
    }

    /// The `colour_by` field's value at each vertex, if one was asked for.
    fn colour_values<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f32>>> {
        self.surface.colour_values.clone().map(|v| PyArray1::from_vec(py, v))
    }

    fn stats_json(&self) -> &str {
        &self.stats
    }

    /// Write as `tetvr iso -o PATH` does: .ply, .obj or .stl.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        let origin = glam_vec(self.origin);
        tetvr::iso::export::write_surface(&path, &self.surface, origin, self.colour_by.as_deref()).map_err(error)
    }
}

fn image_of(array: &PyReadonlyArray3<'_, f32>, what: &str) -> PyResult<Image> {
    let shape = array.shape();
    if shape[2] != 4 {
        return Err(usage(format!("{what}: expected an (H, W, 4) float32 array, got shape {shape:?}")));
    }
    let flat = array.as_slice().map_err(|_| usage(format!("{what}: the array must be C-contiguous")))?;
    Ok(Image { width: shape[1] as u32, height: shape[0] as u32, pixels: bytemuck::cast_slice(flat).to_vec() })
}

/// RMSE, the largest absolute difference and where it is ((x, y)), and PSNR of two linear images.
#[pyfunction]
fn diff<'py>(py: Python<'py>, a: PyReadonlyArray3<'_, f32>, b: PyReadonlyArray3<'_, f32>) -> PyResult<Bound<'py, PyDict>> {
    let d = image_of(&a, "a")?.diff(&image_of(&b, "b")?).map_err(error)?;
    let out = PyDict::new(py);
    out.set_item("rmse", d.rmse)?;
    out.set_item("max_abs", d.max_abs)?;
    out.set_item("max_at", d.max_at)?;
    out.set_item("psnr_db", d.psnr_db)?;
    Ok(out)
}

/// An image file as (H, W, 4) float32 linear RGBA (`.exr` as written, `.png` decoded from sRGB).
#[pyfunction]
fn read_image<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let image = Image::load(&path).map_err(error)?;
    let flat: Vec<f32> = image.pixels.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat).reshape([image.height as usize, image.width as usize, 4])
}

/// A camera in VTK's terms: position, focal point, view up, view angle.
type VtkCamera = ([f64; 3], [f64; 3], [f64; 3], f64);

/// The camera `tetvr render --azimuth A --elevation E --view-angle V --size WxH` frames a mesh
/// with these bounds by: (position, focal point, view up, view angle).
#[pyfunction]
#[pyo3(signature = (bounds, azimuth, elevation, view_angle, size, zoom))]
fn framing(bounds: ([f64; 3], [f64; 3]), azimuth: f64, elevation: f64, view_angle: f64, size: (u32, u32), zoom: f64) -> PyResult<VtkCamera> {
    let spec = CameraSpec { size, azimuth, elevation, view_angle, zoom, ..Default::default() };
    let camera = spec.camera((glam_vec(bounds.0), glam_vec(bounds.1))).map_err(error)?;
    let c = tetvr::render::CameraStats::of(&camera);
    Ok((c.position, c.focal_point, c.view_up, c.view_angle.unwrap_or(view_angle)))
}

#[pymodule]
fn _tetvr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add_class::<Mesh>()?;
    m.add_class::<RenderedFrame>()?;
    m.add_class::<RenderArgs>()?;
    m.add_function(wrap_pyfunction!(render_options, m)?)?;
    m.add_class::<Surface>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(default_scene, m)?)?;
    m.add_function(wrap_pyfunction!(animate_series, m)?)?;
    m.add_function(wrap_pyfunction!(diff, m)?)?;
    m.add_function(wrap_pyfunction!(read_image, m)?)?;
    m.add_function(wrap_pyfunction!(framing, m)?)?;
    Ok(())
}
