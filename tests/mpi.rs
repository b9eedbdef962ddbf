//! `mpiexec -n N tetvr ...` against the single process (feature `mpi`; CI builds it and runs these
//! with OpenMPI). `tests/distributed.rs` checks the same steps on thread ranks; these check that MPI
//! carries them, that only rank 0 speaks, and that failures end every rank.
#![cfg(feature = "mpi")]

mod common;

use common::{fixture, shared_data, tetvr};
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// The bound stated for issue 26.
const MAX_RMSE: f64 = 1e-6;

fn mpiexec(ranks: u32, args: &[&str]) -> Output {
    let out = Command::new("mpiexec")
        .args(["--oversubscribe", "--allow-run-as-root", "-n", &ranks.to_string(), env!("CARGO_BIN_EXE_tetvr")])
        .args(args)
        .output()
        .expect("mpiexec runs (OpenMPI: apt-get install openmpi-bin)");
    out
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// RMSE of two images by `tetvr diff`.
fn rmse(a: &Path, b: &Path) -> f64 {
    let (code, out, err) = tetvr(&["diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    out.split_whitespace().nth(1).and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("no RMSE in {out}"))
}

/// Render `input` (None: the default scene) with `extra` on one process and on each of `ranks`
/// under MPI; the pictures agree, every rank lost no ray, `--stats` lists every rank.
fn assert_same(input: Option<&Path>, extra: &[&str], ranks: &[u32], what: &str) {
    let dir = tempfile::tempdir().unwrap();
    let mut args: Vec<String> = input.map(|p| p.display().to_string()).into_iter().collect();
    args.extend(["--size", "48x40"].map(String::from));
    if !extra.contains(&"--elevation") {
        args.extend(["--azimuth", "30", "--elevation", "20"].map(String::from));
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    let single = dir.path().join("single.exr");
    let mut one: Vec<&str> = args.iter().map(String::as_str).collect();
    one.extend(["--early-termination", "1", "-o", single.to_str().unwrap()]);
    let mut render = vec!["render"];
    render.extend(&one);
    let (code, _, err) = tetvr(&render);
    assert_eq!(code, 0, "{what}: {err}");
    for &n in ranks {
        let (image, stats) = (dir.path().join(format!("n{n}.exr")), dir.path().join(format!("n{n}.json")));
        let mut cmd = vec!["render"];
        cmd.extend(args.iter().map(String::as_str));
        cmd.extend(["-o", image.to_str().unwrap(), "--stats", stats.to_str().unwrap()]);
        let out = mpiexec(n, &cmd);
        assert!(out.status.success(), "{what} on {n} ranks: {}", text(&out.stderr));
        let stdout = text(&out.stdout);
        assert_eq!(stdout.lines().count(), 1, "{what}: only rank 0 prints: {stdout}");
        let r = rmse(&image, &single);
        eprintln!("{what} on {n} ranks: RMSE {r:.2e}");
        assert!(r <= MAX_RMSE, "{what} on {n} ranks: RMSE {r}");
        let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        let per_rank = stats["ranks"].as_array().expect("per-rank stats");
        assert_eq!(per_rank.len(), n as usize, "{what}");
        assert!(per_rank.iter().all(|r| r["lost_rays"] == 0 && r["stuck_rays"] == 0 && r["tets"].as_u64() > Some(0)), "{what}: {per_rank:?}");
        let tets: u64 = per_rank.iter().map(|r| r["tets"].as_u64().unwrap()).sum();
        assert_eq!(Some(tets), stats["tets"].as_u64(), "{what}: the ranks' tets are the mesh's");
    }
}

#[test]
fn the_default_scene_on_two_and_three_ranks_is_the_single_process_picture() {
    // Its isosurfaces and outline included.
    assert_same(None, &[], &[2, 3], "default scene");
}

#[test]
fn a_torus_bisected_through_its_hole_is_the_whole() {
    // A single file: every rank reads it and keeps its part.
    let torus = fixture("torus.vtu");
    assert_same(Some(&torus), &["--field", "wave", "--elevation", "89", "--context", "surface"], &[2], "torus through its hole");
}

/// Partitioned files, each rank reading only its pieces: post.vtk with every cell in a random piece
/// (with an isosurface and the outline), kiefer's cell field by bisection (outline, percentile
/// range), and kiefer's pieces without global ids.
#[test]
fn partitioned_files_read_by_pieces_are_the_whole() {
    let dir = tempfile::tempdir().unwrap();
    let partition = |file: &Path, parts: &str, method: &str, out: &Path| {
        let (code, _, err) = tetvr(&["partition", file.to_str().unwrap(), "--parts", parts, "--method", method, "-o", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
    };
    if let Some(post) = shared_data("post.vtk") {
        let out = dir.path().join("post.pvtu");
        partition(&post, "3", "random", &out);
        assert_same(Some(&out), &["--field", "Pressure", "--iso", "0.9:orange:0.7", "--context", "outline"], &[3], "post.vtk at random, with an isosurface and the outline");
    }
    if let Some(kiefer) = shared_data("kiefer/dataset.vtu") {
        let out = dir.path().join("kiefer.pvtu");
        partition(&kiefer, "4", "rcb", &out);
        let field = "Equivalent (von-Mises) Stress (psi)";
        assert_same(Some(&out), &["--field", field, "--context", "outline", "--range", "p2:p98"], &[2, 3], "kiefer by bisection");
        let text = std::fs::read_to_string(&out).unwrap();
        let without = dir.path().join("kiefer-no-ids.pvtu");
        std::fs::write(&without, text.replace("GlobalIds=", "Unused=")).unwrap();
        assert_same(Some(&without), &["--field", field, "--cell-to-point"], &[2], "kiefer without global ids, cells to points");
    }
}

#[test]
fn a_corrupt_piece_ends_every_rank_with_one_line_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let index = dir.path().join("block.pvtu");
    let (code, _, err) = tetvr(&["partition", fixture("holed_block.vtu").to_str().unwrap(), "--parts", "3", "-o", index.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    std::fs::write(dir.path().join("block").join("block_2.vtu"), b"<VTKFile type=\"UnstructuredGrid\"><Unfinished").unwrap();
    let start = Instant::now();
    let out = mpiexec(3, &["render", index.to_str().unwrap(), "-o", dir.path().join("x.png").to_str().unwrap()]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let ours: Vec<&str> = err.lines().filter(|l| l.starts_with("tetvr:")).collect();
    assert_eq!(ours.len(), 1, "one line from tetvr: {err}");
    assert!(ours[0].contains("rank 2") && ours[0].contains("block_2.vtu"), "{err}");
    assert!(start.elapsed() < Duration::from_secs(30), "ended promptly");
    assert!(!dir.path().join("x.png").exists(), "nothing written");
}

#[test]
fn what_a_distributed_render_cannot_do_is_refused_by_name() {
    for (args, says) in [(&["render", "--method", "project"][..], "--method project")] {
        let out = mpiexec(2, args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        let ours: Vec<&str> = err.lines().filter(|l| l.starts_with("tetvr:")).collect();
        assert!(ours.len() == 1 && ours[0].contains(says), "{args:?}: {err}");
    }
}

/// Ranks walking on the GPU (lavapipe in CI): the single process's picture within the GPU's bounds,
/// every rank's walk on the GPU.
#[cfg(feature = "gpu")]
#[test]
fn ranks_on_the_gpu_give_the_single_process_picture() {
    if common::gpu_backend().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (single, image, stats) = (dir.path().join("single.exr"), dir.path().join("gpu.exr"), dir.path().join("gpu.json"));
    let view = ["--size", "32x24", "--azimuth", "30", "--elevation", "20"];
    let mut one = vec!["render", "--early-termination", "1", "-o", single.to_str().unwrap()];
    one.extend(view);
    let (code, _, err) = tetvr(&one);
    assert_eq!(code, 0, "{err}");
    let mut cmd = vec!["render", "--backend", "gpu", "-o", image.to_str().unwrap(), "--stats", stats.to_str().unwrap()];
    cmd.extend(view);
    let out = mpiexec(2, &cmd);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let r = rmse(&image, &single);
    eprintln!("default scene on 2 GPU ranks: RMSE {r:.2e}");
    assert!(r <= 1e-4, "RMSE {r}");
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let ranks = stats["ranks"].as_array().expect("per-rank stats");
    assert!(ranks.len() == 2 && ranks.iter().all(|r| r["backend"].as_str().is_some_and(|b| b.starts_with("gpu")) && r["lost_rays"] == 0), "{ranks:?}");
}

/// A rank killed in the middle of a frame: the job ends within seconds instead of waiting for it.
#[test]
fn a_rank_killed_mid_frame_ends_the_job() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.png");
    let mut job = Command::new("mpiexec")
        .args(["--oversubscribe", "--allow-run-as-root", "-n", "2", env!("CARGO_BIN_EXE_tetvr"), "render", "--size", "2048x2048", "-o", out.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let ranks = Command::new("pgrep").args(["-P", &job.id().to_string()]).output().unwrap();
    let last = text(&ranks.stdout).lines().last().map(str::to_string).expect("the job's ranks are running");
    Command::new("kill").args(["-9", &last]).status().unwrap();
    let killed = Instant::now();
    let status = loop {
        if let Some(status) = job.try_wait().unwrap() {
            break status;
        }
        assert!(killed.elapsed() < Duration::from_secs(30), "the job still runs 30 s after a rank was killed");
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(!status.success());
    assert!(!out.exists(), "no picture from a job that lost a rank");
}

/// `iso` and `info` under MPI say what the single process says of the same mesh: the welded
/// surface's triangles, vertices and area; the whole mesh's points, tets, boundary and percentiles.
#[test]
fn iso_and_info_on_ranks_are_the_single_processs() {
    let Some(post) = shared_data("post.vtk") else { return };
    let dir = tempfile::tempdir().unwrap();
    let index = dir.path().join("post.pvtu");
    let (code, _, err) = tetvr(&["partition", post.to_str().unwrap(), "--parts", "3", "--method", "random", "-o", index.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let file = index.to_str().unwrap();
    // The summary after the output's name, "N triangles, M vertices, area A, closed|open in ...", as
    // (triangles, vertices, area to 6 significant digits, closed or open).
    let surface = |line: &str| {
        let w: Vec<String> = line.split_once(": ").unwrap().1.split(" in ").next().unwrap().split([' ', ',']).filter(|s| !s.is_empty()).map(String::from).collect();
        (w[0].clone(), w[2].clone(), format!("{:.5e}", w[5].parse::<f64>().unwrap()), w[6].clone())
    };
    let single = dir.path().join("single.ply");
    let (code, out, err) = tetvr(&["iso", file, "--field", "Pressure", "--value", "0.9", "--value", "1.2", "-o", single.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for n in [2, 3] {
        let welded = dir.path().join(format!("n{n}.ply"));
        let run = mpiexec(n, &["iso", file, "--field", "Pressure", "--value", "0.9", "--value", "1.2", "-o", welded.to_str().unwrap()]);
        assert!(run.status.success(), "{}", text(&run.stderr));
        assert_eq!(surface(&text(&run.stdout)), surface(&out), "iso on {n} ranks");
        assert_eq!(std::fs::metadata(&welded).unwrap().len(), std::fs::metadata(&single).unwrap().len(), "the same PLY size");
    }
    let run = mpiexec(2, &["iso", file, "--field", "Pressure", "--value", "0.9", "--pieces", "-o", dir.path().join("p.ply").to_str().unwrap()]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    assert!(dir.path().join("p_0.ply").exists() && dir.path().join("p_1.ply").exists(), "one piece per rank");

    let json = |out: &[u8]| -> serde_json::Value { serde_json::from_slice(out).unwrap() };
    let (code, out, err) = tetvr(&["info", file, "--json"]);
    assert_eq!(code, 0, "{err}");
    let whole = json(out.as_bytes());
    let run = mpiexec(3, &["info", file, "--json"]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    let ranks = json(&run.stdout);
    for key in ["points", "tets", "boundary_faces", "bounds_min", "bounds_max", "fields"] {
        assert_eq!(ranks[key], whole[key], "info's {key}");
    }
    assert_eq!(ranks["ranks"].as_array().unwrap().len(), 3);
    assert!(ranks["interface_faces"].as_u64().unwrap() > 0);
}
