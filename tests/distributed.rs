//! Distributed rendering on ranks that are threads (`LocalComm`): every step a `mpiexec` run takes
//! (pieces, interfaces, the scene resolved over all ranks, runs, the all-to-all, compositing, the
//! gather), checked against the single process's render of the whole mesh. `tests/mpi.rs` runs the
//! same through MPI.

mod common;

use common::{fixture, shared_data};
use tetvr::distributed::{self, LocalComm, LocalPiece};
use tetvr::io::partitioned::TimeStep;
use tetvr::mesh::partition::{partition, PartitionMethod};
use tetvr::optics::context::ContextKind;
use tetvr::progress::Quiet;
use tetvr::render::scene::RangeEnd;
use tetvr::render::{Backend, Frame, Input, RenderOptions, Renderer, Scene, SceneOptions};
use tetvr::{FieldSelection, TetMesh};

/// The bound stated for issue 26.
const MAX_RMSE: f64 = 1e-6;

fn options(size: u32) -> RenderOptions {
    let mut o = RenderOptions::default();
    o.camera.size = (size, size);
    o.camera.azimuth = 30.0;
    o.camera.elevation = 20.0;
    // The distributed walk integrates every ray to its end; so does the single process it is held to.
    o.early_termination = Some(1.0);
    o
}

fn single(mesh: &TetMesh, scene_options: &SceneOptions, options: &RenderOptions) -> Frame {
    let scene = Scene::new(Input::from_mesh(mesh.clone(), "whole"), scene_options).unwrap();
    let renderer = Renderer::new(&scene, options, &Backend::Cpu).unwrap();
    renderer.render(&renderer.camera().unwrap(), &Quiet).unwrap()
}

/// Rank 0's frame of a render on `ranks` threads, each rank's piece made by `piece`.
fn distributed_frame(ranks: u32, scene_options: &SceneOptions, options: &RenderOptions, piece: impl Fn(&LocalComm) -> LocalPiece + Sync) -> Frame {
    distributed_frame_on(&Backend::Cpu, ranks, scene_options, options, piece)
}

/// The same with every rank walking on `backend`.
fn distributed_frame_on(backend: &Backend, ranks: u32, scene_options: &SceneOptions, options: &RenderOptions, piece: impl Fn(&LocalComm) -> LocalPiece + Sync) -> Frame {
    let mut frames = LocalComm::run(ranks, |c| {
        let ds = distributed::scene(c, piece(c), scene_options).unwrap();
        let camera = ds.camera(options).unwrap();
        distributed::render(c, &ds, options, backend, &camera, &Quiet).unwrap()
    });
    assert!(frames[1..].iter().all(Option::is_none), "only rank 0 has the frame");
    frames.swap_remove(0).expect("rank 0's frame")
}

/// The distributed frame of `mesh` cut by `method` is the single process's; returns the most runs
/// any rank's pixel had.
fn assert_same(mesh: &TetMesh, ranks: u32, method: PartitionMethod, scene_options: &SceneOptions, options: &RenderOptions, what: &str) -> usize {
    let part_of = partition(mesh, ranks, method).unwrap();
    let frame = distributed_frame(ranks, scene_options, options, |c| LocalPiece::of_mesh(mesh, "whole", &part_of, tetvr::distributed::Comm::rank(c)).unwrap());
    let whole = single(mesh, scene_options, options);
    compare(&frame, &whole, what)
}

fn compare(frame: &Frame, whole: &Frame, what: &str) -> usize {
    let d = frame.image.diff(&whole.image).unwrap();
    let ranks = frame.stats.ranks.as_ref().expect("per-rank stats");
    let most = ranks.iter().map(|r| r.max_runs_per_pixel).max().unwrap();
    eprintln!("{what}: RMSE {:.2e}, max {:.2e}; up to {most} runs a pixel", d.rmse, d.max_abs);
    assert!(d.rmse <= MAX_RMSE, "{what}: {d:?}");
    assert!(ranks.iter().all(|r| r.lost_rays == 0 && r.stuck_rays == 0), "{what}: {ranks:?}");
    assert_eq!(frame.lost_rays, Some(0), "{what}");
    assert_eq!(frame.stats.tets, whole.stats.tets, "{what}");
    assert_eq!(frame.stats.range, whole.stats.range, "{what}: the range is the whole field's");
    let unit = (frame.stats.opacity_unit / whole.stats.opacity_unit - 1.0).abs();
    // Pieces hold their points relative to their own origins, in f32: volumes and areas differ in the last bits.
    assert!(unit < 1e-7, "{what}: opacity unit {} against {}", frame.stats.opacity_unit, whole.stats.opacity_unit);
    assert!(whole.image.pixels.iter().any(|p| p[3] > 0.05), "{what}: the picture has something in it");
    most
}

