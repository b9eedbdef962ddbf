//! The window's contents: the controls on the left, the picture in the middle (drag to turn it,
//! right-drag or shift-drag to pan, wheel to dolly), the view's `render` command along the bottom.

use super::script::new_iso;
use super::state::{Method, View};
use super::window::OnScreen;
use crate::cli::quality::Predicate;
use crate::cli::scene::RangeEnd;
use std::sync::Arc;
use tetvr::mesh::quality::METRICS;
use tetvr::optics::context::ContextKind;

/// The control panel's width in points.
pub const WIDTH: f32 = 290.0;

/// Degrees the view turns per point dragged.
const DEGREES_PER_POINT: f64 = 0.4;

/// What the controls asked of the window.
pub enum Command {
    Screenshot,
    Measure,
    PrintFlags,
    /// The camera changed by the mouse: previews until it settles.
    Moved,
}

/// What the status lines report.
pub struct Status<'a> {
    pub label: &'a str,
    pub adapter: &'a str,
    pub on_screen: Option<&'a OnScreen>,
    pub message: &'a str,
    pub frames_per_s: f64,
    /// The frame being rendered: its scale and how long it has taken so far (s).
    pub rendering: Option<(u32, f64)>,
}

/// The quality-mode controls (kept while the mode is off, so that turning it on again restores them).
pub struct QualityEdit {
    on: bool,
    metric: &'static str,
    op: &'static str,
    value: f64,
}

impl Default for QualityEdit {
    fn default() -> Self {
        QualityEdit { on: false, metric: "min_dihedral", op: "<", value: 5.0 }
    }
}

impl QualityEdit {
    fn predicate(&self) -> Option<Predicate> {
        self.on.then_some(Predicate { metric: self.metric, op: self.op, value: self.value })
    }

    /// Show what a script set.
    pub fn follow(&mut self, p: Option<&Predicate>) {
        self.on = p.is_some();
        if let Some(p) = p {
            (self.metric, self.op, self.value) = (p.metric, p.op, p.value);
        }
    }
}

/// egui's own fonts (Ubuntu Light, Hack, its icons) from the font crate.
pub fn install_fonts(ctx: &egui::Context) {
    use egui::{FontData, FontDefinitions, FontFamily};
    let mut fonts = FontDefinitions::empty();
    for (name, data) in [("Ubuntu-Light", epaint_default_fonts::UBUNTU_LIGHT), ("Hack", epaint_default_fonts::HACK_REGULAR), ("egui-icons", epaint_default_fonts::EGUI_ICONS)] {
        fonts.font_data.insert(name.into(), Arc::new(FontData::from_static(data)));
    }
    fonts.families.insert(FontFamily::Proportional, vec!["Ubuntu-Light".into(), "egui-icons".into()]);
    fonts.families.insert(FontFamily::Monospace, vec!["Hack".into(), "Ubuntu-Light".into(), "egui-icons".into()]);
    ctx.set_fonts(fonts);
}

/// Lay out one frame of the window; returns the commands given and whether the picture is being dragged.
pub fn show(ui: &mut egui::Ui, view: &mut View, quality: &mut QualityEdit, status: &Status) -> (Vec<Command>, bool) {
    let mut commands = Vec::new();
    egui::Panel::left("controls").exact_size(WIDTH).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| controls(ui, view, quality, status, &mut commands));
    });
    egui::Panel::bottom("command").show(ui, |ui| {
        let mut line = view.command_line();
        ui.add(egui::TextEdit::multiline(&mut line).desired_rows(2).desired_width(f32::INFINITY).font(egui::TextStyle::Monospace));
    });
    let mut dragging = false;
    egui::CentralPanel::default().show(ui, |ui| dragging = picture(ui, view, status, &mut commands));
    if !ui.ctx().egui_wants_keyboard_input() {
        keys(ui, view, &mut commands);
    }
    (commands, dragging)
}

fn keys(ui: &egui::Ui, view: &mut View, commands: &mut Vec<Command>) {
    use egui::Key;
    let pressed = |k: Key| ui.input(|i| i.key_pressed(k));
    if pressed(Key::R) {
        view.reset_camera();
    }
    if pressed(Key::S) {
        commands.push(Command::Screenshot);
    }
    if pressed(Key::E) {
        commands.push(Command::Measure);
    }
    if pressed(Key::C) {
        commands.push(Command::PrintFlags);
    }
}

