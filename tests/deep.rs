//! Deep compositing (`render::deep`): a mesh cut into pieces, each piece ray cast alone into runs per
//! pixel, the runs of all pieces composited by depth, is the whole mesh's picture, for any partition:
//! slabs, bisection, every tet to a random piece, a torus cut through its hole, the eye inside.

mod common;

use common::{field_tf, fixture, shared_data, table};
use tetvr::camera::{Camera, Projection};
use tetvr::mesh::partition::{partition, piece, PartitionMethod};
use tetvr::progress::Quiet;
use tetvr::raycast::{Integrator, IsoLayer, RaycastSettings, Raycaster};
use tetvr::render::deep::{composite, DeepImage, TileOwners};
use tetvr::{FieldSelection, TetMesh};

/// The bound stated for issue 26: the distributed picture is the single process's within RMSE 1e-6.
const MAX_RMSE: f64 = 1e-6;

/// Cut `mesh` by `method` into `parts`, walk each piece into runs, composite; compare with the whole
/// mesh walked at once (the same table, no early termination). Returns the most runs a pixel had.
fn assert_deep_is_whole(mesh: &TetMesh, field: &str, camera: &Camera, parts: u32, method: PartitionMethod, what: &str) -> usize {
    assert_deep_is_whole_with(mesh, field, camera, parts, method, &[], what)
}

/// The same with isosurfaces drawn in the volume (each piece draws its own crossings).
fn assert_deep_is_whole_with(mesh: &TetMesh, field: &str, camera: &Camera, parts: u32, method: PartitionMethod, isos: &[IsoLayer], what: &str) -> usize {
    let tf = field_tf(mesh, field);
    let table = table(mesh, field, &tf);
    let settings = RaycastSettings { early_termination: 1.0, ..Default::default() };
    let (whole, whole_stats) = caster(mesh, field, isos).render(camera, Integrator::Table(&table), settings.clone(), &Quiet);
    let part_of = partition(mesh, parts, method).unwrap();
    let mut deep: Vec<DeepImage> = Vec::new();
    for p in 0..parts {
        let (piece_mesh, _) = piece(mesh, &part_of, p).unwrap();
        let (runs, stats) = caster(&piece_mesh, field, isos).render_runs(camera, Integrator::Table(&table), settings.clone(), &Quiet);
        assert_eq!((stats.lost_rays, stats.stuck_rays), (0, 0), "{what}: piece {p}");
        deep.push(runs);
    }
    let image = composite(&deep).unwrap();
    let d = image.diff(&whole).unwrap();
    let most = deep.iter().map(DeepImage::max_runs_per_pixel).sum::<usize>();
    eprintln!("{what}: RMSE {:.2e}, max {:.2e}; up to {most} runs a pixel; {} KiB of runs", d.rmse, d.max_abs, deep.iter().map(DeepImage::bytes).sum::<usize>() / 1024);
    assert!(d.rmse <= MAX_RMSE, "{what}: {d:?}");
    assert_eq!(whole_stats.lost_rays, 0, "{what}");
    assert!(whole.pixels.iter().any(|p| p[3] > 0.05), "{what}: the picture has something in it");
    // Every piece is in the picture: without the last one it is another picture.
    let missing = composite(&deep[..deep.len() - 1]).unwrap().diff(&whole).unwrap();
    assert!(missing.max_abs > 1e-3, "{what}: the last piece changes nothing ({missing:?})");
    most
}

fn caster<'m>(mesh: &'m TetMesh, field: &str, isos: &[IsoLayer]) -> Raycaster<'m> {
    Raycaster::new(mesh, field).unwrap().with_isosurfaces(isos.to_vec()).unwrap()
}

fn load(path: &std::path::Path, field: &str) -> TetMesh {
    tetvr::load(path, &FieldSelection::Names(vec![field.into()])).unwrap()
}

#[test]
fn fixtures_cut_in_slabs_and_by_bisection_composite_into_the_whole() {
    for (name, field) in [("sphere.vtu", "wave"), ("holed_block.vtu", "wave"), ("nested_shells.vtu", "radius"), ("slivers.vtu", "wave")] {
        let mesh = load(&fixture(name), field);
        let camera = Camera::framing(mesh.bounds(), 30.0, 20.0, Projection::Perspective { fov_y_deg: 30.0 }, 40, 40);
        for parts in [2, 3, 5] {
            assert_deep_is_whole(&mesh, field, &camera, parts, PartitionMethod::Rcb, &format!("{name} by bisection into {parts}"));
        }
        let ortho = Camera::framing(mesh.bounds(), 120.0, -15.0, Projection::Orthographic { half_height: 1.2 }, 40, 40);
        assert_deep_is_whole(&mesh, field, &ortho, 2, PartitionMethod::Rcb, &format!("{name} orthographic"));
    }
}

