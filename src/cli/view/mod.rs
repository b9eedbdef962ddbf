//! `tetvr view`: an interactive window over the same renderers as `render`. Turn, pan and dolly the
//! mesh; change the field, colour map, range, scale and opacity; add and drag isosurfaces; switch the
//! method and backend and measure against the f64 reference; show failing cells. The view is always
//! a set of `render` flags (shown at the bottom, printed with C), and a screenshot (S) is the file
//! `tetvr render` writes with them.

#[cfg(feature = "view")]
mod flags;
#[cfg(feature = "view")]
mod orbit;
#[cfg(feature = "view")]
mod panel;
#[cfg(feature = "view")]
mod script;
#[cfg(feature = "view")]
mod state;
#[cfg(feature = "view")]
mod window;
#[cfg(feature = "view")]
mod worker;

use super::render;
use std::path::PathBuf;

#[derive(clap::Args)]
#[command(after_help = "Mouse: drag to turn the mesh, right-drag (or shift-drag) to pan, wheel to dolly.\n\
                        Keys: R reset the view, S screenshot to --output as `render` writes it, E the error against \
                        the f64 reference for this view, C print and copy the view's `render` command.\n\
                        While the view moves, frames render at a reduced resolution (aiming at 40 ms) and refine when it stops.\n\n\
                        Script actions (--script FILE, one per line): orbit DAZ DEL, pan DX DY, dolly F, reset, size WxH, \
                        field NAME, step N (a time series' step), tf NAME, range LO HI, scale linear|log, cell-to-point on|off, opacity A, iso add V | iso set N V | iso clear, \
                        context none|surface|outline, method raycast|project-mpvo|project-centroid|reference, backend cpu|gpu|auto, \
                        quality 'METRIC<V' | quality off, wait, sleep MS, measure, screenshot, flags OUT.txt, quit.\n\n\
                        Examples:\n  tetvr view                                  the built-in scene\n  \
                        tetvr view ../shared/data/post.vtk --backend gpu --iso 0.3:orange\n  \
                        tetvr view mesh.vtu --field p --range p2:p98 -o shot.png")]
pub struct ViewArgs {
    #[command(flatten)]
    pub render: render::Args,
    /// Replay these UI actions (one per line, see below) instead of waiting for input, then stay open
    /// unless the script ends with `quit`.
    #[arg(long, value_name = "FILE")]
    pub script: Option<PathBuf>,
}

/// Why no window can open here, if none can.
fn no_display() -> Option<String> {
    let set = |v: &str| std::env::var_os(v).is_some_and(|x| !x.is_empty());
    if cfg!(target_os = "linux") && !set("DISPLAY") && !set("WAYLAND_DISPLAY") {
        return Some("tetvr view needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set: on a machine without one, \
                     render the same scene to a file with `tetvr render` and the same options (or run under `xvfb-run`)"
            .into());
    }
    None
}

#[cfg(not(feature = "view"))]
pub fn run(args: ViewArgs) -> anyhow::Result<()> {
    if let Some(why) = no_display() {
        anyhow::bail!(why);
    }
    let _ = (args.render, args.script);
    anyhow::bail!("this tetvr was built without the `view` feature: rebuild with default features, or use `tetvr render`")
}

#[cfg(feature = "view")]
pub fn run(args: ViewArgs) -> anyhow::Result<()> {
    use tetvr::FieldSelection;
    let actions = args.script.as_deref().map(script::read).transpose()?.unwrap_or_default();
    if let Some(why) = no_display() {
        anyhow::bail!(why);
    }
    let mut render = args.render;
    // Every field, so the window can switch between them.
    let input = super::load_input(render.scene.file.as_deref(), &FieldSelection::All, &render.scene.steps)?;
    super::print_warnings(&input.mesh);
    let first = tetvr::render::Scene::new(input.clone(), &render.scene_options())?;
    // The built-in scene's isosurfaces, written out so they can be dragged.
    render.isos = first.isosurfaces.clone();
    let camera = render.scene.camera(input.mesh.bounds())?;
    let quality = tetvr::mesh::quality::MeshQuality::compute(&input.mesh);
    let metrics = tetvr::mesh::quality::METRICS.iter().filter_map(|m| quality.field(m.0));
    let fields = input
        .mesh
        .fields()
        .iter()
        .cloned()
        .chain(metrics)
        .map(|f| {
            let (lo, hi) = f.range();
            state::FieldInfo { name: f.name.clone(), range: (lo as f64, hi as f64), point: f.association == tetvr::Association::Point }
        })
        .collect();
    let times = match render.scene.file.as_deref() {
        Some(file) => tetvr::io::time_steps(file)?.into_iter().map(|s| s.time).collect(),
        None => Vec::new(),
    };
    let steps = render.scene.steps.clone();
    let view = state::View::new(render, input.mesh.bounds(), &camera, fields, times);
    let label = input.label.clone();
    let event_loop = winit::event_loop::EventLoop::new().map_err(|e| anyhow::anyhow!("cannot open a window ({e}): use `tetvr render` to render to a file"))?;
    let proxy = event_loop.create_proxy();
    let (requests, replies, renderer) = worker::spawn(input, steps, first.file_adjacency(), move || {
        let _ = proxy.send_event(());
    })?;
    window::run(window::App::new(view, label, requests, replies, actions), event_loop, renderer)
}