fn load(path: &std::path::Path, field: &str) -> TetMesh {
    tetvr::load(path, &FieldSelection::Names(vec![field.into()])).unwrap()
}

fn field(name: &str) -> SceneOptions {
    SceneOptions { field: Some(name.into()), ..SceneOptions::default() }
}

#[test]
fn fixtures_cut_by_bisection_render_as_the_whole() {
    for (name, f) in [("sphere.vtu", "wave"), ("holed_block.vtu", "wave"), ("nested_shells.vtu", "radius")] {
        let mesh = load(&fixture(name), f);
        for ranks in [2, 3] {
            assert_same(&mesh, ranks, PartitionMethod::Rcb, &field(f), &options(40), &format!("{name} into {ranks}"));
        }
    }
}

/// The outline and the surface are the whole mesh's boundary: no lines or grey faces where the
/// pieces meet, and feature edges whose faces lie on two ranks turn as in the whole.
#[test]
fn context_layers_are_drawn_on_the_meshs_boundary_only() {
    let mesh = load(&fixture("torus.vtu"), "wave");
    for context in [ContextKind::Outline, ContextKind::Surface] {
        let scene = SceneOptions { context: Some(context), ..field("wave") };
        for (ranks, method) in [(2, PartitionMethod::Rcb), (3, PartitionMethod::Random { seed: 5 })] {
            assert_same(&mesh, ranks, method, &scene, &options(48), &format!("torus, {context:?}, {method:?} into {ranks}"));
        }
    }
}

/// Ranks walking on the GPU (`raycast_runs`) give the CPU ranks' picture within the GPU's bounds:
/// interfaces drawn as no context, isosurfaces, and post.vtk at random, whose pixels have more runs
/// than the first pass has room for (walked again, counted in each rank's stats).
#[cfg(feature = "gpu")]
#[test]
fn gpu_ranks_render_as_the_cpu_ranks() {
    let Some(gpu) = common::gpu_backend() else { return };
    let torus = load(&fixture("torus.vtu"), "wave");
    let (lo, hi) = torus.field("wave").unwrap().range();
    let iso = tetvr::render::scene::parse_iso(&format!("{}:orange:0.7", lo + 0.6 * (hi - lo))).unwrap();
    let mut cases = vec![
        (torus.clone(), 2, PartitionMethod::Rcb, SceneOptions { context: Some(ContextKind::Outline), ..field("wave") }, "torus halves, outline"),
        (torus, 3, PartitionMethod::Random { seed: 5 }, SceneOptions { context: Some(ContextKind::Surface), isosurfaces: Some(vec![iso]), ..field("wave") }, "torus at random into 3, surface and an isosurface"),
    ];
    if let Some(post) = shared_data("post.vtk") {
        cases.push((load(&post, "Pressure"), 3, PartitionMethod::Random { seed: 11 }, field("Pressure"), "post.vtk at random into 3"));
    }
    for (mesh, ranks, method, scene, what) in cases {
        let part_of = partition(&mesh, ranks, method).unwrap();
        let piece = |c: &LocalComm| LocalPiece::of_mesh(&mesh, "whole", &part_of, tetvr::distributed::Comm::rank(c)).unwrap();
        let on_gpu = distributed_frame_on(&gpu, ranks, &scene, &options(24), piece);
        let on_cpu = distributed_frame(ranks, &scene, &options(24), piece);
        let d = on_gpu.image.diff(&on_cpu.image).unwrap();
        let stats = on_gpu.stats.ranks.as_ref().unwrap();
        let overflowed: usize = stats.iter().map(|r| r.overflowed_pixels).sum();
        eprintln!("{what}: GPU ranks against CPU ranks: RMSE {:.2e}, max {:.2e}; {overflowed} pixels walked twice", d.rmse, d.max_abs);
        assert!(d.rmse <= 1e-4 && d.max_abs <= 2.0 / 255.0, "{what}: {d:?}");
        assert!(stats.iter().all(|r| r.backend.starts_with("gpu") && r.lost_rays == 0 && r.stuck_rays == 0), "{what}: {stats:?}");
        let most = stats.iter().map(|r| r.max_runs_per_pixel).max().unwrap();
        assert_eq!(overflowed > 0, most > tetvr::gpu::RUN_SLOTS as usize, "{what}: pixels past the first pass's room are counted ({most} runs at most)");
        assert!(on_cpu.stats.ranks.as_ref().unwrap().iter().all(|r| r.backend == "cpu" && r.overflowed_pixels == 0));
    }
}

