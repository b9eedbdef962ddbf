//! `tetvr animate`: a turn around the part, a time series' steps or an isovalue sweep, every frame
//! rendered with `render`'s options (`render::animation`), written as MP4, animated PNG or PNGs.

use super::render::open_backend;
use indicatif::{ProgressBar, ProgressStyle};
use tetvr::render::animation::{self, Motion, Recording};
use tetvr::render::{Input, RenderOptions};

#[derive(clap::Args)]
#[group(id = "AnimateArgs")]
#[command(
    group(clap::ArgGroup::new("motion").required(true)),
    mut_arg("output", |a| a
        .default_value("tetvr.mp4")
        .help("The movie: .mp4 (H.264 through ffmpeg), .png or .apng (an animated PNG that loops), or a numbered PNG sequence such as frames/%04d.png")),
    mut_arg("frames", |a| a
        .default_value("72")
        .value_parser(clap::value_parser!(u32).range(1..=100_000))
        .help("Frames of an orbit or an isovalue sweep (a series has one per step)")),
    after_help = "Every frame is rendered by `tetvr render`'s pipeline with the options above; the renderer, the table and \
                  the GPU upload are built once for an orbit. A series keeps one colour range (--range, or the union of \
                  every step's, said on each frame), the first step's opacity unit and camera.\n\n\
                  Examples:\n  tetvr animate --orbit 360                            the default scene turning, 72 frames -> tetvr.mp4\n  \
                  tetvr animate run.pvd --series --field p -o p.png     every step of a time series, an animated PNG\n  \
                  tetvr animate mesh.vtu --iso-sweep 0:350 --frames 48 -o frames/%03d.png"
)]
pub struct Args {
    #[command(flatten)]
    pub render: super::render::Args,
    /// Turn the camera DEG degrees about its up vector through the focal point (360: a whole turn
    /// that loops without a repeated frame).
    #[arg(long, value_name = "DEG", group = "motion", allow_hyphen_values = true)]
    pub orbit: Option<f64>,
    /// One frame per step of the file's time series (.pvd, Exodus, OpenFOAM, EnSight).
    #[arg(long, group = "motion")]
    pub series: bool,
    /// One isosurface swept from A to B over the frames (its colour the first --iso's, else orange).
    #[arg(long, value_name = "A:B", group = "motion", value_parser = parse_sweep, allow_hyphen_values = true)]
    pub iso_sweep: Option<(f64, f64)>,
    /// Frames per second of the movie.
    #[arg(long, default_value_t = 24.0)]
    pub fps: f64,
}

fn parse_sweep(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("'{s}': give FROM:TO, e.g. 50:300");
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    match (a.trim().parse::<f64>(), b.trim().parse::<f64>()) {
        (Ok(a), Ok(b)) if a.is_finite() && b.is_finite() => Ok((a, b)),
        _ => Err(bad()),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let r = &args.render;
    // `--frames` counts the movie's frames here, not timing repeats.
    let options = RenderOptions { frames: 1, ..r.options() };
    let scene_options = r.scene_options();
    let backend = open_backend(&options)?;
    let series = match (args.series, r.scene.file.as_deref()) {
        (true, Some(file)) => Some((file, tetvr::io::time_steps(file)?.into_iter().map(|s| s.time).collect::<Vec<f64>>())),
        (true, None) => anyhow::bail!("--series renders the steps of a file's time series: give the file (.pvd, Exodus, OpenFOAM, EnSight)"),
        (false, _) => None,
    };
    let count = series.as_ref().map_or(r.frames, |(_, times)| times.len() as u32);
    let bar = ProgressBar::new(count as u64);
    bar.set_style(ProgressStyle::with_template("{spinner} animating [{bar:40}] {pos}/{len} frames, {eta} left").expect("static template"));
    let progress = |n: u64| bar.inc(n);
    let recording = animation::record(&r.output, &options, count, args.fps, |sink| match series {
        Some((file, times)) => {
            let read = r.scene.steps.read_options();
            let load = |k: usize| Input::load(file, &scene_options.fields_to_read(), tetvr::io::ReadOptions { step: tetvr::io::TimeStep::Index(k), ..read.clone() });
            animation::animate_series(&load, &times, &scene_options, &options, &backend, &progress, sink)
        }
        None => {
            let motion = match (args.orbit, args.iso_sweep) {
                (Some(degrees), _) => Motion::Orbit { degrees, frames: r.frames },
                (None, Some((from, to))) => Motion::IsoSweep { from, to, frames: r.frames },
                (None, None) => unreachable!("clap requires a motion"),
            };
            // Loaded once the movie is open, so a missing encoder is told first.
            let scene = r.load().map_err(|e| e.downcast::<tetvr::Error>().unwrap_or_else(|e| tetvr::Error::Usage(format!("{e:#}"))))?;
            animation::animate(&scene, &options, &backend, &motion, &progress, sink)
        }
    })?;
    bar.finish_and_clear();
    let Recording { frames, width, height, fps, render_ms, wall_ms } = recording.clone();
    println!("{}: {frames} frames of {width}x{height} at {fps} fps; rendering {render_ms:.0} ms, {wall_ms:.0} ms in all ({:.2}x)", r.output.display(), wall_ms / render_ms.max(1e-9));
    if let Some(path) = &r.stats {
        std::fs::write(path, serde_json::to_string_pretty(&recording)?).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    Ok(())
}
