//! A scene: the mesh, the field, its range and scale, the transfer function, the opacity unit, the
//! isosurfaces and the context drawn with the volume. Built once from an `Input` and `SceneOptions`;
//! any number of renderers render it, and its pre-integration tables are built once per size.

use crate::raycast::vertex_light::LightStats;
use super::input::Input;
use super::options::{Compositing, OpacityModel, Scale};
use crate::legend::Legend;
use crate::mesh::piece_boundary::PieceBoundary;
use crate::mesh::order::{MeshOrder, Ordering};
use crate::mesh::quality::{MeshQuality, METRICS};
use crate::optics::context::ContextKind;
use crate::optics::iso_normals::{self, IsoNormals};
use crate::optics::opacity_unit::chord_unit;
use crate::optics::preintegration::TableSize;
use crate::optics::tolerance::ErrorBudget;
use crate::optics::transfer_function::{linear_to_srgb, srgb_to_linear};
use crate::optics::{PreintegrationTable, TransferFunction};
use crate::raycast::IsoLayer;
use crate::{Error, FaceAdjacency, Field, FieldSelection, Result, TetMesh};
use std::sync::{Arc, Mutex};
use web_time::Instant;

/// One end of a field range: a value, or a percentile of the field's values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RangeEnd {
    Value(f64),
    Percentile(f64),
}

impl RangeEnd {
    /// `350` or `p98`.
    pub fn parse(s: &str) -> Result<RangeEnd> {
        let t = s.trim();
        match t.strip_prefix('p') {
            Some(p) => p.parse::<f64>().ok().filter(|p| (0.0..=100.0).contains(p)).map(RangeEnd::Percentile).ok_or_else(|| Error::Usage(format!("'{t}': a percentile is p0 to p100"))),
            None => t.parse::<f64>().ok().filter(|v| v.is_finite()).map(RangeEnd::Value).ok_or_else(|| Error::Usage(format!("'{t}' is not a number or a percentile (p2)"))),
        }
    }

    /// `MIN:MAX`, each end a value or a percentile: `0:350`, `p2:p98`.
    pub fn parse_range(s: &str) -> Result<(RangeEnd, RangeEnd)> {
        let (a, b) = s.split_once(':').ok_or_else(|| Error::Usage("expected MIN:MAX, e.g. 0:350 or p2:p98".into()))?;
        Ok((RangeEnd::parse(a)?, RangeEnd::parse(b)?))
    }
}

/// What a scene is made of, by name: `tetvr render`'s scene options. `Default` is its defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneOptions {
    /// The field [default: the first field of the mesh]; `quality:<metric>` computes a quality metric.
    pub field: Option<String>,
    /// A preset (viridis, cool-warm, grayscale) or a ParaView colour map `.json`.
    pub tf: String,
    /// Opacity at the top of the range (presets, and JSON maps without opacity points).
    pub max_opacity: f64,
    /// The length an opacity refers to [default: from the mesh's mean chord, see `tetvr render --help`].
    pub opacity_unit: Option<f64>,
    /// The span of the transfer function [default: the field's min:max].
    pub range: Option<(RangeEnd, RangeEnd)>,
    pub compositing: Compositing,
    pub opacity_model: OpacityModel,
    /// Render a cell field as a point field (volume-weighted mean of the cells around each point).
    pub cell_to_point: bool,
    pub scale: Scale,
    /// Isosurfaces drawn in the volume [default: none; the default scene's two on the default scene].
    pub isosurfaces: Option<Vec<IsoLayer>>,
    /// Shade isosurfaces with one normal per tet (each facet shows) instead of smoothly from the
    /// vertex gradients (`optics::iso_normals`).
    pub flat_shading: bool,
    /// The boundary drawn as context [default: none; the outline on the default scene].
    pub context: Option<ContextKind>,
    /// How the scene numbers its mesh (`mesh::order`): along a Morton curve where the file's order
    /// is scattered in space (the default), always, or as the file has it.
    pub mesh_order: Ordering,
}

impl Default for SceneOptions {
    fn default() -> Self {
        SceneOptions {
            field: None,
            tf: "viridis".into(),
            max_opacity: 0.6,
            opacity_unit: None,
            range: None,
            compositing: Compositing::Linear,
            opacity_model: OpacityModel::Slab,
            cell_to_point: false,
            scale: Scale::Linear,
            isosurfaces: None,
            flat_shading: false,
            context: None,
            mesh_order: Ordering::Auto,
        }
    }
}