#[test]
fn isosurfaces_and_percentile_ranges_render_as_the_whole() {
    let mesh = load(&fixture("sphere.vtu"), "wave");
    let (lo, hi) = mesh.field("wave").unwrap().range();
    let at = |f: f32| (lo + f * (hi - lo)) as f64;
    let isos = vec![tetvr::render::scene::parse_iso(&format!("{}:orange", at(0.7))).unwrap(), tetvr::render::scene::parse_iso(&format!("{}:#3366ff:0.4", at(0.35))).unwrap()];
    let scene = SceneOptions { isosurfaces: Some(isos), range: Some((RangeEnd::Percentile(5.0), RangeEnd::Percentile(95.0))), ..field("wave") };
    assert_same(&mesh, 3, PartitionMethod::Random { seed: 9 }, &scene, &options(40), "sphere with isosurfaces, p5:p95, at random into 3");
}

#[test]
fn post_at_random_and_kiefer_by_bisection_render_as_the_whole() {
    if let Some(post) = shared_data("post.vtk") {
        let mesh = load(&post, "Pressure");
        let most = assert_same(&mesh, 3, PartitionMethod::Random { seed: 11 }, &field("Pressure"), &options(32), "post.vtk at random into 3");
        assert!(most > 20, "a random partition cuts each ray into many runs ({most})");
    }
    if let Some(kiefer) = shared_data("kiefer/dataset.vtu") {
        let f = "Equivalent (von-Mises) Stress (psi)";
        let mesh = load(&kiefer, f);
        let scene = SceneOptions { range: Some((RangeEnd::Percentile(2.0), RangeEnd::Percentile(98.0))), context: Some(ContextKind::Outline), ..field(f) };
        assert_same(&mesh, 2, PartitionMethod::Rcb, &scene, &options(40), "kiefer by bisection into 2, p2:p98, outline");
        // On points: a point on an interface takes the cells of every rank around it.
        let scene = SceneOptions { cell_to_point: true, ..field(f) };
        assert_same(&mesh, 3, PartitionMethod::Random { seed: 7 }, &scene, &options(40), "kiefer's cells to points, at random into 3");
    }
}

/// A `.pvtu` read piece by piece, each rank only its own: with global point ids, and with the ids
/// removed from the index (interface points then meet by their exact coordinates).
#[test]
fn a_pvtu_read_by_pieces_renders_as_the_whole() {
    let mesh = load(&fixture("holed_block.vtu"), "wave");
    let dir = tempfile::tempdir().unwrap();
    let index = dir.path().join("block.pvtu");
    let part_of = partition(&mesh, 5, PartitionMethod::Rcb).unwrap();
    tetvr::io::write_pvtu(&index, &mesh, &part_of, 5, Default::default()).unwrap();
    let text = std::fs::read_to_string(&index).unwrap();
    assert!(text.contains("GlobalIds="), "the index names its ids");
    let without = dir.path().join("block-no-ids.pvtu");
    std::fs::write(&without, text.replace("GlobalIds=", "Unused=")).unwrap();
    let scene = SceneOptions { context: Some(ContextKind::Outline), ..field("wave") };
    let whole = {
        let scene_whole = Scene::new(Input::load(&index, &FieldSelection::All, TimeStep::First).unwrap(), &scene).unwrap();
        let renderer = Renderer::new(&scene_whole, &options(40), &Backend::Cpu).unwrap();
        renderer.render(&renderer.camera().unwrap(), &Quiet).unwrap()
    };
    for path in [&index, &without] {
        for ranks in [2, 3] {
            let frame = distributed_frame(ranks, &scene, &options(40), |c| LocalPiece::read(c, path, &FieldSelection::Names(vec!["wave".into()]), TimeStep::First).unwrap());
            let read = &frame.stats.ranks.as_ref().unwrap()[0].read;
            assert!(read.starts_with("pieces 0-") || read.starts_with("piece 0 of"), "{read}");
            compare(&frame, &whole, &format!("{} on {ranks} ranks", path.display()));
        }
    }
}