/// The picture, fitted to the panel, and the mouse on it. True while it is dragged.
fn picture(ui: &mut egui::Ui, view: &mut View, status: &Status, commands: &mut Vec<Command>) -> bool {
    let Some(on) = status.on_screen else {
        ui.centered_and_justified(|ui| ui.label("rendering the first frame…"));
        return false;
    };
    let (w, h) = (on.shown.width as f32, on.shown.height as f32);
    let pixels_per_point = ui.ctx().pixels_per_point();
    let room = ui.available_size();
    // One image pixel per screen pixel where it fits, smaller where it does not.
    let fit = (room.x / (w / pixels_per_point)).min(room.y / (h / pixels_per_point)).min(1.0);
    let size = egui::vec2(w / pixels_per_point * fit, h / pixels_per_point * fit);
    let response = ui.add(egui::Image::from_texture((on.texture.id(), size)).sense(egui::Sense::click_and_drag()));
    let delta = response.drag_delta();
    let shift = ui.input(|i| i.modifiers.shift);
    // Image pixels per point on screen, for panning.
    let image_px = w / size.x;
    if response.dragged_by(egui::PointerButton::Primary) && !shift {
        view.move_camera(|o| o.rotate(-delta.x as f64 * DEGREES_PER_POINT, delta.y as f64 * DEGREES_PER_POINT));
    } else if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) || response.dragged() && shift {
        view.pan((delta.x * image_px) as f64, (delta.y * image_px) as f64);
    }
    let scroll = if response.hovered() { ui.input(|i| i.smooth_scroll_delta.y) } else { 0.0 };
    if scroll != 0.0 {
        view.dolly(0.998f64.powf(scroll as f64));
    }
    let moving = response.dragged() || scroll != 0.0;
    if moving {
        commands.push(Command::Moved);
    }
    response.dragged()
}

fn heading(ui: &mut egui::Ui, text: &str) {
    ui.add_space(6.0);
    ui.strong(text);
}

fn controls(ui: &mut egui::Ui, view: &mut View, quality: &mut QualityEdit, status: &Status, commands: &mut Vec<Command>) {
    ui.label(status.label);
    frame_status(ui, status);

    heading(ui, "Method");
    let mut method = view.method();
    for (m, text) in [(Method::Raycast, "ray casting"), (Method::ProjectMpvo, "projection, MPVO order"), (Method::ProjectCentroid, "projection, centroid order"), (Method::Reference, "f64 reference")] {
        ui.radio_value(&mut method, m, text);
    }
    view.set_method(method);

    heading(ui, "Backend");
    let why = view.cpu_only();
    let mut backend = view.args().backend.clone();
    ui.add_enabled_ui(why.is_none(), |ui| {
        ui.horizontal(|ui| {
            for b in ["cpu", "gpu", "auto"] {
                ui.radio_value(&mut backend, b.to_string(), b);
            }
        });
    });
    if let Some(why) = why {
        ui.small(format!("on the CPU: {why} runs there only"));
    }
    view.edit(|a| a.backend = backend);

    field_controls(ui, view, status);
    time_controls(ui, view);
    iso_controls(ui, view);

    heading(ui, "Context");
    let mut context = view.args().context();
    ui.horizontal(|ui| {
        for (c, text) in [(ContextKind::None, "none"), (ContextKind::Surface, "surface"), (ContextKind::Outline, "outline")] {
            ui.radio_value(&mut context, c, text);
        }
    });
    view.set_context(context);
    light_controls(ui, view);

    heading(ui, "Quality");
    ui.checkbox(&mut quality.on, "show the cells failing");
    ui.horizontal(|ui| {
        egui::ComboBox::from_id_salt("metric").selected_text(quality.metric).show_ui(ui, |ui| {
            for m in METRICS {
                ui.selectable_value(&mut quality.metric, m.0, m.0);
            }
        });
        egui::ComboBox::from_id_salt("op").width(40.0).selected_text(quality.op).show_ui(ui, |ui| {
            for op in ["<", "<=", ">", ">="] {
                ui.selectable_value(&mut quality.op, op, op);
            }
        });
        ui.add(egui::DragValue::new(&mut quality.value).speed(0.05));
    });
    view.set_quality(quality.predicate());

    heading(ui, "View");
    ui.horizontal(|ui| {
        if ui.button("reset (R)").clicked() {
            view.reset_camera();
        }
        if ui.button("screenshot (S)").clicked() {
            commands.push(Command::Screenshot);
        }
    });
    ui.horizontal(|ui| {
        if ui.button("error vs reference (E)").clicked() {
            commands.push(Command::Measure);
        }
        if ui.button("copy command (C)").clicked() {
            commands.push(Command::PrintFlags);
        }
    });
    let (mut w, mut h) = view.args().scene.view.size;
    ui.horizontal(|ui| {
        ui.label("size");
        ui.add(egui::DragValue::new(&mut w).range(16..=4096));
        ui.label("×");
        ui.add(egui::DragValue::new(&mut h).range(16..=4096));
    });
    view.edit(|a| a.scene.view.size = (w, h));
    ui.add_space(6.0);
    ui.small(format!("window drawn by {}", status.adapter));
}