impl SceneOptions {
    /// The metric of a `quality:<metric>` field.
    fn quality_metric(&self) -> Option<&str> {
        self.field.as_deref().and_then(|f| f.strip_prefix("quality:"))
    }

    /// The fields a reader needs to load for these options (a quality metric is computed, not read).
    pub fn fields_to_read(&self) -> FieldSelection {
        match (&self.field, self.quality_metric()) {
            (Some(_), Some(_)) => FieldSelection::None,
            (Some(f), None) => FieldSelection::Names(vec![f.clone()]),
            (None, _) => FieldSelection::All,
        }
    }

    /// The opacity unit given, checked; None for the default (from the mesh).
    pub fn given_opacity_unit(&self) -> Result<Option<f64>> {
        match self.opacity_unit {
            Some(unit) if !(unit > 0.0 && unit.is_finite()) => Err(Error::Usage(format!("opacity unit {unit}: give a positive length"))),
            unit => Ok(unit),
        }
    }

    /// The transfer function over `range` with opacity unit 1, under the opacity model: what the
    /// default opacity unit is computed from (`optics::opacity_unit`).
    pub fn transfer_function_per_unit_one(&self, range: (f64, f64)) -> Result<TransferFunction> {
        Ok(self.opacity_model(transfer_function(&self.tf, range, self.max_opacity, 1.0)?, 1.0))
    }

    /// `tf` (built with opacity unit `unit`) under the opacity model.
    fn opacity_model(&self, tf: TransferFunction, unit: f64) -> TransferFunction {
        match self.opacity_model {
            OpacityModel::Vtk => tf.in_vtk_opacity_model(unit),
            OpacityModel::Slab => tf,
        }
    }
}

/// Pre-integration tables by what they were built to (a size, or a tolerance's bits), with their
/// build times.
type Tables = Mutex<Vec<((TableFor, bool), Arc<PreintegrationTable>, f64)>>;

/// The vertex gradients smooth isosurfaces are shaded by, built on first use.
type VertexGradients = std::sync::OnceLock<Arc<Vec<[f32; 3]>>>;

/// Ambient occlusion passes by what they were made for (`Scene::occlusion`), with their stats.
type Occlusions = Mutex<Vec<((u64, u64, String), Arc<Vec<f32>>, LightStats)>>;

#[derive(Debug, Clone, Copy, PartialEq)]
enum TableFor {
    Size(TableSize),
    Tolerance(u64),
}

/// A scene ready to render.
#[derive(Debug)]
pub struct Scene {
    /// The mesh, with the fields the options derived added to it, numbered as `order` says.
    pub input: Input,
    /// Where the scene renumbered its mesh (`SceneOptions::mesh_order`): the file's index of each
    /// tet and point, to give users the file's numbering; None in the file's order.
    pub order: Option<Arc<MeshOrder>>,
    /// Milliseconds the renumbering took (0 without).
    pub order_ms: f64,
    /// The field rendered (its log10 on a log scale, its point version with cell to point).
    pub field: String,
    /// The transfer function's span, on the render's scale (log10 of the field when `log`).
    pub range: (f64, f64),
    pub log: bool,
    /// The length a transfer-function opacity refers to (world units).
    pub opacity_unit: f64,
    pub tf: TransferFunction,
    /// The isosurfaces drawn in the volume (linear colours; display-space colours are made by the renderer).
    pub isosurfaces: Vec<IsoLayer>,
    pub context: ContextKind,
    pub options: SceneOptions,
    /// The face adjacency, where the default opacity unit needed it or the caller gave it:
    /// renderers share it instead of building their own. In the scene's numbering (`order`).
    pub adjacency: Option<Arc<FaceAdjacency>>,
    /// The longest edge of the mesh: the pre-integration table's longest length.
    pub longest_edge: f64,
    /// The diagonal of the whole mesh's bounds (a distributed scene's, not its piece's).
    pub diagonal: f64,
    /// Where the mesh is one rank's piece of a distributed mesh: its interfaces and feature edges.
    pub piece: Option<Arc<PieceBoundary>>,
    /// Pre-integration tables built so far, by size, with their build times.
    tables: Arc<Tables>,
    /// Ambient occlusion made so far (the same for every view and light).
    occlusions: Arc<Occlusions>,
    /// The field's vertex gradients, once smooth isosurfaces asked for them.
    vertex_gradients: Arc<VertexGradients>,
}

