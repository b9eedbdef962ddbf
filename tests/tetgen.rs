//! TetGen through the FFI shim: good input meshes correctly, bad input returns errors and the process
//! keeps running, concurrent callers stay correct. Skips (with a message) where TetGen is not linked;
//! CI builds with TETVR_REQUIRE_TETGEN=1 so it always runs there.

use tetvr::mesh::quality::tet_quality;
use tetvr::mesh::tetgen::{available, delaunay, mesh_surface, MeshingOptions};
use glam::DVec3;

fn skip() -> bool {
    if !available() {
        eprintln!("skipped: this build has no TetGen (install libtet1.5-dev and rebuild)");
    }
    !available()
}

/// An axis-aligned box surface, triangles oriented outward.
fn cube(origin: [f64; 3], size: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for k in 0..8u32 {
        p.push([origin[0] + size * (k & 1) as f64, origin[1] + size * (k >> 1 & 1) as f64, origin[2] + size * (k >> 2 & 1) as f64]);
    }
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let tris = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    (p, tris)
}

/// An icosphere of radius 1 (subdivided icosahedron), outward triangles.
fn icosphere(levels: u32) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p: Vec<DVec3> = [[-1.0, t, 0.0], [1.0, t, 0.0], [-1.0, -t, 0.0], [1.0, -t, 0.0], [0.0, -1.0, t], [0.0, 1.0, t], [0.0, -1.0, -t], [0.0, 1.0, -t], [t, 0.0, -1.0], [t, 0.0, 1.0], [-t, 0.0, -1.0], [-t, 0.0, 1.0]]
        .iter()
        .map(|v| DVec3::from_array(*v).normalize())
        .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::new();
        for tri in &f {
            let m: Vec<u32> = (0..3)
                .map(|k| {
                    let (a, b) = (tri[k].min(tri[(k + 1) % 3]), tri[k].max(tri[(k + 1) % 3]));
                    *mid.entry((a, b)).or_insert_with(|| {
                        p.push(((p[a as usize] + p[b as usize]) * 0.5).normalize());
                        (p.len() - 1) as u32
                    })
                })
                .collect();
            next.extend([[tri[0], m[0], m[2]], [tri[1], m[1], m[0]], [tri[2], m[2], m[1]], [m[0], m[1], m[2]]]);
        }
        f = next;
    }
    (p.iter().map(|v| v.to_array()).collect(), f)
}

fn enclosed_volume(p: &[[f64; 3]], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| DVec3::from_array(p[i as usize]));
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

fn tet_volumes(points: &[[f64; 3]], tets: &[[u32; 4]]) -> Vec<f64> {
    tets.iter().map(|t| tet_quality(t.map(|i| DVec3::from_array(points[i as usize]))).volume).collect()
}

#[test]
fn unit_cube_and_sphere_volumes_sum_to_the_enclosed_volume_with_positive_tets() {
    if skip() {
        return;
    }
    let opts = MeshingOptions { radius_edge: Some(1.414), min_dihedral: None, max_volume: Some(0.01) };
    let surfaces = [("cube", cube([0.0; 3], 1.0)), ("sphere", icosphere(2))];
    for (name, (p, t)) in surfaces {
        let m = mesh_surface(&p, &t, &opts).unwrap();
        let vols = tet_volumes(&m.points, &m.tets);
        assert!(vols.iter().all(|&v| v > 0.0), "{name}: a tet is not positively oriented");
        let total: f64 = vols.iter().sum();
        let expected = enclosed_volume(&p, &t);
        assert!((total - expected).abs() < 1e-9 * expected, "{name}: {total} vs {expected}");
        assert!(vols.iter().all(|&v| v <= 0.01 * (1.0 + 1e-9)), "{name}: volume bound");
        // TetGen's radius-edge bound: circumradius / shortest edge <= 1.414 for every tet it refined.
        let ratios: Vec<f64> = m
            .tets
            .iter()
            .map(|t| {
                let c = t.map(|i| DVec3::from_array(m.points[i as usize]));
                let q = tet_quality(c);
                let shortest = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].iter().map(|&(a, b)| (c[a] - c[b]).length()).fold(f64::INFINITY, f64::min);
                let inradius = 3.0 * q.volume / (0..4).map(|f| { let v: Vec<DVec3> = (0..4).filter(|&k| k != f).map(|k| c[k]).collect(); (v[1] - v[0]).cross(v[2] - v[0]).length() / 2.0 }).sum::<f64>();
                let circumradius = 3.0 * inradius / q.radius_ratio;
                circumradius / shortest
            })
            .collect();
        // TetGen meets the bound in the interior; next to a curved input surface it keeps the given
        // boundary triangles, whose tets can exceed it slightly. The cube has no such tets.
        let over = ratios.iter().filter(|&&r| r > 1.414 * 1.001).count();
        let worst = ratios.iter().copied().fold(0.0, f64::max);
        if name == "cube" {
            assert_eq!(over, 0, "cube: worst radius-edge ratio {worst}");
        }
        assert!(over * 50 <= ratios.len() && worst < 2.0, "{name}: {over} of {} tets over the bound, worst {worst}", ratios.len());
    }
}

