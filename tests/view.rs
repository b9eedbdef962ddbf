//! `tetvr view` under Xvfb: a scripted session turns the mesh, changes the range, drags an isosurface,
//! switches method and takes a screenshot; the screenshot must be byte for byte the PNG `tetvr render`
//! writes with the flags the window printed. Without `xvfb-run` these tests skip, unless
//! TETVR_REQUIRE_XVFB is set (CI installs it).
#![cfg(feature = "view")]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tetvr() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_tetvr"));
    c.env("NODEVICE_SELECT", "1");
    c
}

fn xvfb() -> Option<Command> {
    let found = Command::new("xvfb-run").arg("--help").output().is_ok();
    if !found {
        assert!(std::env::var_os("TETVR_REQUIRE_XVFB").is_none(), "TETVR_REQUIRE_XVFB is set but xvfb-run is not installed (apt-get install xvfb)");
        eprintln!("skipped: xvfb-run is not installed (apt-get install xvfb)");
        return None;
    }
    let mut c = Command::new("xvfb-run");
    c.args(["-a", "-s", "-screen 0 1280x1024x24", env!("CARGO_BIN_EXE_tetvr")]).env("NODEVICE_SELECT", "1");
    Some(c)
}

/// Run `command` to its end, or kill it after two minutes and fail: a window that never quits must
/// not hang the suite.
fn run_bounded(command: &mut Command, what: &str) -> Output {
    use std::process::Stdio;
    let mut child = command.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while child.try_wait().unwrap().is_none() {
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!("{what} did not finish in 120 s:\n{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

fn check(out: &Output, what: &str) {
    assert!(out.status.success(), "{what} failed ({}):\n{}\n{}", out.status, String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
}

/// Run `script` in the window on `scene` (view's arguments), then the command the window wrote for
/// the view (`render` or `quality`, one word per line) to another file; both PNGs' bytes.
fn view_then_batch(dir: &Path, scene: &[&str], script: &str) -> Option<(Vec<u8>, Vec<u8>, String)> {
    let mut view = xvfb()?;
    let (shot, words, script_file) = (dir.join("view.png"), dir.join("command.txt"), dir.join("script.txt"));
    std::fs::write(&script_file, format!("{script}\nscreenshot\nflags {}\nquit\n", words.display())).unwrap();
    // One window at a time: parallel `xvfb-run -a` can race for the same display number.
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let out = run_bounded(view.arg("view").args(scene).arg("--script").arg(&script_file).arg("-o").arg(&shot), "tetvr view");
    drop(one);
    check(&out, "tetvr view");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let words: Vec<String> = std::fs::read_to_string(&words).unwrap().lines().map(str::to_string).collect();
    let batch: PathBuf = dir.join("batch.png");
    let words: Vec<&String> = words.iter().filter(|f| !f.starts_with("--output=")).collect();
    let out = tetvr().args(&words).arg("-o").arg(&batch).output().unwrap();
    check(&out, &format!("tetvr {}", words.iter().map(|w| w.as_str()).collect::<Vec<_>>().join(" ")));
    Some((std::fs::read(&shot).unwrap(), std::fs::read(&batch).unwrap(), stdout))
}

#[test]
fn a_scripted_gpu_view_s_screenshot_is_what_render_writes_with_the_printed_flags() {
    let dir = tempfile::tempdir().unwrap();
    // The built-in scene on the GPU backend (lavapipe in CI): turn, tilt, dolly, a range, drag the
    // first isosurface, then a screenshot.
    let script = "wait\norbit 35 -15\ndolly 0.9\nrange 80 240\niso set 1 190\nwait\nmeasure";
    let Some((view, render, stdout)) = view_then_batch(dir.path(), &["--size", "96x80", "--backend", "gpu"], script) else { return };
    assert!(view == render, "the screenshot differs from `tetvr render` with the printed flags");
    assert!(stdout.contains("--backend=gpu") && stdout.contains("--range=80:240") && stdout.contains("--iso=190:orange:1"), "{stdout}");
    // The measurement against the f64 reference came back and is within the default tolerance
    // (the table and early termination are the only differences).
    let rmse: f64 = stdout.split("RMSE ").nth(1).and_then(|s| s.split(',').next()).and_then(|s| s.parse().ok()).expect("a measured RMSE");
    assert!(rmse < 1.0 / 255.0, "RMSE {rmse} against the reference: {stdout}");
}

#[test]
fn a_scripted_cpu_projection_of_real_data_is_what_render_writes() {
    let Some(post) = common::shared_data("post.vtk") else { return };
    let dir = tempfile::tempdir().unwrap();
    let script = "orbit -60 20\npan 6 -4\nrange p2 p98\ntf cool-warm\nmethod project-centroid\ncontext outline\niso add 0.4\nwait";
    let post = post.display().to_string();
    let Some((view, render, _)) = view_then_batch(dir.path(), &[&post, "--size", "88x72"], script) else { return };
    assert!(view == render, "the screenshot differs from `tetvr render` with the printed flags");
}

#[test]
fn the_time_slider_shows_the_step_render_draws() {
    // The series' last step, chosen after the first was shown; one range, so the steps' colours differ.
    let dir = tempfile::tempdir().unwrap();
    let series = common::fixture("real_world/series.pvd").display().to_string();
    let Some((view, render, stdout)) = view_then_batch(dir.path(), &[&series, "--field", "p", "--range", "0:32", "--size", "64x48"], "wait\nstep 2\nwait") else { return };
    assert!(view == render, "the screenshot differs from `tetvr render` with the printed flags");
    assert!(stdout.contains("--step=2"), "{stdout}");
}

#[test]
fn a_cell_field_made_a_point_field_gets_a_dragged_isosurface_as_render_draws_it() {
    let Some(kiefer) = common::shared_data("kiefer/dataset.vtu") else { return };
    let dir = tempfile::tempdir().unwrap();
    let script = "orbit 20 5\ncell-to-point on\niso add 6\niso set 1 8\nrange p2 p98\nwait";
    let kiefer = kiefer.display().to_string();
    let Some((view, render, stdout)) = view_then_batch(dir.path(), &[&kiefer, "--size", "80x80"], script) else { return };
    assert!(view == render, "the screenshot differs from `tetvr render` with the printed flags");
    assert!(stdout.contains("--cell-to-point") && stdout.contains("--iso=8:orange:1"), "{stdout}");
}

#[test]
fn quality_mode_s_screenshot_is_what_quality_show_writes_from_the_same_camera() {
    let Some(post) = common::shared_data("post.vtk") else { return };
    let dir = tempfile::tempdir().unwrap();
    let post = post.display().to_string();
    let script = "quality min_dihedral<5\norbit 50 10\ndolly 0.8\nwait";
    let Some((view, batch, stdout)) = view_then_batch(dir.path(), &[&post, "--size", "96x96"], script) else { return };
    assert!(view == batch, "the screenshot differs from `tetvr quality --show` with the printed camera");
    assert!(stdout.contains("tetvr quality") && stdout.contains("--show=min_dihedral<5") && stdout.contains("--position="), "{stdout}");
}

#[test]
fn without_a_display_the_view_points_at_render_and_a_bad_script_names_its_line() {
    let out = tetvr().arg("view").env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY").output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("needs a display") && stderr.contains("tetvr render") && stderr.lines().count() == 1, "{stderr}");
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("s.txt");
    std::fs::write(&script, "orbit 10 0\nspin 3\n").unwrap();
    let out = tetvr().arg("view").arg("--script").arg(&script).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("s.txt:2: unknown action 'spin'"), "{stderr}");
}