/// What a scene's mesh and options resolve to before any picture: `Scene::new` finds these on its
/// mesh, a distributed scene over every rank's piece (`distributed::scene`).
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub field: String,
    pub log: bool,
    pub range: (f64, f64),
    pub opacity_unit: f64,
    pub longest_edge: f64,
    pub diagonal: f64,
}

impl Scene {
    /// The scene `options` describe on `input`.
    ///
    /// ```
    /// use tetvr::mesh::generate::{structured_grid, GridSplit};
    /// use tetvr::render::{Input, Scene, SceneOptions};
    /// let mesh = structured_grid([4, 4, 4], GridSplit::Five, |p| p.x as f32);
    /// let scene = Scene::new(Input::from_mesh(mesh, "grid"), &SceneOptions::default()).unwrap();
    /// assert_eq!(scene.field, "f");
    /// assert_eq!(scene.range, (-1.0, 1.0));
    /// ```
    pub fn new(input: Input, options: &SceneOptions) -> Result<Scene> {
        Scene::with_adjacency(input, options, None)
    }

    /// The same, with the mesh's face adjacency where the caller has built it (the default opacity
    /// unit needs it; else it is built here).
    pub fn with_adjacency(mut input: Input, options: &SceneOptions, adjacency: Option<Arc<FaceAdjacency>>) -> Result<Scene> {
        let (field, log) = derive_fields(&mut input, options)?;
        if let Some(given) = &adjacency {
            given.check_fits(&input.mesh)?;
        }
        let start = Instant::now();
        let (order, adjacency) = renumber(&mut input, options.mesh_order, adjacency);
        let order_ms = start.elapsed().as_secs_f64() * 1e3;
        let mesh = &input.mesh;
        let range = resolve_range(options.range, mesh.field(&field)?, log)?;
        let (opacity_unit, adjacency) = match options.given_opacity_unit()? {
            Some(unit) => (unit, adjacency),
            None => {
                let adjacency = match adjacency {
                    Some(a) => a,
                    None => Arc::new(FaceAdjacency::build(mesh)?),
                };
                let bounds = mesh.bounds();
                let unit = chord_unit(mesh, &adjacency, mesh.field(&field)?, &options.transfer_function_per_unit_one(range)?).unwrap_or((bounds.1 - bounds.0).length() / 20.0);
                (unit, Some(adjacency))
            }
        };
        let longest_edge = mesh.longest_edge();
        let (lo, hi) = mesh.bounds();
        let resolved = Resolved { field, log, range, opacity_unit, longest_edge, diagonal: (hi - lo).length() };
        Ok(Scene { order, order_ms, ..Scene::from_resolved(input, options, resolved, adjacency, None)? })
    }

    /// The scene from what its mesh and options resolve to (`Resolved`): what a distributed scene
    /// builds on each rank from values found over all ranks, with its piece's boundary. The mesh
    /// keeps its numbering: a piece's interfaces and feature edges are by its points' indices.
    pub fn from_resolved(input: Input, options: &SceneOptions, resolved: Resolved, adjacency: Option<Arc<FaceAdjacency>>, piece: Option<Arc<PieceBoundary>>) -> Result<Scene> {
        let Resolved { field, log, range, opacity_unit, longest_edge, diagonal } = resolved;
        let tf = options.opacity_model(transfer_function(&options.tf, range, options.max_opacity, opacity_unit)?, opacity_unit);
        let tf = if options.compositing == Compositing::Display { tf.in_display_space() } else { tf };
        let (isosurfaces, context) = layers(&input, range, options);
        Ok(Scene { input, order: None, order_ms: 0.0, field, range, log, opacity_unit, tf, isosurfaces, context, options: options.clone(), adjacency, longest_edge, diagonal, piece, tables: Arc::default(), occlusions: Arc::default(), vertex_gradients: Arc::default() })
    }

