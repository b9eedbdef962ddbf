//! A readable picture on the first try: with default settings, at least half of the pixels the volume
//! covers reach opacity 0.25, on real FEM output (kiefer's von-Mises stress) and on a plate whose stress
//! concentrates at a notch (a heavy-tailed field), measured from the EXR alpha.

mod common;
use common::shared_data;
use std::path::Path;
use std::process::Command;
use tetvr::image::Image;
use tetvr::io::{write_vtu, VtuOptions};
use tetvr::mesh::generate::{structured_grid, GridSplit};

fn tetvr(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_tetvr")).args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// The share of the pixels the mesh covers whose default-settings opacity reaches 0.25.
fn visible_share(mesh: &Path, field: &str, dir: &Path) -> f64 {
    let (picture, cover) = (dir.join("default.exr"), dir.join("cover.exr"));
    let mesh = mesh.to_str().unwrap();
    tetvr(&["render", mesh, "--field", field, "--size", "96x96", "-o", picture.to_str().unwrap()]);
    // Every ray that enters the mesh gets some opacity from a constant, opaque transfer function.
    let constant = dir.join("constant.json");
    std::fs::write(&constant, r#"{"RGBPoints":[0,1,1,1, 1,1,1,1],"Points":[0,0.9,0.5,0, 1,0.9,0.5,0]}"#).unwrap();
    tetvr(&["render", mesh, "--field", field, "--size", "96x96", "--tf", constant.to_str().unwrap(), "-o", cover.to_str().unwrap()]);
    let (picture, cover) = (Image::load(&picture).unwrap(), Image::load(&cover).unwrap());
    let covered: Vec<usize> = (0..cover.pixels.len()).filter(|&i| cover.pixels[i][3] > 0.0).collect();
    assert!(covered.len() > 500, "the mesh covers part of the view: {}", covered.len());
    covered.iter().filter(|&&i| picture.pixels[i][3] >= 0.25).count() as f64 / covered.len() as f64
}

#[test]
fn kiefer_stress_is_visible_with_default_settings() {
    let Some(kiefer) = shared_data("kiefer/dataset.vtu") else { return };
    let dir = tempfile::tempdir().unwrap();
    let share = visible_share(&kiefer, "Equivalent (von-Mises) Stress (psi)", dir.path());
    eprintln!("kiefer: {:.1}% of covered pixels reach opacity 0.25", 100.0 * share);
    assert!(share >= 0.5, "{share}");
}

#[test]
fn a_stress_concentration_at_a_notch_still_shows_the_whole_plate() {
    // A 2 x 1 x 0.1 plate; the stress falls off as 1 / distance from a notch at the middle of one long
    // edge (Kirsch-like concentration, heavy-tailed: the top 1% of the range holds a few cells).
    let plate = structured_grid([40, 20, 2], GridSplit::Five, |p| (1.0 / ((p.x * p.x + (p.y + 0.5) * (p.y + 0.5)).sqrt() + 0.02)) as f32);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plate.vtu");
    write_vtu(&path, &plate, &[], VtuOptions::default()).unwrap();
    let share = visible_share(&path, "f", dir.path());
    eprintln!("notched plate: {:.1}% of covered pixels reach opacity 0.25", 100.0 * share);
    assert!(share >= 0.5, "{share}");
}
