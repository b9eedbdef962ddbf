//! Load a mesh file and render its first field as `tetvr render FILE` does, to render_file.png.
//!
//!     cargo run --release --example render_file -- ../shared/data/post.vtk

use std::path::PathBuf;
use tetvr::progress::Quiet;
use tetvr::render::{Backend, Input, RenderOptions, Renderer, Scene, SceneOptions};

fn main() -> tetvr::Result<()> {
    let path: PathBuf = std::env::args().nth(1).map_or_else(|| PathBuf::from("../shared/data/post.vtk"), PathBuf::from);
    let options = SceneOptions { tf: "cool-warm".into(), ..Default::default() };
    // Only the fields the scene needs are decoded.
    let input = Input::load(&path, &options.fields_to_read(), tetvr::io::ReadOptions::default())?;
    let scene = Scene::new(input, &options)?;
    let render = RenderOptions::default();
    let renderer = Renderer::new(&scene, &render, &Backend::Cpu)?;
    let mut frame = renderer.render(&renderer.camera()?, &Quiet)?;
    frame.save("render_file.png".as_ref())?;
    println!("render_file.png: {} ({} tets, field '{}')", frame.summary, frame.stats.tets, frame.stats.field);
    Ok(())
}