#[test]
fn bad_inputs_return_errors_and_the_process_keeps_running() {
    if skip() {
        return;
    }
    let opts = MeshingOptions::default();
    // Two overlapping cubes in one surface: closed, but self-intersecting.
    let (mut p, mut t) = cube([0.0; 3], 1.0);
    let (p2, t2) = cube([0.5, 0.5, 0.5], 1.0);
    t.extend(t2.iter().map(|tri| tri.map(|v| v + 8)));
    p.extend(p2);
    let e = mesh_surface(&p, &t, &opts).unwrap_err().to_string();
    assert!(e.contains("intersects itself"), "{e}");
    // Open: one triangle missing.
    let (p, mut t) = cube([0.0; 3], 1.0);
    t.pop();
    let e = mesh_surface(&p, &t, &opts).unwrap_err().to_string();
    assert!(e.contains("not closed") && e.contains("belongs to 1 triangle"), "{e}");
    // Flat: TetGen itself would abort the process here.
    let flat: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, (i * i) as f64, 0.0]).collect();
    let e = delaunay(&flat, &[]).unwrap_err().to_string();
    assert!(e.contains("flat") && e.contains("along z"), "{e}");
    // Empty and out of range.
    assert!(mesh_surface(&[], &[], &opts).unwrap_err().to_string().contains("at least 4"));
    let (p, mut t) = cube([0.0; 3], 1.0);
    t[3][1] = 99;
    let e = mesh_surface(&p, &t, &opts).unwrap_err().to_string();
    assert!(e.contains("triangle 3: point index 99 out of range"), "{e}");
    // After all that, a good call still works.
    let (p, t) = cube([0.0; 3], 1.0);
    let m = mesh_surface(&p, &t, &opts).unwrap();
    assert!((tet_volumes(&m.points, &m.tets).iter().sum::<f64>() - 1.0).abs() < 1e-12);
}

#[test]
fn concurrent_calls_are_serialised_and_correct() {
    if skip() {
        return;
    }
    let serial: Vec<usize> = (1..=4)
        .map(|k| {
            let (p, t) = cube([0.0; 3], 1.0);
            mesh_surface(&p, &t, &MeshingOptions { max_volume: Some(0.01 / k as f64), ..Default::default() }).unwrap().tets.len()
        })
        .collect();
    let threads: Vec<_> = (1..=4)
        .map(|k| {
            std::thread::spawn(move || {
                let (p, t) = cube([0.0; 3], 1.0);
                let m = mesh_surface(&p, &t, &MeshingOptions { max_volume: Some(0.01 / k as f64), ..Default::default() }).unwrap();
                (m.tets.len(), tet_volumes(&m.points, &m.tets).iter().sum::<f64>())
            })
        })
        .collect();
    for (k, h) in threads.into_iter().enumerate() {
        let (n, volume) = h.join().unwrap();
        assert_eq!(n, serial[k]);
        assert!((volume - 1.0).abs() < 1e-12);
    }
}

#[test]
fn scattered_points_keep_their_values() {
    if skip() {
        return;
    }
    let f = |p: [f64; 3]| p[0] + 2.0 * p[1] - 3.0 * p[2] * p[2];
    let mut seed = 12345u64;
    let mut rand = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let points: Vec<[f64; 3]> = (0..500).map(|_| [rand(), rand(), rand()]).collect();
    let values: Vec<f64> = points.iter().map(|&p| f(p)).collect();
    let m = delaunay(&points, &[values]).unwrap();
    assert_eq!(m.points.len(), points.len());
    for (p, v) in m.points.iter().zip(&m.point_attributes[0]) {
        assert!((f(*p) - v).abs() < 1e-12);
    }
    assert!(tet_volumes(&m.points, &m.tets).iter().all(|&v| v > 0.0));
}

fn tetvr(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tetvr")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
}