#[test]
fn a_failure_on_one_rank_ends_every_rank_with_its_message() {
    let dir = tempfile::tempdir().unwrap();
    let index = dir.path().join("block.pvtu");
    let mesh = load(&fixture("holed_block.vtu"), "wave");
    let part_of = partition(&mesh, 3, PartitionMethod::Rcb).unwrap();
    let pieces = tetvr::io::write_pvtu(&index, &mesh, &part_of, 3, Default::default()).unwrap();
    std::fs::write(&pieces[2], b"<VTKFile type=\"UnstructuredGrid\"><Unfinished").unwrap();
    let out = LocalComm::run(3, |c| {
        let piece = LocalPiece::read(c, &index, &FieldSelection::All, TimeStep::First);
        tetvr::distributed::CommExt::agree(c, piece).map(|_| ()).unwrap_err().to_string()
    });
    for message in out {
        assert!(message.starts_with("rank 2: ") && message.contains("block_2.vtu"), "{message}");
    }
    // More ranks than pieces: said before anything is read.
    let out = LocalComm::run(4, |c| LocalPiece::read(c, &index, &FieldSelection::All, TimeStep::First).map(|_| ()).unwrap_err().to_string());
    assert!(out[0].contains("3 pieces for 4 ranks"), "{}", out[0]);
}

/// Each rank's piece of the isosurface welded on rank 0 by global keys: the single process's
/// surface (the same triangles, by their corners' positions; closed where it is closed).
#[test]
fn isosurface_pieces_weld_into_the_single_process_surface() {
    let mesh = load(&fixture("torus.vtu"), "wave");
    let (lo, hi) = mesh.field("wave").unwrap().range();
    let isovalues = [lo + 0.3 * (hi - lo), lo + 0.7 * (hi - lo)];
    let options = tetvr::render::IsoOptions::default();
    let (whole, stats) = tetvr::render::isosurface(&mesh, "wave", &isovalues, &options, &Backend::Cpu).unwrap();
    // A triangle by its corners' indices, rotated to start at the least (orientation kept).
    let canonical = |t: [u32; 3]| {
        let m = (0..3).min_by_key(|&k| t[k]).unwrap();
        [t[m], t[(m + 1) % 3], t[(m + 2) % 3]]
    };
    let mut whole_triangles: Vec<[u32; 3]> = whole.triangles.iter().map(|&t| canonical(t)).collect();
    whole_triangles.sort_unstable();
    for (ranks, method) in [(2, PartitionMethod::Rcb), (3, PartitionMethod::Random { seed: 3 })] {
        let part_of = partition(&mesh, ranks, method).unwrap();
        let origin = mesh.origin();
        let mut out = LocalComm::run(ranks, |c| {
            let piece = LocalPiece::of_mesh(&mesh, "torus", &part_of, tetvr::distributed::Comm::rank(c)).unwrap();
            tetvr::distributed::isosurface::isosurface(c, &piece, "wave", &isovalues, &options, origin).unwrap()
        });
        let (welded, report) = out.swap_remove(0).expect("rank 0 has the surface");
        let what = format!("{method:?} into {ranks}");
        assert_eq!(report.rank_triangles.iter().sum::<usize>(), whole.triangles.len(), "{what}");
        assert_eq!((welded.triangles.len(), welded.positions.len()), (whole.triangles.len(), whole.positions.len()), "{what}");
        assert_eq!(welded.is_closed(), stats.closed, "{what}: closed where the whole is");
        assert!((welded.area() / whole.area() - 1.0).abs() < 1e-6, "{what}");
        // Each welded vertex is one of the whole's (the nearest, within rounding); through that map
        // the triangles are the whole's, oriented alike.
        let at = |s: &tetvr::iso::IsoSurface, i: usize| glam::Vec3::from_array(s.positions[i]);
        let same: Vec<usize> = (0..welded.positions.len())
            .map(|i| (0..whole.positions.len()).min_by(|&a, &b| (at(&whole, a) - at(&welded, i)).length().total_cmp(&(at(&whole, b) - at(&welded, i)).length())).unwrap())
            .collect();
        let gap = (0..welded.positions.len()).map(|i| (at(&whole, same[i]) - at(&welded, i)).length()).fold(0.0f32, f32::max);
        assert!(gap < 1e-5, "{what}: a welded vertex {gap} from the whole's");
        let mut mapped: Vec<[u32; 3]> = welded.triangles.iter().map(|t| canonical(t.map(|c| same[c as usize] as u32))).collect();
        mapped.sort_unstable();
        assert!(mapped == whole_triangles, "{what}: the same triangles");
        let normal_gap = (0..welded.positions.len()).map(|i| (glam::Vec3::from_array(welded.normals[i]) - glam::Vec3::from_array(whole.normals[same[i]])).length()).fold(0.0f32, f32::max);
        assert!(normal_gap < 1e-4, "{what}: normals summed over every rank's tets ({normal_gap})");
    }
}