/// `--shade` and its light: the direction from the view, then ParaView's coefficients.
fn light_controls(ui: &mut egui::Ui, view: &mut View) {
    heading(ui, "Light");
    let mut args = view.args().clone();
    ui.checkbox(&mut args.shade, "shade by the field's gradient");
    ui.add_enabled_ui(args.shade, |ui| {
        let (mut az, mut el) = args.light.unwrap_or((0.0, 0.0));
        ui.add(egui::Slider::new(&mut az, -180.0..=180.0).text("azimuth"));
        ui.add(egui::Slider::new(&mut el, -90.0..=90.0).text("elevation"));
        args.light = (az != 0.0 || el != 0.0).then_some((az, el));
        ui.add(egui::Slider::new(&mut args.ambient, 0.0..=1.0).text("ambient"));
        ui.add(egui::Slider::new(&mut args.diffuse, 0.0..=1.0).text("diffuse"));
        ui.add(egui::Slider::new(&mut args.specular, 0.0..=1.0).text("specular"));
        ui.add(egui::Slider::new(&mut args.shininess, 1.0..=128.0).logarithmic(true).text("shininess"));
        ui.checkbox(&mut args.shadows, "shadows");
        ui.add_enabled(args.shadows, egui::Slider::new(&mut args.light_size, 0.0..=45.0).text("light size°"));
        // The occlusion radius in mesh units, 0 for none; made once per scene, so moving the light
        // afterwards re-runs only the shadows.
        let mut radius = args.ambient_occlusion.unwrap_or(0.0);
        ui.add(egui::Slider::new(&mut radius, 0.0..=0.5 * view.diagonal()).text("ambient occlusion radius"));
        args.ambient_occlusion = (radius > 0.0).then_some(radius);
    });
    args.shadows &= args.shade;
    view.edit(|a| {
        (a.shade, a.light, a.ambient, a.diffuse, a.specular, a.shininess) = (args.shade, args.light, args.ambient, args.diffuse, args.specular, args.shininess);
        (a.shadows, a.light_size) = (args.shadows, if args.shadows { args.light_size } else { 0.0 });
        a.ambient_occlusion = args.ambient_occlusion.filter(|_| args.shade);
    });
}

fn field_controls(ui: &mut egui::Ui, view: &mut View, status: &Status) {
    heading(ui, "Field");
    let current = view.field().map(|f| f.name.clone()).unwrap_or_default();
    let mut chosen = current.clone();
    let names: Vec<String> = view.fields.iter().map(|f| f.name.clone()).collect();
    egui::ComboBox::from_id_salt("field").width(WIDTH - 30.0).selected_text(&chosen).show_ui(ui, |ui| {
        for n in &names {
            ui.selectable_value(&mut chosen, n.clone(), n);
        }
    });
    if chosen != current {
        view.set_field(chosen);
    }
    let mut tf = view.args().scene.tf.clone();
    ui.horizontal(|ui| {
        ui.label("colours");
        egui::ComboBox::from_id_salt("tf").selected_text(&tf).show_ui(ui, |ui| {
            for map in &view.colour_maps {
                ui.selectable_value(&mut tf, map.clone(), map.as_str());
            }
        });
    });
    view.edit(|a| a.scene.tf = tf);
    let Some((lo, hi)) = view.field().map(|f| f.range) else { return };
    // Percentile ends show the values they resolved to in the frame on screen.
    let (mut a, mut b) = match (view.args().scene.range, status.on_screen) {
        (Some((RangeEnd::Value(a), RangeEnd::Value(b))), _) => (a, b),
        (_, Some(on)) if view.quality().is_none() => on.shown.range,
        _ => (lo, hi),
    };
    let speed = ((hi - lo) / 300.0).max(f64::MIN_POSITIVE);
    ui.horizontal(|ui| {
        ui.label("range");
        let changed = ui.add(egui::DragValue::new(&mut a).speed(speed)).changed() | ui.add(egui::DragValue::new(&mut b).speed(speed)).changed();
        if changed && a < b {
            view.edit(|r| r.scene.range = Some((RangeEnd::Value(a), RangeEnd::Value(b))));
        }
    });
    ui.horizontal(|ui| {
        for (text, range) in [("min–max", None), ("p2–p98", Some((2.0, 98.0))), ("p5–p95", Some((5.0, 95.0)))] {
            if ui.button(text).clicked() {
                view.edit(|r| r.scene.range = range.map(|(p, q)| (RangeEnd::Percentile(p), RangeEnd::Percentile(q))));
            }
        }
    });
    let mut log = view.args().scene.scale == "log";
    ui.checkbox(&mut log, "log scale");
    let mut opacity = view.args().scene.max_opacity;
    ui.add(egui::Slider::new(&mut opacity, 0.0..=1.0).text("opacity"));
    view.edit(|r| {
        r.scene.scale = if log { "log" } else { "linear" }.into();
        r.scene.max_opacity = opacity;
    });
}

