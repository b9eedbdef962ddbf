//! The view as `tetvr render` flags: what the window prints, so that any view can be rendered again in
//! batch. Only flags that differ from render's defaults are written, each in a form that parses back to
//! the same value (floats in Rust's shortest round-trip form).

use crate::cli::render;
use crate::cli::scene::{CameraArgs, RangeEnd};
use clap::Parser;
use tetvr::optics::transfer_function::linear_to_srgb;

#[derive(Parser)]
#[command(name = "render")]
struct RenderCommand {
    #[command(flatten)]
    args: render::Args,
}

/// `tetvr render`'s options with no flags given (parsed once: every request's keys compare with them).
pub fn defaults() -> render::Args {
    static DEFAULTS: std::sync::OnceLock<render::Args> = std::sync::OnceLock::new();
    DEFAULTS.get_or_init(|| RenderCommand::try_parse_from(["render"]).expect("render's defaults parse").args).clone()
}

/// Parse `flags` as `tetvr render` would.
#[cfg(test)]
pub fn parse<S: AsRef<str>>(flags: &[S]) -> Result<render::Args, clap::Error> {
    RenderCommand::try_parse_from(std::iter::once("render").chain(flags.iter().map(AsRef::as_ref))).map(|c| c.args)
}

/// The flags that give `args` (those that differ from render's defaults), one argument each.
pub fn flags(args: &render::Args) -> Vec<String> {
    let d = defaults();
    let (s, ds) = (&args.scene, &d.scene);
    let mut out = Vec::new();
    let mut push = |name: &str, value: String| out.push(format!("--{name}={value}"));
    if let Some(t) = s.steps.time {
        push("time", t.to_string());
    }
    if let Some(n) = s.steps.step {
        push("step", n.to_string());
    }
    if let Some(f) = &s.field {
        push("field", f.clone());
    }
    if s.tf != ds.tf {
        push("tf", s.tf.clone());
    }
    if s.max_opacity != ds.max_opacity {
        push("max-opacity", s.max_opacity.to_string());
    }
    if let Some(u) = s.opacity_unit {
        push("opacity-unit", u.to_string());
    }
    if let Some((lo, hi)) = s.range {
        let end = |e: RangeEnd| match e {
            RangeEnd::Value(v) => v.to_string(),
            RangeEnd::Percentile(p) => format!("p{p}"),
        };
        push("range", format!("{}:{}", end(lo), end(hi)));
    }
    for (name, value, default) in [
        ("compositing", &s.compositing, &ds.compositing),
        ("opacity-model", &s.opacity_model, &ds.opacity_model),
        ("scale", &s.scale, &ds.scale),
        ("method", &args.method, &d.method),
        ("sort", &args.sort, &d.sort),
        ("interpolation", &args.interpolation, &d.interpolation),
        ("backend", &args.backend, &d.backend),
        ("gpu-table", &args.gpu_table, &d.gpu_table),
    ] {
        if value != default {
            push(name, value.clone());
        }
    }
    if args.frames != d.frames {
        push("frames", args.frames.to_string());
    }
    if args.tolerance != d.tolerance {
        push("tolerance", args.tolerance.to_string());
    }
    if let Some(p) = args.preint {
        push("preint", format!("{0}x{0}x{1}", p.scalar, p.length));
    }
    if let Some(n) = args.samples {
        push("samples", n.to_string());
    }
    if let Some(e) = args.early_termination {
        push("early-termination", e.to_string());
    }
    if args.background != d.background {
        push("background", args.background.map(|c| linear_to_srgb(c as f64).to_string()).join(","));
    }
    for iso in &args.isos {
        push("iso", tetvr::render::scene::iso_spec(iso));
    }
    if let Some(c) = args.context {
        push("context", tetvr::render::scene::context_name(c).to_string());
    }
    for (name, value, default) in [("ambient", args.ambient, d.ambient), ("diffuse", args.diffuse, d.diffuse), ("specular", args.specular, d.specular), ("shininess", args.shininess, d.shininess), ("light-size", args.light_size, d.light_size)] {
        if value != default {
            push(name, value.to_string());
        }
    }
    if let Some((az, el)) = args.light {
        push("light", format!("{az},{el}"));
    }
    if let Some(r) = args.ambient_occlusion {
        push("ambient-occlusion", r.to_string());
    }
    if args.output != d.output {
        push("output", args.output.display().to_string());
    }
    if let Some(p) = &args.stats {
        push("stats", p.display().to_string());
    }
    if let Some(size) = args.font_size {
        push("font-size", size.to_string());
    }
    let mut all: Vec<String> = s.file.iter().map(|f| f.display().to_string()).collect();
    all.extend(out);
    all.extend(camera_flags(&s.view));
    if args.reference {
        all.push("--reference".into());
    }
    if args.shade {
        all.push("--shade".into());
    }
    if args.shadows {
        all.push("--shadows".into());
    }
    if s.cell_to_point {
        all.push("--cell-to-point".into());
    }
    if args.no_legend {
        all.push("--no-legend".into());
    }
    all
}