    /// The same scene with the isosurfaces and context `isosurfaces` and `context` ask for (None:
    /// the defaults), sharing its tables: they depend on the field and the transfer function alone.
    pub fn with_layers(&self, isosurfaces: Option<Vec<IsoLayer>>, context: Option<ContextKind>) -> Scene {
        let options = SceneOptions { isosurfaces, context, ..self.options.clone() };
        let (isosurfaces, context) = layers(&self.input, self.range, &options);
        Scene {
            input: self.input.clone(),
            order: self.order.clone(),
            field: self.field.clone(),
            tf: self.tf.clone(),
            isosurfaces,
            context,
            options,
            adjacency: self.adjacency.clone(),
            piece: self.piece.clone(),
            tables: self.tables.clone(),
            occlusions: self.occlusions.clone(),
            vertex_gradients: self.vertex_gradients.clone(),
            ..*self
        }
    }

    /// The same scene under another transfer function (its tables are built anew).
    pub fn with_transfer_function(&self, tf: TransferFunction) -> Scene {
        Scene {
            input: self.input.clone(),
            order: self.order.clone(),
            field: self.field.clone(),
            tf,
            isosurfaces: self.isosurfaces.clone(),
            options: self.options.clone(),
            adjacency: self.adjacency.clone(),
            piece: self.piece.clone(),
            tables: Arc::default(),
            occlusions: Arc::default(),
            vertex_gradients: self.vertex_gradients.clone(),
            ..*self
        }
    }

    pub fn mesh(&self) -> &TetMesh {
        &self.input.mesh
    }

    /// The adjacency as the file numbers the mesh, where the scene kept that numbering: what a
    /// caller holding the file's mesh may reuse (a renumbered scene's is of its own mesh).
    pub fn file_adjacency(&self) -> Option<Arc<FaceAdjacency>> {
        self.order.is_none().then(|| self.adjacency.clone()).flatten()
    }

    /// Colours are interpolated, blended and written as given (`Compositing::Display`).
    pub fn display_space(&self) -> bool {
        self.options.compositing == Compositing::Display
    }

    /// The pre-integration table of this size, or with None the smallest that keeps `tolerance`
    /// (`ErrorBudget`), and the milliseconds its build took; built on first use and kept, so
    /// renderers of one scene share it.
    pub fn table(&self, size: Option<TableSize>, tolerance: f64) -> Result<(Arc<PreintegrationTable>, f64)> {
        self.table_lit(size, tolerance, false)
    }

    /// `table`, with the light's weights (`PreintegrationTable::with_light_weights`) where `lit`:
    /// what shadows and ambient occlusion render with.
    pub fn table_lit(&self, size: Option<TableSize>, tolerance: f64, lit: bool) -> Result<(Arc<PreintegrationTable>, f64)> {
        let key = (size.map_or(TableFor::Tolerance(tolerance.to_bits()), TableFor::Size), lit);
        let mut tables = self.tables.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((_, table, ms)) = tables.iter().find(|t| t.0 == key) {
            return Ok((table.clone(), *ms));
        }
        let start = Instant::now();
        let table = match size {
            Some(size) => PreintegrationTable::build(&self.tf, self.range, self.longest_edge, size)?,
            None => {
                let budget = ErrorBudget::of(tolerance)?;
                PreintegrationTable::build_within(&self.tf, self.range, self.longest_edge, budget.scalar_miss, budget.length_miss)?
            }
        };
        let table = Arc::new(if lit { table.with_light_weights(&self.tf) } else { table });
        let ms = start.elapsed().as_secs_f64() * 1e3;
        tables.push((key, table.clone(), ms));
        Ok((table, ms))
    }

    /// The ambient occlusion within `radius`, its rays stopping at opacity `stop`, by `made_by`
    /// (the backend and integration): made by `make` on first use and kept (it depends on the field and the transfer
    /// function alone, so a renderer built anew for another light or method reuses it).
    pub fn occlusion(&self, radius: f64, stop: f64, made_by: String, make: impl FnOnce() -> Result<(Vec<f32>, LightStats)>) -> Result<(Arc<Vec<f32>>, LightStats)> {
        let key = (radius.to_bits(), stop.to_bits(), made_by);
        let mut made = self.occlusions.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((_, ambient, stats)) = made.iter().find(|m| m.0 == key) {
            return Ok((ambient.clone(), stats.clone()));
        }
        let (ambient, stats) = make()?;
        let ambient = Arc::new(ambient);
        made.push((key, ambient.clone(), stats.clone()));
        Ok((ambient, stats))
    }

