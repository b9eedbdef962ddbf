//! `tetvr animate` and `render::animation`: every frame is `render`'s picture of its view; a series
//! keeps one colour range; a sweep moves its one isosurface; the movies hold every frame; a bad
//! output or a missing encoder is told before anything renders.

mod common;

use common::{fixture, tetvr};
use std::path::Path;
use tetvr::render::animation::{animate, animate_series, AnimationFrame, Motion};
use tetvr::render::{Backend, CameraSpec, Input, RenderOptions, Scene, SceneOptions};

/// Every frame of an animated PNG, as 8-bit RGB.
fn apng_frames(path: &Path) -> Vec<Vec<u8>> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let declared = reader.info().animation_control.map(|a| a.num_frames);
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let mut frames = Vec::new();
    while let Ok(info) = reader.next_frame(&mut buf) {
        frames.push(buf[..info.buffer_size()].to_vec());
    }
    assert_eq!(declared, Some(frames.len() as u32));
    frames
}

fn png_rgb(path: &Path) -> Vec<u8> {
    image::open(path).unwrap().to_rgb8().into_raw()
}

#[test]
fn an_orbits_frames_are_renders_of_the_turned_camera() {
    let dir = tempfile::tempdir().unwrap();
    let movie = dir.path().join("orbit.png");
    let view = ["--size", "96x80", "--context", "surface"];
    let (code, out, err) = tetvr(&[&["animate", "--orbit", "360", "--frames", "4", "-o", movie.to_str().unwrap()], &view[..]].concat());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("4 frames of 96x80"), "{out}");
    let frames = apng_frames(&movie);
    assert_eq!(frames.len(), 4);
    // A quarter turn about +z through the centre is the framing camera's azimuth plus 90 degrees.
    for (k, azimuth) in [(0, "30"), (1, "120"), (2, "210")] {
        let still = dir.path().join(format!("still{k}.png"));
        let (code, _, err) = tetvr(&[&["render", "--azimuth", azimuth, "-o", still.to_str().unwrap()], &view[..]].concat());
        assert_eq!(code, 0, "{err}");
        let (a, b) = (&frames[k], png_rgb(&still));
        let differing = a.iter().zip(&b).filter(|(x, y)| x.abs_diff(**y) > 1).count();
        assert!(differing <= a.len() / 1000, "frame {k} against render --azimuth {azimuth}: {differing} bytes differ");
    }
    assert_ne!(frames[0], frames[1], "the camera turns");
}

#[test]
fn a_series_keeps_one_colour_range_and_says_so() {
    let path = fixture("real_world/series.pvd");
    let times: Vec<f64> = tetvr::io::time_steps(&path).unwrap().iter().map(|s| s.time).collect();
    let options = SceneOptions { field: Some("p".into()), ..Default::default() };
    let load = |k: usize| Input::load(&path, &options.fields_to_read(), tetvr::io::TimeStep::Index(k));
    let render = RenderOptions { camera: CameraSpec { size: (200, 160), ..Default::default() }, ..Default::default() };
    let mut seen = Vec::new();
    animate_series(&load, &times, &options, &render, &Backend::Cpu, &tetvr::progress::Quiet, &mut |f: AnimationFrame| {
        let mut legend = tetvr::image::Image::new(f.frame.image.width, f.frame.image.height);
        let title = f.frame.draw_legend(&mut legend).map(|l| l.title);
        seen.push((f.index, f.frame.stats.range, f.frame.stats.opacity_unit, f.frame.stats.camera.position, f.caption.unwrap(), title));
        Ok(())
    })
    .unwrap();
    assert_eq!(seen.len(), 3);
    // p = (1 + t)(x + 2y + 3z) on the unit cube: 0..6 at t = 0, 0..12 at t = 1.
    let step_ranges: Vec<(f64, f64)> = (0..3).map(|k| Scene::new(load(k).unwrap(), &options).unwrap().range).collect();
    let union = (step_ranges.iter().map(|r| r.0).fold(f64::INFINITY, f64::min), step_ranges.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max));
    assert!(step_ranges[0] != step_ranges[2], "the steps' own ranges differ: {step_ranges:?}");
    for (k, range, unit, eye, caption, title) in &seen {
        assert_eq!(*range, union, "step {k}");
        assert_eq!((*unit, *eye), (seen[0].2, seen[0].3), "step {k}: one opacity unit and camera");
        assert_eq!(caption, &format!("t = {} (step {} of 3)", times[*k as usize], k + 1));
        assert_eq!(title.as_deref(), Some("p (all 3 steps)"), "the legend says its range is every step's");
    }
    let one = load(0).unwrap();
    let e = animate_series(&|_| Ok(one.clone()), &[0.0], &options, &render, &Backend::Cpu, &tetvr::progress::Quiet, &mut |_| Ok(())).unwrap_err().to_string();
    assert!(e.contains("1 time step") && e.contains("two or more"), "{e}");
}

