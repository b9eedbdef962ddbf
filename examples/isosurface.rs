//! Extract isosurfaces of the built-in default scene as `tetvr iso` does and write them as PLY.
//!
//!     cargo run --release --example isosurface

use tetvr::render::{isosurface, Backend, Input, IsoOptions};

fn main() -> tetvr::Result<()> {
    let input = Input::default_scene();
    let (surface, stats) = isosurface(&input.mesh, "f", &[120.0, 200.0], &IsoOptions::default(), &Backend::Cpu)?;
    tetvr::iso::export::write_surface("isosurface.ply".as_ref(), &surface, input.mesh.origin(), None)?;
    println!("isosurface.ply: {} triangles, {} vertices, area {:.3}, {} in {:.1} ms", stats.triangles, stats.vertices, stats.area, if stats.closed { "closed" } else { "open" }, stats.ms);
    Ok(())
}
