//! Hexahedra, voxels and wedges split into tets without cracks, whatever the global vertex numbering.

use tetvr::mesh::build::build;
use tetvr::mesh::cell_type::{VTK_HEXAHEDRON, VTK_WEDGE};
use tetvr::mesh::tet_mesh::six_volume;
use tetvr::mesh::RawMesh;
use tetvr::FaceAdjacency;

/// A deterministic shuffle of 0..n (xorshift), so every diagonal pattern appears somewhere.
fn shuffled(n: usize, mut seed: u64) -> Vec<u64> {
    let mut v: Vec<u64> = (0..n as u64).collect();
    for i in (1..n).rev() {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        v.swap(i, (seed % (i as u64 + 1)) as usize);
    }
    v
}

/// An n^3 block of unit cells whose points are numbered in a shuffled order.
fn block(n: usize, seed: u64, mut cell: impl FnMut(&mut RawMesh, [u64; 8])) -> RawMesh {
    let p = n + 1;
    let label = shuffled(p * p * p, seed);
    let mut raw = RawMesh { points: vec![[0.0; 3]; p * p * p], ..Default::default() };
    for k in 0..p {
        for j in 0..p {
            for i in 0..p {
                raw.points[label[i + p * (j + p * k)] as usize] = [i as f64, j as f64, k as f64];
            }
        }
    }
    let id = |i: usize, j: usize, k: usize| label[i + p * (j + p * k)];
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let c = [
                    id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                    id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1),
                ];
                cell(&mut raw, c);
            }
        }
    }
    raw
}

fn check_block(raw: RawMesh, n: usize, what: &str) {
    let mesh = build(raw).unwrap();
    let adj = FaceAdjacency::build(&mesh).unwrap();
    // Crack-free: the only boundary faces are the block's outside, two triangles per outer square.
    assert_eq!(adj.boundary_faces().len(), 2 * 6 * n * n, "{what}");
    for &bf in adj.boundary_faces() {
        let (t, f) = ((bf / 4) as usize, (bf % 4) as usize);
        let c = mesh.corners(t);
        let face: Vec<_> = (0..4).filter(|&k| k != f).map(|k| c[k] + mesh.origin()).collect();
        let on_side = (0..3).any(|axis| {
            face.iter().all(|p| p[axis].abs() < 1e-9) || face.iter().all(|p| (p[axis] - n as f64).abs() < 1e-9)
        });
        assert!(on_side, "{what}: boundary face inside the block");
    }
    let volume: f64 = mesh.tets().iter().map(|&t| six_volume(mesh.positions(), t) / 6.0).sum();
    assert!((volume - (n * n * n) as f64).abs() < 1e-6, "{what}: volume {volume}");
    assert_eq!(mesh.report().inverted_fixed, 0, "{what}: the split tables give positive tets");
}

#[test]
fn hex_blocks_split_conformingly_for_any_numbering() {
    for seed in 1..=20 {
        check_block(block(3, seed, |raw, c| raw.push_cell(VTK_HEXAHEDRON, c)), 3, &format!("hex seed {seed}"));
    }
}

#[test]
fn voxel_blocks_split_conformingly() {
    for seed in 1..=5 {
        let raw = block(3, seed, |raw, c| raw.push_cell(11, [c[0], c[1], c[3], c[2], c[4], c[5], c[7], c[6]]));
        check_block(raw, 3, &format!("voxel seed {seed}"));
    }
}

#[test]
fn wedge_blocks_split_conformingly() {
    for seed in 1..=10 {
        // Each cube as two wedges sharing the quad through its diagonal 0-2 / 4-6.
        let raw = block(3, seed, |raw, c| {
            raw.push_cell(VTK_WEDGE, [c[0], c[1], c[2], c[4], c[5], c[6]]);
            raw.push_cell(VTK_WEDGE, [c[0], c[2], c[3], c[4], c[6], c[7]]);
        });
        check_block(raw, 3, &format!("wedge seed {seed}"));
    }
}

#[test]
fn mixed_hex_and_wedge_blocks_split_conformingly() {
    for seed in 1..=10 {
        // Columns alternate between hexes and wedge pairs: side faces are quads on both sides, while
        // the wedges' triangular tops meet only wedges (a hex above a wedge pair would be a
        // non-conforming input mesh, not a split problem).
        let mut cell = 0;
        let raw = block(3, seed, |raw, c| {
            let (i, j) = (cell % 3, (cell / 3) % 3);
            cell += 1;
            if (i + j) % 2 == 0 {
                raw.push_cell(VTK_HEXAHEDRON, c);
            } else {
                raw.push_cell(VTK_WEDGE, [c[0], c[1], c[2], c[4], c[5], c[6]]);
                raw.push_cell(VTK_WEDGE, [c[0], c[2], c[3], c[4], c[6], c[7]]);
            }
        });
        check_block(raw, 3, &format!("mixed seed {seed}"));
    }
}