/// Two hexahedra in two pieces whose files list the shared face's corners in different orders: both
/// ranks cut the face along the same diagonal (the pieces' points are numbered in a global order
/// before splitting), so the face is an interface on both and the picture is the single process's.
#[test]
fn hexes_split_on_two_ranks_conform_across_the_interface() {
    let dir = tempfile::tempdir().unwrap();
    let piece = |name: &str, points: &[[f64; 3]], cell: [usize; 8]| {
        let xyz: Vec<String> = points.iter().map(|p| format!("{} {} {}", p[0], p[1], p[2])).collect();
        let f: Vec<String> = points.iter().map(|p| format!("{}", p[0] + 0.3 * p[1] * p[2])).collect();
        let conn: Vec<String> = cell.iter().map(|c| c.to_string()).collect();
        std::fs::write(
            dir.path().join(name),
            format!(
                r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian"><UnstructuredGrid><Piece NumberOfPoints="8" NumberOfCells="1">
<PointData><DataArray type="Float32" Name="f" format="ascii">{}</DataArray></PointData>
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">{}</DataArray></Points>
<Cells><DataArray type="Int64" Name="connectivity" format="ascii">{}</DataArray><DataArray type="Int64" Name="offsets" format="ascii">8</DataArray><DataArray type="UInt8" Name="types" format="ascii">12</DataArray></Cells>
</Piece></UnstructuredGrid></VTKFile>"#,
                f.join(" "),
                xyz.join(" "),
                conn.join(" ")
            ),
        )
        .unwrap();
    };
    // Hex A lists (1,0,0) first among the shared corners, hex B lists (1,1,0) first.
    piece("a.vtu", &[[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.], [0., 0., 1.], [1., 0., 1.], [1., 1., 1.], [0., 1., 1.]], [0, 1, 2, 3, 4, 5, 6, 7]);
    piece("b.vtu", &[[1., 1., 0.], [2., 0., 0.], [2., 1., 0.], [1., 0., 0.], [1., 0., 1.], [2., 0., 1.], [2., 1., 1.], [1., 1., 1.]], [3, 1, 2, 0, 4, 5, 6, 7]);
    let index = dir.path().join("hexes.pvtu");
    std::fs::write(
        &index,
        r#"<VTKFile type="PUnstructuredGrid" version="1.0"><PUnstructuredGrid GhostLevel="0"><PPointData><PDataArray type="Float32" Name="f"/></PPointData>
<PPoints><PDataArray type="Float64" NumberOfComponents="3"/></PPoints><Piece Source="a.vtu"/><Piece Source="b.vtu"/></PUnstructuredGrid></VTKFile>"#,
    )
    .unwrap();
    let all = FieldSelection::All;
    let counts = LocalComm::run(2, |c| {
        let piece = LocalPiece::read(c, &index, &all, TimeStep::First).unwrap();
        let adjacency = tetvr::FaceAdjacency::build(&piece.mesh).unwrap();
        let boundary = tetvr::distributed::interfaces::piece_boundary(c, &piece.mesh, &piece.keys, &adjacency, false).unwrap();
        (boundary.interface_count(), boundary.outer_faces.len())
    });
    assert_eq!(counts, vec![(2, 10), (2, 10)], "the shared quad is two interface triangles on each rank");
    let scene = SceneOptions { context: Some(ContextKind::Surface), ..field("f") };
    let whole = {
        let s = Scene::new(Input::load(&index, &all, TimeStep::First).unwrap(), &scene).unwrap();
        let r = Renderer::new(&s, &options(32), &Backend::Cpu).unwrap();
        r.render(&r.camera().unwrap(), &Quiet).unwrap()
    };
    let frame = distributed_frame(2, &scene, &options(32), |c| LocalPiece::read(c, &index, &all, TimeStep::First).unwrap());
    compare(&frame, &whole, "two hexes on two ranks");
}
