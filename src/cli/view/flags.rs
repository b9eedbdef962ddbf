//! The view as `tetvr render` flags: what the window prints, so that any view can be rendered again in
//! batch. Only flags that differ from render's defaults are written, each in a form that parses back to
//! the same value (floats in Rust's shortest round-trip form).

use crate::cli::render;
use crate::cli::scene::CameraArgs;
use clap::Parser;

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

/// The flags that give `args` (those that differ from render's defaults), one argument each: the
/// library's command of its options (`render::command`, what its PNG carries), then what changes no
/// pixel (timing repeats, the output and the statistics file).
pub fn flags(args: &render::Args) -> Vec<String> {
    let d = defaults();
    let source = args.scene.file.clone().map(|f| (f, args.scene.steps.read_options()));
    let mut all = tetvr::render::command::flags(source.as_ref(), &args.scene_options(), &args.options());
    if args.frames != d.frames {
        all.push(format!("--frames={}", args.frames));
    }
    if args.output != d.output {
        all.push(format!("--output={}", args.output.display()));
    }
    if let Some(p) = &args.stats {
        all.push(format!("--stats={}", p.display()));
    }
    all
}

/// The camera and size flags of `view` that differ from the defaults (`render`'s, `quality`'s, `view`'s).
pub fn camera_flags(view: &CameraArgs) -> Vec<String> {
    tetvr::render::command::camera_flags(&view.spec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use tetvr::render::command::quote;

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
        round_trip(&["run.pvd", "--reference", "--early-termination", "0.9", "--opacity-unit", "0.02", "--output", "x y.png", "--stats", "s.json", "--step", "2", "--frames", "3"]);
        round_trip(&["--shade", "--light=-30,45", "--ambient", "0.25", "--diffuse", "0.5", "--specular", "0", "--shininess", "32.5"]);
        round_trip(&["--shade", "--shadows", "--light-size", "12.5"]);
        round_trip(&["--iso", "0.5", "--flat-shading"]);
        round_trip(&["--shade", "--ambient", "0.5", "--ambient-occlusion", "0.25"]);
        round_trip(&["run.e", "--samples", "4", "--time", "0.5", "--field", "quality:radius_ratio", "--azimuth=-45", "--elevation", "80", "--cell-to-point"]);
    }

    #[test]
    fn the_defaults_write_no_flags_and_odd_words_are_quoted() {
        assert!(flags(&defaults()).is_empty());
        assert_eq!(quote("--range=-1:2"), "--range=-1:2");
        assert_eq!(quote("--output=my file.png"), "'--output=my file.png'");
        assert_eq!(quote("it's"), r"'it'\''s'");
    }
}