fn write_surface(dir: &std::path::Path, p: &[[f64; 3]], t: &[[u32; 3]]) -> Vec<std::path::PathBuf> {
    let off = dir.join("cube.off");
    let mut s = format!("OFF\n{} {} 0\n", p.len(), t.len());
    p.iter().for_each(|v| s += &format!("{} {} {}\n", v[0], v[1], v[2]));
    t.iter().for_each(|f| s += &format!("3 {} {} {}\n", f[0], f[1], f[2]));
    std::fs::write(&off, s).unwrap();
    let obj = dir.join("cube.obj");
    let mut s = String::new();
    p.iter().for_each(|v| s += &format!("v {} {} {}\n", v[0], v[1], v[2]));
    t.iter().for_each(|f| s += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
    std::fs::write(&obj, s).unwrap();
    let ply = dir.join("cube.ply");
    let mut s = format!("ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n", p.len(), t.len());
    p.iter().for_each(|v| s += &format!("{} {} {}\n", v[0], v[1], v[2]));
    t.iter().for_each(|f| s += &format!("3 {} {} {}\n", f[0], f[1], f[2]));
    std::fs::write(&ply, s).unwrap();
    let stl = dir.join("cube.stl");
    let mut s = String::from("solid cube\n");
    for f in t {
        s += "facet normal 0 0 0\nouter loop\n";
        f.iter().for_each(|&i| s += &format!("vertex {} {} {}\n", p[i as usize][0], p[i as usize][1], p[i as usize][2]));
        s += "endloop\nendfacet\n";
    }
    s += "endsolid cube\n";
    std::fs::write(&stl, s).unwrap();
    vec![off, obj, ply, stl]
}

#[test]
fn tetvr_mesh_reads_every_surface_format_and_adds_fields() {
    if skip() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (p, t) = cube([0.0; 3], 1.0);
    for surface in write_surface(dir.path(), &p, &t) {
        let out = dir.path().join("out.vtu");
        let (code, text) = tetvr(&["mesh", surface.to_str().unwrap(), "-o", out.to_str().unwrap(), "--max-volume", "0.005", "--field", "g=x+2*y*z", "--field", "sin(x)"]);
        assert_eq!(code, 0, "{}: {text}", surface.display());
        let m = tetvr::load(&out, &tetvr::FieldSelection::All).unwrap();
        let volume: f64 = m.tets().iter().map(|&t| tetvr::mesh::tet_mesh::six_volume(m.positions(), t) / 6.0).sum();
        assert!((volume - 1.0).abs() < 1e-6, "{}: {volume}", surface.display());
        let (g, f) = (m.field("g").unwrap(), m.field("f").unwrap());
        for (i, q) in m.positions().iter().enumerate() {
            let w = glam::Vec3::from_array(*q).as_dvec3() + m.origin();
            assert!((g.values[i] as f64 - (w.x + 2.0 * w.y * w.z)).abs() < 1e-5);
            assert!((f.values[i] as f64 - w.x.sin()).abs() < 1e-5);
        }
    }
    let (code, text) = tetvr(&["mesh", dir.path().join("cube.off").to_str().unwrap(), "-o", "/tmp/x.vtu", "--field", "q=w*2"]);
    assert_eq!(code, 2);
    assert!(text.contains("unknown variable 'w'"), "{text}");
}

#[test]
fn tetvr_mesh_points_csv_and_sample_from() {
    if skip() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("samples.csv");
    let mut s = String::from("x,y,z,temp,rho\n");
    for i in 0..200 {
        let (x, y, z) = ((i as f64 * 0.37).fract(), (i as f64 * 0.61).fract(), (i as f64 * 0.83).fract());
        s += &format!("{x},{y},{z},{},{}\n", x + y * z, 2.0 * x - z);
    }
    std::fs::write(&csv, s).unwrap();
    let out = dir.path().join("samples.vtu");
    let (code, text) = tetvr(&["mesh", "--points", csv.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let m = tetvr::load(&out, &tetvr::FieldSelection::All).unwrap();
    let temp = m.field("temp").unwrap();
    for (i, q) in m.positions().iter().enumerate() {
        let w = glam::Vec3::from_array(*q).as_dvec3() + m.origin();
        assert!((temp.values[i] as f64 - (w.x + w.y * w.z)).abs() < 1e-5, "the value stays with its point");
    }
    // Resample the linear field rho onto a finer cube mesh inside the samples' hull: exact where inside.
    let (p, t) = cube([0.3, 0.3, 0.3], 0.4);
    let files = write_surface(dir.path(), &p, &t);
    let fine = dir.path().join("fine.vtu");
    let (code, text) = tetvr(&["mesh", files[0].to_str().unwrap(), "-o", fine.to_str().unwrap(), "--max-volume", "0.0005", "--sample-from", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{text}");
    let f = tetvr::load(&fine, &tetvr::FieldSelection::All).unwrap();
    let rho = f.field("rho").unwrap();
    for (i, q) in f.positions().iter().enumerate() {
        let w = glam::Vec3::from_array(*q).as_dvec3() + f.origin();
        assert!((rho.values[i] as f64 - (2.0 * w.x - w.z)).abs() < 1e-4, "{w}: {}", rho.values[i]);
    }
}