#[test]
fn pyramid_blocks_split_conformingly() {
    use tetvr::mesh::cell_type::VTK_PYRAMID;
    for seed in 1..=10 {
        // Each cube as six pyramids on its faces around an added centre point.
        let raw = block(3, seed, |raw, c| {
            let centre = (0..3).map(|k| c.iter().map(|&v| raw.points[v as usize][k]).sum::<f64>() / 8.0).collect::<Vec<_>>();
            raw.points.push([centre[0], centre[1], centre[2]]);
            let apex = raw.points.len() as u64 - 1;
            // VTK orders a pyramid base so its right-hand normal points at the apex.
            for q in [[0, 1, 2, 3], [4, 7, 6, 5], [0, 4, 5, 1], [1, 5, 6, 2], [2, 6, 7, 3], [3, 7, 4, 0]] {
                raw.push_cell(VTK_PYRAMID, [c[q[0]], c[q[1]], c[q[2]], c[q[3]], apex]);
            }
        });
        check_block(raw, 3, &format!("pyramid seed {seed}"));
    }
}

/// A hexagon with regular pentagons on three alternate edges, extruded two layers: hexagonal and
/// pentagonal prisms sharing caps (between layers) and quads (hexagon to pentagon). Points numbered in
/// a shuffled order. Returns the cell soup and its volume.
fn prism_column(seed: u64) -> (RawMesh, f64) {
    use std::f64::consts::PI;
    let hexagon: Vec<[f64; 2]> = (0..6).map(|k| [(k as f64 * PI / 3.0).cos(), (k as f64 * PI / 3.0).sin()]).collect();
    let mut polygons = vec![hexagon.clone()];
    for e in [0, 2, 4] {
        // The regular pentagon on edge (e, e + 1), outward, corners in the hexagon's (counter-clockwise)
        // turning sense: it starts with the edge reversed, so the shared quad's corners match.
        let (a, b) = (hexagon[(e + 1) % 6], hexagon[e]);
        let mut p = vec![a, b];
        for k in 2..5 {
            let (q, r) = (p[k - 2], p[k - 1]);
            let (dx, dy) = (r[0] - q[0], r[1] - q[1]);
            let turn = 2.0 * PI / 5.0;
            p.push([r[0] + dx * turn.cos() - dy * turn.sin(), r[1] + dx * turn.sin() + dy * turn.cos()]);
        }
        polygons.push(p);
    }
    // Shared 2D points by their rounded coordinates, three levels z = 0, 1, 2.
    let mut plane: Vec<[f64; 2]> = Vec::new();
    let mut id = |p: [f64; 2]| -> usize {
        match plane.iter().position(|q| (q[0] - p[0]).abs() < 1e-9 && (q[1] - p[1]).abs() < 1e-9) {
            Some(i) => i,
            None => {
                plane.push(p);
                plane.len() - 1
            }
        }
    };
    let rings: Vec<Vec<usize>> = polygons.iter().map(|poly| poly.iter().map(|&p| id(p)).collect()).collect();
    let n = plane.len();
    let label = shuffled(3 * n, seed);
    let mut raw = RawMesh { points: vec![[0.0; 3]; 3 * n], ..Default::default() };
    for z in 0..3 {
        for (i, p) in plane.iter().enumerate() {
            raw.points[label[z * n + i] as usize] = [p[0], p[1], z as f64];
        }
    }
    let mut volume = 0.0;
    for ring in &rings {
        let area: f64 = (0..ring.len()).map(|k| {
            let (p, q) = (plane[ring[k]], plane[ring[(k + 1) % ring.len()]]);
            p[0] * q[1] - p[1] * q[0]
        }).sum::<f64>().abs() / 2.0;
        volume += 2.0 * area;
        let code = if ring.len() == 6 { 16 } else { 15 };
        for z in 0..2 {
            let corners = ring.iter().map(|&i| label[z * n + i]).chain(ring.iter().map(|&i| label[(z + 1) * n + i]));
            raw.push_cell(code, corners);
        }
    }
    (raw, volume)
}

#[test]
fn pentagonal_and_hexagonal_prisms_split_conformingly_around_their_centroids() {
    for seed in 1..=60u64 {
        let (raw, volume) = prism_column(seed * 0x9e37_79b9);
        let mesh = build(raw).unwrap();
        // 2 hexagonal prisms of 20 tets (8 cap and 12 side triangles), 6 pentagonal of 16.
        assert_eq!(mesh.tet_count(), 2 * 20 + 6 * 16, "seed {seed}");
        assert_eq!(mesh.report().prism_centroids_added, 8);
        let adj = FaceAdjacency::build(&mesh).unwrap();
        // Crack-free: of the 136 cell-face triangles, the 13 cap and 12 quad triangles between cells
        // pair up; the rest is the column's outside.
        assert_eq!(adj.boundary_faces().len(), 136 - 2 * 25, "seed {seed}");
        let v: f64 = mesh.tets().iter().map(|&t| six_volume(mesh.positions(), t) / 6.0).sum();
        assert!((v - volume).abs() < 1e-6 * volume, "seed {seed}: volume {v} vs {volume} (f32 positions)");
        assert!(mesh.tets().iter().all(|&t| six_volume(mesh.positions(), t) > 1e-9), "seed {seed}: a flat tet");
    }
}