    /// How the scene's isosurfaces are shaded: smooth from the vertex gradients (built on first use
    /// and kept), or flat with `flat_shading`, without isosurfaces, or on a cell field.
    pub fn iso_normals(&self) -> Result<IsoNormals> {
        self.iso_normals_with(|_| Ok(()))
    }

    /// `iso_normals`, where the vertex gradients' sums are first completed by `add_shared` (a
    /// distributed scene adds each interface vertex's over the ranks sharing it: collective).
    pub fn iso_normals_with(&self, add_shared: impl FnOnce(&mut [[f64; 4]]) -> Result<()>) -> Result<IsoNormals> {
        let values = self.mesh().field(&self.field)?;
        if self.options.flat_shading || self.isosurfaces.is_empty() || values.association == crate::Association::Cell {
            return Ok(IsoNormals::Flat);
        }
        if let Some(g) = self.vertex_gradients.get() {
            return Ok(IsoNormals::Smooth(g.clone()));
        }
        let mut sums = iso_normals::gradient_sums(self.mesh(), &values.values);
        add_shared(&mut sums)?;
        Ok(IsoNormals::Smooth(self.vertex_gradients.get_or_init(|| Arc::new(iso_normals::vertex_gradients(&sums))).clone()))
    }

    /// The colour legend of this scene, as a PNG shows it.
    pub fn legend(&self) -> Legend {
        Legend::new(&self.field, self.range, self.log)
    }

    /// The background colour output composites over: `background` (linear) as the compositing
    /// space has it.
    pub fn background(&self, background: [f32; 3]) -> [f32; 3] {
        if self.display_space() { background.map(|c| linear_to_srgb(c as f64) as f32) } else { background }
    }

    /// The range in the field's own units (the range ends on a log scale are log10).
    pub fn range_in_field_units(&self) -> (f64, f64) {
        if self.log { (10f64.powf(self.range.0), 10f64.powf(self.range.1)) } else { self.range }
    }
}

/// Renumber `input`'s mesh as `ordering` says, with `adjacency` (the file's, where the caller built
/// it) renumbered alike; the order, or None in the file's.
fn renumber(input: &mut Input, ordering: Ordering, adjacency: Option<Arc<FaceAdjacency>>) -> (Option<Arc<MeshOrder>>, Option<Arc<FaceAdjacency>>) {
    if !ordering.renumbers(&input.mesh) {
        return (None, adjacency);
    }
    let order = MeshOrder::morton(&input.mesh);
    input.mesh = Arc::new(order.renumber(&input.mesh));
    let adjacency = adjacency.map(|a| Arc::new(order.adjacency(&a)));
    (Some(Arc::new(order)), adjacency)
}

/// Add the fields `options` derive to `input`'s mesh (a quality metric, the field on points, its
/// log10); the name of the field rendered and whether it is on a log scale.
pub fn derive_fields(input: &mut Input, options: &SceneOptions) -> Result<(String, bool)> {
    derive_fields_with(input, options, &|mesh, field| Ok(mesh.cell_to_point(field)))
}

/// The same, with `to_points` making a cell field's point version (a distributed mesh's adds each
/// shared point's sums over the ranks).
pub fn derive_fields_with(input: &mut Input, options: &SceneOptions, to_points: &dyn Fn(&TetMesh, &Field) -> Result<Field>) -> Result<(String, bool)> {
    if let Some(name) = options.quality_metric() {
        let field = MeshQuality::compute(&input.mesh).field(name).ok_or_else(|| {
            let names: Vec<String> = METRICS.iter().map(|m| format!("quality:{}", m.0)).collect();
            Error::Usage(format!("--field quality:{name}: no such metric; the quality fields are {}", names.join(", ")))
        })?;
        Arc::make_mut(&mut input.mesh).add_field(field)?;
    }
    let field = match &options.field {
        Some(f) => f.clone(),
        None => input.mesh.fields().first().map(|f| f.name.clone()).ok_or_else(|| Error::Usage(format!("{}: the mesh has no fields to render", input.label)))?,
    };
    if options.cell_to_point {
        let on_points = to_points(&input.mesh, input.mesh.field(&field)?)?;
        Arc::make_mut(&mut input.mesh).add_field(on_points)?;
    }
    let log = options.scale == Scale::Log;
    if log {
        let logged = input.mesh.field(&field)?.log10()?;
        Arc::make_mut(&mut input.mesh).add_field(logged)?;
    }
    Ok((field, log))
}