#[test]
fn a_sweep_moves_its_one_isosurface() {
    let mesh = tetvr::mesh::generate::structured_grid([6, 6, 6], tetvr::mesh::generate::GridSplit::Five, |p| p.length() as f32);
    let scene = Scene::new(Input::from_mesh(mesh, "sphere"), &SceneOptions::default()).unwrap();
    let render = RenderOptions { camera: CameraSpec { size: (40, 40), ..Default::default() }, ..Default::default() };
    let mut frames = Vec::new();
    animate(&scene, &render, &Backend::Cpu, &Motion::IsoSweep { from: 0.4, to: 1.2, frames: 3 }, &tetvr::progress::Quiet, &mut |f: AnimationFrame| {
        frames.push((f.caption.clone().unwrap(), f.frame.image.clone()));
        Ok(())
    })
    .unwrap();
    let captions: Vec<&str> = frames.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(captions, ["f = 0.4", "f = 0.8", "f = 1.2"]);
    let opaque = |i: &tetvr::image::Image| i.pixels.iter().filter(|p| p[3] > 0.9).count();
    assert!(opaque(&frames[0].1) < opaque(&frames[1].1) && opaque(&frames[1].1) < opaque(&frames[2].1), "a growing sphere covers more");
}

#[test]
fn sequences_and_mp4_hold_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    let pattern = dir.path().join("frames/%03d.png");
    let (code, _, err) = tetvr(&["animate", "--iso-sweep", "100:200", "--frames", "3", "--size", "64x48", "-o", pattern.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for k in 0..3 {
        assert!(dir.path().join(format!("frames/{k:03}.png")).exists(), "frame {k}");
    }
    let mp4 = dir.path().join("orbit.mp4");
    let (code, _, err) = tetvr(&["animate", "--orbit", "90", "--frames", "5", "--size", "65x49", "-o", mp4.to_str().unwrap()]);
    if std::process::Command::new("ffprobe").arg("-version").output().is_err() {
        assert!(std::env::var_os("TETVR_REQUIRE_FFMPEG").is_none(), "TETVR_REQUIRE_FFMPEG is set and ffmpeg is not installed");
        assert_eq!(code, 2);
        assert!(err.contains("apt-get install ffmpeg") && !mp4.exists(), "{err}");
        eprintln!("skipped the MP4: ffmpeg is not installed");
        return;
    }
    assert_eq!(code, 0, "{err}");
    let probe = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-show_entries", "stream=codec_name,nb_read_frames,pix_fmt", "-of", "csv=p=0"])
        .arg(&mp4)
        .output()
        .unwrap();
    // An odd size is padded by a pixel for yuv420p.
    assert_eq!(String::from_utf8_lossy(&probe.stdout).trim(), "h264,yuv420p,5");
}

#[test]
fn bad_outputs_and_motions_are_refused_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("a.gif");
    let (code, _, err) = tetvr(&["animate", "--orbit", "90", "-o", gif.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains(".mp4") && err.contains(".png") && !gif.exists(), "{err}");
    let (code, _, err) = tetvr(&["animate", "--frames", "3"]);
    assert_eq!(code, 2);
    assert!(err.contains("--orbit") && err.contains("--series") && err.contains("--iso-sweep"), "{err}");
    let (code, _, err) = tetvr(&["animate", "--series", "-o", dir.path().join("s.png").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("give the file"), "{err}");
    let (code, _, err) = tetvr(&["animate", "--iso-sweep", "1:x", "-o", dir.path().join("s.png").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("FROM:TO"), "{err}");
    let (code, _, err) = tetvr(&["animate", "--orbit", "90", "--fps", "0", "-o", dir.path().join("s.png").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("frames per second"), "{err}");
}