#[test]
fn a_torus_cut_through_its_hole_composites_into_the_whole() {
    let mesh = load(&fixture("torus.vtu"), "wave");
    // Down the axis through the hole, and from the side: each half is a C, non-convex.
    for (az, el) in [(0.0, 89.0), (90.0, 10.0)] {
        let camera = Camera::framing(mesh.bounds(), az, el, Projection::Perspective { fov_y_deg: 30.0 }, 48, 48);
        assert_deep_is_whole(&mesh, "wave", &camera, 2, PartitionMethod::Rcb, &format!("torus halves, azimuth {az}"));
    }
}

#[test]
fn every_tet_to_a_random_piece_composites_into_the_whole() {
    let Some(post) = shared_data("post.vtk") else { return };
    let mesh = load(&post, "Pressure");
    let camera = Camera::framing(mesh.bounds(), 30.0, 20.0, Projection::Perspective { fov_y_deg: 30.0 }, 32, 32);
    let most = assert_deep_is_whole(&mesh, "Pressure", &camera, 3, PartitionMethod::Random { seed: 11 }, "post.vtk at random into 3");
    assert!(most > 20, "a random partition cuts each ray into many runs ({most})");
}

#[test]
fn kiefers_cell_field_cut_by_bisection_composites_into_the_whole() {
    let Some(path) = shared_data("kiefer/dataset.vtu") else { return };
    let field = "Equivalent (von-Mises) Stress (psi)";
    let mesh = load(&path, field);
    let camera = Camera::framing(mesh.bounds(), 50.0, 25.0, Projection::Perspective { fov_y_deg: 30.0 }, 40, 32);
    assert_deep_is_whole(&mesh, field, &camera, 3, PartitionMethod::Rcb, "kiefer by bisection into 3");
}

#[test]
fn an_eye_inside_the_mesh_composites_into_the_whole() {
    let mesh = tetvr::mesh::generate::structured_grid([8, 8, 8], tetvr::mesh::generate::GridSplit::Five, tetvr::mesh::generate::structured::wavelet);
    let camera = Camera::look_at(glam::DVec3::new(0.1, -0.3, 0.05), glam::DVec3::new(0.2, 0.5, 0.1), glam::DVec3::Z, Projection::Perspective { fov_y_deg: 80.0 }, 32, 32).unwrap();
    for method in [PartitionMethod::Rcb, PartitionMethod::Random { seed: 2 }] {
        assert_deep_is_whole(&mesh, "f", &camera, 4, method, &format!("eye inside, {method:?}"));
    }
}

#[test]
fn isosurfaces_inside_the_volume_composite_into_the_whole() {
    let mesh = load(&fixture("torus.vtu"), "wave");
    let (lo, hi) = mesh.field("wave").unwrap().range();
    let at = |f: f32| (lo + f * (hi - lo)) as f64;
    let isos = [IsoLayer { value: at(0.7), color: [0.9, 0.5, 0.1], opacity: 1.0 }, IsoLayer { value: at(0.35), color: [0.2, 0.3, 0.9], opacity: 0.4 }];
    let camera = Camera::framing(mesh.bounds(), 20.0, 35.0, Projection::Perspective { fov_y_deg: 30.0 }, 48, 48);
    for (parts, method) in [(2, PartitionMethod::Rcb), (3, PartitionMethod::Random { seed: 4 })] {
        assert_deep_is_whole_with(&mesh, "wave", &camera, parts, method, &isos, &format!("torus with two isosurfaces, {method:?} into {parts}"));
    }
}