/// The isosurfaces and context `options` ask for on `input` (its default scene has two isosurfaces
/// at 66% and 42% of `range` and the outline; other meshes none).
fn layers(input: &Input, range: (f64, f64), options: &SceneOptions) -> (Vec<IsoLayer>, ContextKind) {
    let isosurfaces = match &options.isosurfaces {
        Some(isos) => isos.clone(),
        None if input.default_scene => default_scene_isosurfaces(range),
        None => Vec::new(),
    };
    (isosurfaces, options.context.unwrap_or(default_context(input.default_scene)))
}

/// The context drawn where none is asked for: the outline on the default scene, none on a mesh.
pub fn default_context(default_scene: bool) -> ContextKind {
    if default_scene { ContextKind::Outline } else { ContextKind::None }
}

/// The range `range` asks for on `field` (already on the render's scale; `log`: values are given in
/// the field's units and taken to log10).
pub(crate) fn resolve_range(range: Option<(RangeEnd, RangeEnd)>, field: &Field, log: bool) -> Result<(f64, f64)> {
    let (lo, hi) = field.range();
    resolve_range_with(range, (lo as f64, hi as f64), log, |p| Ok(field.percentile(p).unwrap_or(0.0) as f64))
}

/// The same for a field whose min and max are `min_max` and whose percentiles `percentile` finds
/// (a distributed field's, over every rank).
pub fn resolve_range_with(range: Option<(RangeEnd, RangeEnd)>, min_max: (f64, f64), log: bool, mut percentile: impl FnMut(f64) -> Result<f64>) -> Result<(f64, f64)> {
    let Some((a, b)) = range else { return Ok(min_max) };
    let mut at = |e: RangeEnd| -> Result<f64> {
        match e {
            RangeEnd::Percentile(p) => percentile(p),
            RangeEnd::Value(v) if log && v <= 0.0 => Err(Error::Usage(format!("--range {v}: a log scale needs positive range ends"))),
            RangeEnd::Value(v) if log => Ok(v.log10()),
            RangeEnd::Value(v) => Ok(v),
        }
    };
    let (lo, hi) = (at(a)?, at(b)?);
    if lo > hi {
        return Err(Error::Usage(format!("--range: the minimum ({lo}) is above the maximum ({hi}){}", if log { " (log10)" } else { "" })));
    }
    Ok((lo, hi))
}

/// A transfer function by name: a ParaView colour map file when it ends in .json, else a preset.
pub fn transfer_function(spec: &str, range: (f64, f64), max_opacity: f64, unit: f64) -> Result<TransferFunction> {
    if spec.ends_with(".json") {
        TransferFunction::from_paraview_json(std::path::Path::new(spec), range, max_opacity, unit)
    } else {
        TransferFunction::preset(spec, range, max_opacity, unit)
    }
}

/// The built-in default scene shows what tetvr does at a glance: the volume with two isosurfaces of
/// the wavelet field inside it, an opaque orange core and a translucent blue shell.
pub fn default_scene_isosurfaces((lo, hi): (f64, f64)) -> Vec<IsoLayer> {
    let at = |f: f64| lo + f * (hi - lo);
    [(at(0.66), "orange", 1.0), (at(0.42), "#3366ff", 0.35)]
        .map(|(value, colour, opacity)| parse_iso(&format!("{value}:{colour}:{opacity}")).expect("valid colours"))
        .to_vec()
}

/// Context kinds by name.
const CONTEXTS: [(&str, ContextKind); 3] = [("none", ContextKind::None), ("surface", ContextKind::Surface), ("outline", ContextKind::Outline)];

