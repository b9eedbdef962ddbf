//! The `tetvr render` command that remakes a picture, from the library's own options: written into
//! every PNG tetvr saves (a tEXt chunk, with the version and no date, so one view gives the same
//! bytes), whichever front end rendered it, and printed by `tetvr info picture.png`. Only what differs
//! from render's defaults is written, each value in a form that parses back to itself (floats in
//! Rust's shortest round-trip form); timing repeats, the output path and the statistics file are
//! left out (they change no pixel).

use super::scene::{context_name, iso_spec};
use super::{Input, Integration, RangeEnd, RenderOptions, SceneOptions};
use crate::io::TimeStep;
use crate::optics::shading::Lighting;
use crate::optics::transfer_function::linear_to_srgb;
use crate::project::{Interpolation, VisibilitySort};

/// The PNG tEXt keyword of the command.
pub const COMMAND_KEYWORD: &str = "tetvr:command";
pub use crate::image::{software, SOFTWARE_KEYWORD};

/// The command's words (`tetvr`, `render`, the file, then the flags), or None for a mesh made in
/// code, which no command reads.
pub fn render_command(input: &Input, scene: &SceneOptions, options: &RenderOptions) -> Option<Vec<String>> {
    if input.source.is_none() && !input.default_scene {
        return None;
    }
    Some(["tetvr".to_string(), "render".to_string()].into_iter().chain(flags(input.source.as_ref(), scene, options)).collect())
}

/// `render`'s arguments for these options: the file read (and how), the scene's flags, the render's.
pub fn flags(source: Option<&(std::path::PathBuf, crate::io::ReadOptions)>, scene: &SceneOptions, options: &RenderOptions) -> Vec<String> {
    let mut words = Vec::new();
    if let Some((path, read)) = source {
        words.push(path.display().to_string());
        words.extend(read_flags(read));
    }
    words.extend(scene_flags(scene));
    words.extend(render_flags(options));
    words
}

/// The words joined as one POSIX shell line (each quoted where it must be).
pub fn shell_line(words: &[String]) -> String {
    words.iter().map(|w| quote(w)).collect::<Vec<_>>().join(" ")
}