/// Each piece's runs sent to the tiles' owners (as MPI's all-to-all would carry them), composited
/// there and gathered: the same picture as compositing everything in one place, bit for bit.
#[test]
fn runs_sent_to_interleaved_tile_owners_composite_into_the_same_picture() {
    let mesh = load(&fixture("holed_block.vtu"), "wave");
    let camera = Camera::framing(mesh.bounds(), 30.0, 20.0, Projection::Perspective { fov_y_deg: 30.0 }, 45, 37);
    let tf = field_tf(&mesh, "wave");
    let table = table(&mesh, "wave", &tf);
    let settings = RaycastSettings { early_termination: 1.0, ..Default::default() };
    for (ranks, tile) in [(3u32, 16u32), (2, 7), (4, 64)] {
        let part_of = partition(&mesh, ranks, PartitionMethod::Random { seed: ranks as u64 }).unwrap();
        let deep: Vec<DeepImage> = (0..ranks)
            .map(|p| {
                let (piece_mesh, _) = piece(&mesh, &part_of, p).unwrap();
                caster(&piece_mesh, "wave", &[]).render_runs(&camera, Integrator::Table(&table), settings.clone(), &Quiet).0
            })
            .collect();
        let owners = TileOwners::new(camera.width, camera.height, tile, ranks).unwrap();
        // messages[sender][owner]
        let messages: Vec<Vec<Vec<u8>>> = deep.iter().map(|d| (0..ranks).map(|o| owners.encode_for(d, o).unwrap()).collect()).collect();
        let owned: Vec<Vec<[f32; 4]>> = (0..ranks).map(|o| owners.composite_owned(o, &messages.iter().map(|m| m[o as usize].clone()).collect::<Vec<_>>()).unwrap()).collect();
        let image = owners.assemble(&owned).unwrap();
        assert_eq!(image, composite(&deep).unwrap(), "{ranks} ranks, tiles of {tile}");
        // A short or padded message names its sender.
        let mut bad: Vec<Vec<u8>> = messages.iter().map(|m| m[0].clone()).collect();
        let short = bad[1].len() - 3;
        bad[1].truncate(short);
        let e = owners.composite_owned(0, &bad).unwrap_err().to_string();
        assert!(e.contains("rank 1's runs for rank 0"), "{e}");
        bad[1] = messages[1][0].iter().copied().chain([0u8; 5]).collect();
        let e = owners.composite_owned(0, &bad).unwrap_err().to_string();
        assert!(e.contains("rank 1 sent rank 0 5 bytes past"), "{e}");
    }
}

/// The GPU walk's runs (`raycast_runs`) are the CPU walk's: the same count in every pixel, the same
/// depths and colours within the GPU's f32 bounds, on pieces cut at random (many runs a pixel) and
/// a torus cut through its hole with isosurfaces. A first pass with room for one run a pixel counts
/// the pixels that had more and walks again: the runs are those of a first pass with room for all.
#[cfg(feature = "gpu")]
#[test]
fn the_gpu_walk_keeps_the_cpu_walks_runs() {
    use tetvr::gpu::{GpuRaycaster, GpuTable, TableKind};
    let Some(gpu) = common::gpu() else { return };
    let torus = load(&fixture("torus.vtu"), "wave");
    let (lo, hi) = torus.field("wave").unwrap().range();
    let isos = [IsoLayer { value: (lo + 0.6 * (hi - lo)) as f64, color: [0.9, 0.5, 0.1], opacity: 0.8 }];
    let block = load(&fixture("holed_block.vtu"), "wave");
    let cases: [(&TetMesh, &[IsoLayer], u32, PartitionMethod, &str); 2] = [(&block, &[], 3, PartitionMethod::Random { seed: 3 }, "holed block at random into 3"), (&torus, &isos, 2, PartitionMethod::Rcb, "torus halves with an isosurface")];
    for (mesh, isos, parts, method, what) in cases {
        let camera = Camera::framing(mesh.bounds(), 30.0, 25.0, Projection::Perspective { fov_y_deg: 30.0 }, 24, 20);
        let tf = field_tf(mesh, "wave");
        let table = table(mesh, "wave", &tf);
        let gpu_table = GpuTable::upload(gpu, &table, TableKind::Buffer).unwrap();
        let settings = RaycastSettings { early_termination: 1.0, ..Default::default() };
        let part_of = partition(mesh, parts, method).unwrap();
        let (mut cpu_pieces, mut gpu_pieces, mut overflowed) = (Vec::new(), Vec::new(), 0);
        for p in 0..parts {
            let (piece_mesh, _) = piece(mesh, &part_of, p).unwrap();
            let caster = caster(&piece_mesh, "wave", isos);
            let (cpu, _) = caster.render_runs(&camera, Integrator::Table(&table), settings.clone(), &Quiet);
            let walk = GpuRaycaster::new(gpu, &caster).unwrap();
            let (roomy, stats, none) = walk.render_runs(&camera, &gpu_table, settings.clone(), 64).unwrap();
            let (tight, _, some) = walk.render_runs(&camera, &gpu_table, settings.clone(), 1).unwrap();
            assert_eq!((stats.render.lost_rays, stats.render.stuck_rays, none), (0, 0, 0), "{what}: piece {p}");
            assert_eq!(tight, roomy, "{what}: piece {p}: the second pass's runs are the roomy pass's");
            assert_eq!(roomy.offsets, cpu.offsets, "{what}: piece {p}: every pixel has the CPU's count of runs");
            let far = cpu.runs.iter().map(|r| r.t_out).fold(0.0, f64::max);
            for (g, c) in roomy.runs.iter().zip(&cpu.runs) {
                assert!((g.t_in - c.t_in).abs() <= 1e-5 * far && (g.t_out - c.t_out).abs() <= 1e-5 * far, "{what}: piece {p}: {g:?} against {c:?}");
                assert!((0..4).all(|k| (g.rgba[k] - c.rgba[k]).abs() <= 2.0 / 255.0), "{what}: piece {p}: {g:?} against {c:?}");
            }
            overflowed += some;
            cpu_pieces.push(cpu);
            gpu_pieces.push(roomy);
        }
        assert!(overflowed > 0, "{what}: some pixel has two runs");
        let d = composite(&gpu_pieces).unwrap().diff(&composite(&cpu_pieces).unwrap()).unwrap();
        eprintln!("{what}: GPU runs composited against the CPU's: RMSE {:.2e}, max {:.2e}; {overflowed} pixels walked twice", d.rmse, d.max_abs);
        assert!(d.rmse <= 1e-4 && d.max_abs <= 2.0 / 255.0, "{what}: {d:?}");
    }
}