/// `none`, `surface` or `outline`.
pub fn parse_context(s: &str) -> Result<ContextKind> {
    CONTEXTS.iter().find(|c| c.0 == s).map(|c| c.1).ok_or_else(|| Error::Usage(format!("'{s}': use none, surface or outline")))
}

/// The name `parse_context` reads back as `kind`.
pub fn context_name(kind: ContextKind) -> &'static str {
    CONTEXTS.iter().find(|c| c.1 == kind).map(|c| c.0).expect("every kind has a name")
}

/// The colours an isosurface knows by name (sRGB).
pub const ISO_COLOURS: [(&str, [f64; 3]); 7] = [
    ("white", [1.0, 1.0, 1.0]),
    ("gray", [0.6, 0.6, 0.6]),
    ("red", [0.85, 0.15, 0.1]),
    ("green", [0.2, 0.7, 0.25]),
    ("blue", [0.15, 0.35, 0.9]),
    ("orange", [1.0, 0.55, 0.1]),
    ("yellow", [0.95, 0.85, 0.2]),
];

/// An isosurface colour: `#rrggbb` or a name of `ISO_COLOURS` (grey too), as linear RGB.
pub fn parse_colour(colour: &str) -> Result<[f64; 3]> {
    let srgb = match colour.trim() {
        hex if hex.starts_with('#') && hex.len() == 7 => {
            let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map(|b| b as f64 / 255.0).map_err(|_| Error::Usage(format!("bad colour '{hex}'")));
            [byte(1)?, byte(3)?, byte(5)?]
        }
        name => match ISO_COLOURS.iter().find(|c| c.0 == name || (name == "grey" && c.0 == "gray")) {
            Some(c) => c.1,
            None => return Err(Error::Usage(format!("unknown colour '{name}': use #rrggbb or white, gray, red, green, blue, orange, yellow"))),
        },
    };
    Ok(srgb.map(srgb_to_linear))
}

/// An isosurface as `VALUE[:COLOUR[:OPACITY]]` (`--iso`): colour `#rrggbb` or a name (default a light
/// grey), opacity 0..1 (default 1).
pub fn parse_iso(s: &str) -> Result<IsoLayer> {
    let mut parts = s.splitn(3, ':');
    let value: f64 = parts.next().unwrap_or("").trim().parse().ok().filter(|v: &f64| v.is_finite()).ok_or_else(|| Error::Usage(format!("'{s}': the isovalue must be a number")))?;
    let color = match parts.next().map(str::trim) {
        None | Some("") => DEFAULT_ISO_COLOUR.map(srgb_to_linear),
        Some(colour) => parse_colour(colour)?,
    };
    let opacity = match parts.next() {
        None => 1.0,
        Some(o) => iso_opacity(o.trim().parse().unwrap_or(f64::NAN)).map_err(|_| Error::Usage(format!("'{o}': opacity must be in 0..1")))?,
    };
    Ok(IsoLayer { value, color, opacity })
}

/// An isosurface's opacity, refused outside 0..1.
pub fn iso_opacity(opacity: f64) -> Result<f64> {
    if (0.0..=1.0).contains(&opacity) { Ok(opacity) } else { Err(Error::Usage(format!("isosurface opacity {opacity}: give 0..1"))) }
}

/// An isosurface's colour where none is given (sRGB): a light grey.
pub const DEFAULT_ISO_COLOUR: [f64; 3] = [0.9, 0.9, 0.9];

/// The `VALUE:COLOUR:OPACITY` that `parse_iso` reads back as `iso`: a named colour by its name (its
/// sRGB values are not all multiples of 1/255), none for the default, else #rrggbb.
pub fn iso_spec(iso: &IsoLayer) -> String {
    let default = (DEFAULT_ISO_COLOUR.map(srgb_to_linear) == iso.color).then(String::new);
    let named = default.or_else(|| ISO_COLOURS.iter().find(|c| c.1.map(srgb_to_linear) == iso.color).map(|c| c.0.to_string()));
    let colour = named.unwrap_or_else(|| iso.color.iter().fold("#".to_string(), |hex, &c| hex + &format!("{:02x}", (linear_to_srgb(c).clamp(0.0, 1.0) * 255.0).round() as u8)));
    format!("{}:{colour}:{}", iso.value, iso.opacity)
}