/// A time series' slider: each step is read as it is chosen (the range follows the step unless fixed).
fn time_controls(ui: &mut egui::Ui, view: &mut View) {
    let steps = view.times.len();
    if steps < 2 {
        return;
    }
    heading(ui, "Time");
    let mut k = view.step();
    let time = view.times.get(k).copied().unwrap_or(0.0);
    ui.add(egui::Slider::new(&mut k, 0..=steps - 1).text(format!("step (t = {})", tetvr::legend::label(time))));
    view.set_step(k);
}

fn iso_controls(ui: &mut egui::Ui, view: &mut View) {
    heading(ui, "Isosurfaces");
    let Some(field) = view.field().cloned() else { return };
    if !field.point {
        let mut on_points = view.args().scene.cell_to_point;
        ui.checkbox(&mut on_points, "cell data to point data").on_hover_text("isosurfaces need a point field: each point takes the volume-weighted mean of the cells around it");
        view.set_cell_to_point(on_points);
        if !on_points {
            return;
        }
    }
    // Under a log scale the field, and so each isovalue, is log10 of the values.
    let (lo, hi) = if view.args().scene.scale == "log" && field.range.0 > 0.0 { (field.range.0.log10(), field.range.1.log10()) } else { field.range };
    let mut isos = view.args().isos.clone();
    let mut remove = None;
    for (i, iso) in isos.iter_mut().enumerate() {
        ui.horizontal(|ui| {
            // Never clamped: a value given outside the field's range (by a flag or a script) stays as given.
            ui.add(egui::Slider::new(&mut iso.value, lo..=hi).clamping(egui::SliderClamping::Never));
            if ui.small_button("remove").clicked() {
                remove = Some(i);
            }
        });
    }
    if let Some(i) = remove {
        isos.remove(i);
    }
    if isos.len() < tetvr::optics::iso_layer::MAX_ISO_LAYERS && ui.button("add").clicked() {
        isos.push(new_iso(lo + 0.5 * (hi - lo), isos.len()));
    }
    // The built-in scene draws its two isosurfaces when none is given: removing the last brings them back.
    if view.args().scene.file.is_some() || !isos.is_empty() || view.args().isos.is_empty() {
        view.edit(|a| a.isos = isos);
    }
}

fn frame_status(ui: &mut egui::Ui, status: &Status) {
    if let Some(on) = status.on_screen {
        let s = &on.shown;
        let resolution = if s.scale == 1 { "full resolution".to_string() } else { format!("preview at 1/{}", s.scale) };
        ui.label(format!("{} × {}, {resolution}", s.width, s.height));
        let rate = if status.frames_per_s > 1.0 { format!(", {:.0} frames/s", status.frames_per_s) } else { String::new() };
        ui.label(format!("{:.1} ms per frame{rate}", s.ms));
        ui.small(&s.summary);
        if let Some(lost) = s.lost_rays {
            ui.label(format!("{lost} lost rays"));
        }
        if let Some(m) = s.measured {
            ui.label(format!("vs f64 reference: RMSE {:.2e}, max {:.2e} ({:.0} ms)", m.rmse, m.max_abs, m.reference_ms));
        }
    }
    if let Some((scale, seconds)) = status.rendering.filter(|r| r.1 > 0.5) {
        ui.label(format!("rendering{} … {seconds:.1} s", if scale > 1 { " a preview" } else { "" }));
    }
    if !status.message.is_empty() {
        ui.colored_label(egui::Color32::from_rgb(200, 120, 40), status.message);
    }
}