/// Runs that do not fit the device's largest binding even laid out exactly are refused, with how
/// many pixels overflowed and what the runs needed: never dropped.
#[cfg(feature = "gpu")]
#[test]
fn runs_past_the_devices_largest_binding_are_refused_by_count() {
    use tetvr::gpu::{GpuContext, GpuRaycaster, GpuTable, TableKind};
    use tetvr::optics::preintegration::TableSize;
    use tetvr::optics::PreintegrationTable;
    let Some(mut gpu) = GpuContext::for_tests() else { return };
    let mesh = tetvr::mesh::generate::structured_grid([3, 3, 3], tetvr::mesh::generate::GridSplit::Five, tetvr::mesh::generate::structured::wavelet);
    // Close enough that every ray meets the piece, most of them more than once.
    let (lo, hi) = mesh.bounds();
    let centre = (lo + hi) / 2.0;
    let eye = centre + glam::DVec3::new(0.3, 0.2, 1.0) * 0.8 * (hi - lo).length();
    let camera = Camera::look_at(eye, centre, glam::DVec3::Y, Projection::Perspective { fov_y_deg: 20.0 }, 48, 48).unwrap();
    // Room for one run a pixel, no more.
    gpu.limits.max_storage_buffer_binding_size = 48 * 48 * 32;
    let (lo, hi) = mesh.field("f").unwrap().range();
    let table = PreintegrationTable::build(&field_tf(&mesh, "f"), (lo as f64, hi as f64), mesh.longest_edge(), TableSize { scalar: 8, length: 4 }).unwrap();
    let part_of = partition(&mesh, 2, PartitionMethod::Random { seed: 1 }).unwrap();
    let (piece_mesh, _) = piece(&mesh, &part_of, 0).unwrap();
    let caster = caster(&piece_mesh, "f", &[]);
    let walk = GpuRaycaster::new(&gpu, &caster).unwrap();
    let settings = RaycastSettings { early_termination: 1.0, ..Default::default() };
    let e = walk.render_runs(&camera, &GpuTable::upload(&gpu, &table, TableKind::Buffer).unwrap(), settings, 4).unwrap_err().to_string();
    assert!(e.contains("pixels had more runs than the first pass's room of 1 a pixel") && e.contains("runs need") && e.contains("--backend cpu"), "{e}");
}