/// The camera and size flags of `view` that differ from the defaults (`render`'s, `quality`'s, `view`'s).
pub fn camera_flags(view: &CameraArgs) -> Vec<String> {
    let d = defaults().scene.view;
    let mut out = Vec::new();
    let mut push = |name: &str, value: String| out.push(format!("--{name}={value}"));
    if view.size != d.size {
        push("size", format!("{}x{}", view.size.0, view.size.1));
    }
    for (name, value, default) in [("azimuth", view.azimuth, d.azimuth), ("elevation", view.elevation, d.elevation), ("fov", view.fov, d.fov), ("zoom", view.zoom, d.zoom)] {
        if value != default {
            push(name, value.to_string());
        }
    }
    for (name, v) in [("position", view.position), ("focal-point", view.focal_point), ("view-up", view.view_up)] {
        if let Some(v) = v {
            push(name, format!("{},{},{}", v.x, v.y, v.z));
        }
    }
    if view.ortho {
        out.push("--ortho".into());
    }
    out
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

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(given: &[&str]) {
        let args = parse(given).unwrap_or_else(|e| panic!("{given:?}: {e}"));
        let written = flags(&args);
        let again = parse(&written).unwrap_or_else(|e| panic!("{written:?}: {e}"));
        assert_eq!(again, args, "{given:?} written as {written:?}");
    }

    #[test]
    fn every_flag_the_view_sets_parses_back_to_the_same_options() {
        round_trip(&[]);
        round_trip(&["mesh.vtu", "--field", "p", "--tf", "cool-warm", "--max-opacity", "0.35", "--size", "320x200"]);
        round_trip(&["a b.vtk", "--position", "0.1,-2.5e-7,3", "--focal-point", "1,2,3", "--view-up", "0,0,1", "--fov", "41.5", "--zoom", "1.25"]);
        round_trip(&["--range", "p2:p98", "--scale", "log", "--compositing", "display", "--opacity-model", "vtk", "--ortho"]);
        round_trip(&["--range=-3.5:1e-9", "--method", "project", "--sort", "centroid", "--interpolation", "linear", "--backend", "gpu"]);
        round_trip(&["--iso", "0.25:#ff8000:0.5", "--iso=-1:#3366ff", "--iso=2:orange:0.35", "--iso=3:grey", "--context", "outline", "--preint", "64x64x32", "--no-legend", "--font-size=14"]);
        round_trip(&["--reference", "--early-termination", "0.9", "--opacity-unit", "0.02", "--output", "x y.png", "--stats", "s.json", "--step", "2"]);
        round_trip(&["--shade", "--light=-30,45", "--ambient", "0.25", "--diffuse", "0.5", "--specular", "0", "--shininess", "32.5"]);
        round_trip(&["--shade", "--shadows", "--light-size", "12.5"]);
        round_trip(&["--shade", "--ambient", "0.5", "--ambient-occlusion", "0.25"]);
        round_trip(&["--samples", "4", "--time", "0.5", "--field", "quality:radius_ratio", "--azimuth=-45", "--elevation", "80", "--cell-to-point"]);
    }

    #[test]
    fn the_defaults_write_no_flags_and_odd_words_are_quoted() {
        assert!(flags(&defaults()).is_empty());
        assert_eq!(quote("--range=-1:2"), "--range=-1:2");
        assert_eq!(quote("--output=my file.png"), "'--output=my file.png'");
        assert_eq!(quote("it's"), r"'it'\''s'");
    }
}