/// `word` as one POSIX shell word: as it is where that is safe, else in single quotes.
pub fn quote(word: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "-_=.,:/+%@#".contains(c);
    if !word.is_empty() && word.chars().all(safe) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

fn flag(name: &str, value: impl std::fmt::Display) -> String {
    format!("--{name}={value}")
}

fn read_flags(read: &crate::io::ReadOptions) -> Vec<String> {
    let d = crate::io::ReadOptions::default();
    let mut out = Vec::new();
    match read.step {
        TimeStep::First => {}
        TimeStep::Time(t) => out.push(flag("time", t)),
        TimeStep::Index(n) => out.push(flag("step", n)),
    }
    if read.displacement_scale == 0.0 {
        out.push("--no-displacements".into());
    } else if read.displacement_scale != d.displacement_scale {
        out.push(flag("displacement-scale", read.displacement_scale));
    }
    if read.foam_cell_data {
        out.push("--cell-data".into());
    }
    out.extend(read.base.iter().map(|b| flag("base", b)));
    out.extend(read.solution.iter().map(|s| flag("solution", s)));
    out
}

fn scene_flags(s: &SceneOptions) -> Vec<String> {
    let d = SceneOptions::default();
    let mut out = Vec::new();
    out.extend(s.field.iter().map(|f| flag("field", f)));
    if s.tf != d.tf {
        out.push(flag("tf", &s.tf));
    }
    if s.max_opacity != d.max_opacity {
        out.push(flag("max-opacity", s.max_opacity));
    }
    out.extend(s.opacity_unit.map(|u| flag("opacity-unit", u)));
    if let Some((lo, hi)) = s.range {
        let end = |e: RangeEnd| match e {
            RangeEnd::Value(v) => v.to_string(),
            RangeEnd::Percentile(p) => format!("p{p}"),
        };
        out.push(flag("range", format!("{}:{}", end(lo), end(hi))));
    }
    for (name, value, default) in [("compositing", s.compositing.name(), d.compositing.name()), ("opacity-model", s.opacity_model.name(), d.opacity_model.name()), ("scale", s.scale.name(), d.scale.name())] {
        if value != default {
            out.push(flag(name, value));
        }
    }
    if s.cell_to_point {
        out.push("--cell-to-point".into());
    }
    for iso in s.isosurfaces.iter().flatten() {
        out.push(flag("iso", iso_spec(iso)));
    }
    if s.flat_shading {
        out.push("--flat-shading".into());
    }
    out.extend(s.context.map(|c| flag("context", context_name(c))));
    if s.mesh_order != d.mesh_order {
        out.push(flag("mesh-order", s.mesh_order.name()));
    }
    out
}

fn render_flags(o: &RenderOptions) -> Vec<String> {
    let d = RenderOptions::default();
    let mut out = Vec::new();
    if o.method != d.method {
        out.push(flag("method", o.method.name()));
    }
    if o.sort != d.sort {
        out.push(flag("sort", if o.sort == VisibilitySort::Centroid { "centroid" } else { "mpvo" }));
    }
    if o.interpolation != d.interpolation {
        out.push(flag("interpolation", if o.interpolation == Interpolation::Linear { "linear" } else { "perspective" }));
    }
    if o.backend != d.backend {
        out.push(flag("backend", o.backend.name()));
    }
    if o.gpu_table != d.gpu_table {
        out.push(flag("gpu-table", &o.gpu_table));
    }
    if o.empty_space != d.empty_space {
        out.push(flag("empty-space", o.empty_space.name()));
    }
    match o.integration {
        Integration::Reference => out.push("--reference".into()),
        Integration::Samples(n) => out.push(flag("samples", n)),
        Integration::Table(Some(size)) => out.push(flag("preint", format!("{0}x{0}x{1}", size.scalar, size.length))),
        Integration::Table(None) => {}
    }
    if o.tolerance != d.tolerance {
        out.push(flag("tolerance", o.tolerance));
    }
    out.extend(o.early_termination.map(|e| flag("early-termination", e)));
    out.extend(camera_flags(&o.camera));
    if o.background != d.background {
        out.push(flag("background", o.background.map(|c| linear_to_srgb(c as f64).to_string()).join(",")));
    }
    if !o.legend {
        out.push("--no-legend".into());
    }
    out.extend(o.font_size.map(|s| flag("font-size", s)));
    if let Some(l) = &o.shade {
        out.extend(light_flags(l));
    }
    out
}

/// The camera and size flags that differ from the defaults.
pub fn camera_flags(c: &super::CameraSpec) -> Vec<String> {
    let d = super::CameraSpec::default();
    let mut out = Vec::new();
    if c.size != d.size {
        out.push(flag("size", format!("{}x{}", c.size.0, c.size.1)));
    }
    for (name, value, default) in [("azimuth", c.azimuth, d.azimuth), ("elevation", c.elevation, d.elevation), ("fov", c.view_angle, d.view_angle), ("zoom", c.zoom, d.zoom)] {
        if value != default {
            out.push(flag(name, value));
        }
    }
    for (name, v) in [("position", c.position), ("focal-point", c.focal_point), ("view-up", c.view_up)] {
        out.extend(v.map(|v| flag(name, format!("{},{},{}", v.x, v.y, v.z))));
    }
    if c.ortho {
        out.push("--ortho".into());
    }
    out
}

fn light_flags(l: &Lighting) -> Vec<String> {
    let d = Lighting::default();
    let mut out = vec!["--shade".to_string()];
    for (name, value, default) in [("ambient", l.ambient, d.ambient), ("diffuse", l.diffuse, d.diffuse), ("specular", l.specular, d.specular), ("shininess", l.shininess, d.shininess)] {
        if value != default {
            out.push(flag(name, value));
        }
    }
    if l.light != d.light {
        out.push(flag("light", format!("{},{}", l.light.0, l.light.1)));
    }
    if l.shadows {
        out.push("--shadows".into());
    }
    if l.light_size != d.light_size {
        out.push(flag("light-size", l.light_size));
    }
    if l.ambient_occlusion != d.ambient_occlusion {
        out.push(flag("ambient-occlusion", l.ambient_occlusion));
    }
    out
}
