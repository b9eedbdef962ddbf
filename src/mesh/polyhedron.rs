//! Polyhedral cells (OpenFOAM's cells, and the face-listed polyhedra of other native formats): each
//! given as its faces, every face a cycle of global point indices.
//!
//! A polyhedron whose faces make a tet, hexahedron, wedge or pyramid is recognised and split as that
//! cell (`split::split_cell`). Any other is cut around one interior point: every face is fanned from its
//! smallest global index (for a quad, the diagonal `split_cell` cuts, so neighbours of any shape agree
//! on every shared face) and each triangle joined to the point. The point is the corners' mean where
//! every such tet has positive volume, else the cell's volume centroid, else (no point added) a corner
//! that sees every face it is not on; where none does, the mean is kept and the cell is counted as
//! overlapping. The first cases hold for star-shaped cells, so the tets exactly fill the cell: an
//! L-shaped cell gets its own volume, not its convex hull's.

use super::cell_type::Shape;
use glam::DVec3;

/// The face stream of a polyhedron in a `RawMesh`: `[faces, n0, ids of face 0..., n1, ...]`. Not a VTK
/// code (VTK's 42 keeps faces apart from the connectivity): the native-format readers make it.
pub const POLYHEDRON: u8 = 242;

/// The faces of a face stream, or what is wrong with it.
pub fn faces(stream: &[u32]) -> Result<Vec<&[u32]>, String> {
    let (&count, mut rest) = stream.split_first().ok_or("an empty face stream")?;
    if count < 4 || count as usize > rest.len() {
        return Err(format!("a polyhedron with {count} faces in a face stream of {} numbers", stream.len()));
    }
    let mut out = Vec::with_capacity(count as usize);
    for f in 0..count {
        let (&n, tail) = rest.split_first().ok_or_else(|| format!("face {f} is missing"))?;
        if n < 3 || n as usize > tail.len() {
            return Err(format!("face {f} has {n} points ({} numbers left in the stream)", tail.len()));
        }
        out.push(&tail[..n as usize]);
        rest = &tail[n as usize..];
    }
    if !rest.is_empty() {
        return Err(format!("{} numbers follow the last face", rest.len()));
    }
    Ok(out)
}

/// The polyhedron's distinct corners, in first-seen order (a linear scan for the few corners of most
/// cells, a set past that).
pub fn corners(faces: &[&[u32]]) -> Vec<u32> {
    let all = faces.iter().flat_map(|f| f.iter()).copied();
    if faces.iter().map(|f| f.len()).sum::<usize>() <= 64 {
        let mut seen: Vec<u32> = Vec::with_capacity(12);
        for v in all {
            if !seen.contains(&v) {
                seen.push(v);
            }
        }
        return seen;
    }
    let mut seen = std::collections::HashSet::new();
    all.filter(|&v| seen.insert(v)).collect()
}

/// Corners tried as the apex of a split: each costs a pass over the faces, so a cell of thousands of
/// corners (no cell a mesher writes) tries none.
const MAX_CORNERS_TRIED: usize = 64;

/// A tet, hexahedron, wedge or pyramid found in a polyhedron's faces: its corners in VTK order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Standard {
    pub shape: Shape,
    corners: [u32; 8],
}

impl Standard {
    pub fn corners(&self) -> &[u32] {
        &self.corners[..self.shape.corners()]
    }
}

/// `recognise` on a face stream, without allocating: the path every cell of an OpenFOAM mesh takes.
/// `flat_fan(k)` says whether face `k`'s fan is flat (`fan_is_flat`), which the reader works out once
/// a face, not once for each of its two cells.
pub fn recognise_stream(points: &[[f64; 3]], stream: &[u32], flat_fan: impl Fn(usize) -> bool) -> Option<Standard> {
    let (&count, mut rest) = stream.split_first()?;
    if !(4..=6).contains(&count) {
        return None;
    }
    let mut faces: [&[u32]; 6] = [&[]; 6];
    for face in faces.iter_mut().take(count as usize) {
        let (&n, tail) = rest.split_first()?;
        if n as usize > tail.len() {
            return None;
        }
        *face = &tail[..n as usize];
        rest = &tail[n as usize..];
    }
    if !rest.is_empty() {
        return None;
    }
    recognise_with(points, &faces[..count as usize], flat_fan)
}

/// The standard cell these faces make, with its corners in VTK order, if they make one. A quad whose
/// cut through its smallest index is flat (three corners in a line: a hanging point) makes the cell a
/// polyhedron, so it and its neighbour both triangulate that face by `triangles`'s rule.
pub fn recognise(points: &[[f64; 3]], faces: &[&[u32]]) -> Option<Standard> {
    recognise_with(points, faces, |k| fan_is_flat(points, faces[k]))
}

/// `recognise`, working on each corner's number among the cell's (at most 8) corners, so the
/// topology is a few bit masks: every cell of a native mesh comes here.
fn recognise_with(points: &[[f64; 3]], faces: &[&[u32]], flat_fan: impl Fn(usize) -> bool) -> Option<Standard> {
    if !(4..=6).contains(&faces.len()) || faces.iter().any(|f| !(3..=4).contains(&f.len())) {
        return None;
    }
    // The distinct corners in first-seen order, and each face as their numbers.
    let (mut corners, mut n) = ([0u32; 8], 0);
    let mut local = [[0u8; 4]; 6];
    for (f, face) in faces.iter().enumerate() {
        for (i, &v) in face.iter().enumerate() {
            let k = match corners[..n].iter().position(|&c| c == v) {
                Some(k) => k,
                None if n < 8 => {
                    corners[n] = v;
                    n += 1;
                    n - 1
                }
                None => return None,
            };
            local[f][i] = k as u8;
        }
    }
    if corners[..n].iter().any(|&v| v as usize >= points.len()) {
        return None;
    }
    let tris = faces.iter().filter(|f| f.len() == 3).count();
    let (shape, base_len) = match (tris, faces.len() - tris, n) {
        (4, 0, 4) => (Shape::Tet, 3),
        (0, 6, 8) => (Shape::Hex, 4),
        (2, 3, 6) => (Shape::Wedge, 3),
        (4, 1, 5) => (Shape::Pyramid, 4),
        _ => return None,
    };
    if (0..faces.len()).any(|k| faces[k].len() == 4 && flat_fan(k)) {
        return None;
    }
    let b = faces.iter().position(|f| f.len() == base_len)?;
    let base = &local[b][..base_len];
    let in_base = |c: u8| base.contains(&c);
    // The corners' numbers in VTK order: the base, then the apex or each base corner's opposite.
    let mut order = [u8::MAX; 8];
    order[..base_len].copy_from_slice(base);
    match shape {
        Shape::Tet | Shape::Pyramid => order[base_len] = (0..n as u8).find(|&c| !in_base(c))?,
        _ => {
            // Each base corner's opposite: the far end of its one edge that leaves the base.
            for (f, face) in faces.iter().enumerate() {
                let (m, face) = (face.len(), &local[f]);
                for i in 0..m {
                    let Some(k) = base.iter().position(|&c| c == face[i]) else { continue };
                    if order[base_len + k] == u8::MAX {
                        order[base_len + k] = [face[(i + 1) % m], face[(i + m - 1) % m]].into_iter().find(|&c| !in_base(c)).unwrap_or(u8::MAX);
                    }
                }
            }
        }
    }
    let order = &order[..shape.corners()];
    let covered = order.iter().filter(|&&c| c != u8::MAX).fold(0u32, |mask, &c| mask | 1 << c);
    if order.len() != n || covered.count_ones() as usize != n {
        return None;
    }
    let mut c = [0u32; 8];
    for (k, &l) in order.iter().enumerate() {
        c[k] = corners[l as usize];
    }
    Some(Standard { shape, corners: c })
}

/// `recognise`'s corners ordered as VTK's reference cell is, so `split_cell`'s tets have positive
/// volume (the base's cycle reversed, with its opposite corners, if not): the base's first corner, its
/// two neighbours along the base and the corner above it make a positive tet in the reference cell.
pub fn oriented(cell: Standard, points: &[[f64; 3]]) -> Standard {
    let c = cell.corners;
    let frame = match cell.shape {
        Shape::Tet | Shape::Wedge => [c[0], c[1], c[2], c[3]],
        _ => [c[0], c[1], c[3], c[4]],
    };
    if six_volume(points, frame) >= 0.0 {
        return cell;
    }
    let n = match cell.shape {
        Shape::Tet | Shape::Wedge => 3,
        _ => 4,
    };
    // Reverse the base's cycle after its first corner, and the opposite corners with it.
    let mut out = c;
    for k in 1..n {
        out[k] = c[n - k];
    }
    if matches!(cell.shape, Shape::Hex | Shape::Wedge) {
        for k in 1..n {
            out[n + k] = c[n + n - k];
        }
    }
    Standard { shape: cell.shape, corners: out }
}

fn point(points: &[[f64; 3]], i: u32) -> DVec3 {
    DVec3::from_array(points[i as usize])
}

fn six_volume(points: &[[f64; 3]], t: [u32; 4]) -> f64 {
    let a = point(points, t[0]);
    (point(points, t[1]) - a).cross(point(points, t[2]) - a).dot(point(points, t[3]) - a)
}

/// Every face triangulated by a rule that depends only on the face (so the two cells sharing it agree):
/// fanned from its smallest global index, which for a quad is the diagonal `split_cell` cuts; where the
/// fan has a flat triangle (a face with a hanging point, from refinement, has collinear corners), the
/// face is ear-clipped instead, walked from its smallest index towards its smaller neighbour, so no
/// tet of the cell is flat.
pub fn triangles(points: &[[f64; 3]], faces: &[&[u32]]) -> Vec<[u32; 3]> {
    let mut out = Vec::new();
    for f in faces {
        let n = f.len();
        let k = (0..n).min_by_key(|&i| f[i]).expect("a face has points");
        let fan: Vec<[u32; 3]> = (1..n - 1).map(|i| [f[k], f[(k + i) % n], f[(k + i + 1) % n]]).collect();
        if n == 3 || n > MAX_EAR_CLIPPED || !fan_is_flat(points, f) {
            out.extend(fan);
            continue;
        }
        // The canonical walk: from the smallest index, towards its smaller neighbour.
        let forward = f[(k + 1) % n] < f[(k + n - 1) % n];
        let cycle: Vec<u32> = (0..n).map(|i| if forward { f[(k + i) % n] } else { f[(k + n - i) % n] }).collect();
        match ear_clip(points, &cycle) {
            Some(tris) => out.extend(tris.into_iter().map(|t| if forward { t } else { [t[0], t[2], t[1]] })),
            None => out.extend(fan),
        }
    }
    out
}

/// Whether a face's fan from its smallest index has a flat triangle.
pub fn fan_is_flat(points: &[[f64; 3]], f: &[u32]) -> bool {
    let n = f.len();
    let k = (0..n).min_by_key(|&i| f[i]).expect("a face has points");
    (1..n - 1).any(|i| flat(points, [f[k], f[(k + i) % n], f[(k + i + 1) % n]]))
}

/// Faces of more corners than this are fanned whatever their shape (ear clipping is quadratic).
const MAX_EAR_CLIPPED: usize = 64;

fn flat(points: &[[f64; 3]], t: [u32; 3]) -> bool {
    let (a, b, c) = (point(points, t[0]), point(points, t[1]), point(points, t[2]));
    let area2 = (b - a).cross(c - a).length();
    let scale = (b - a).length_squared().max((c - a).length_squared()).max((c - b).length_squared());
    area2 <= 1e-12 * scale
}

/// Ear clipping of a planar polygon (`cycle`, in order), tips tried in the cycle's order from its second
/// corner: an ear is a corner turning the polygon's way, not flat, with no other corner in or on it.
fn ear_clip(points: &[[f64; 3]], cycle: &[u32]) -> Option<Vec<[u32; 3]>> {
    let p = |v: u32| point(points, v);
    // Newell's normal: the polygon's orientation, whatever its shape.
    let normal = (0..cycle.len()).fold(DVec3::ZERO, |acc, i| {
        let (a, b) = (p(cycle[i]), p(cycle[(i + 1) % cycle.len()]));
        acc + DVec3::new((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y))
    });
    let mut left: Vec<u32> = cycle.to_vec();
    let mut out = Vec::with_capacity(cycle.len() - 2);
    while left.len() > 3 {
        let n = left.len();
        let ear = (1..=n).map(|i| i % n).find(|&i| {
            let (a, b, c) = (left[(i + n - 1) % n], left[i], left[(i + 1) % n]);
            let turn = (p(b) - p(a)).cross(p(c) - p(b)).dot(normal);
            if turn <= 0.0 || flat(points, [a, b, c]) {
                return false;
            }
            !left.iter().any(|&v| v != a && v != b && v != c && inside(p(v), p(a), p(b), p(c), normal))
        })?;
        out.push([left[(ear + n - 1) % n], left[ear], left[(ear + 1) % n]]);
        left.remove(ear);
    }
    if flat(points, [left[0], left[1], left[2]]) {
        return None;
    }
    out.push([left[0], left[1], left[2]]);
    Some(out)
}

/// Whether `v` lies in or on the triangle (a, b, c), seen along `normal`: "on" within rounding, so a
/// hanging point a hair off an edge still counts as on it.
fn inside(v: DVec3, a: DVec3, b: DVec3, c: DVec3, normal: DVec3) -> bool {
    let side = |p: DVec3, q: DVec3| {
        let s = (q - p).cross(v - p).dot(normal);
        s >= -1e-9 * (q - p).length() * (v - p).length() * normal.length()
    };
    side(a, b) && side(b, c) && side(c, a)
}

/// How a polyhedron was cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cut {
    /// Around a new point at this position.
    AroundPoint(DVec3),
    /// From one of its corners (no point added).
    FromCorner,
    /// Around its corners' mean, with overlapping tets: no candidate point sees every face.
    Overlapping(DVec3),
}

/// Split a polyhedron (not one `recognise` knows) into tets appended to `out`, positively oriented;
/// `added` is the index the new point gets where one is added.
pub fn split(points: &[[f64; 3]], faces: &[&[u32]], corners: &[u32], added: u32, out: &mut Vec<[u32; 4]>) -> Cut {
    let tris = triangles(points, faces);
    let mean = corners.iter().map(|&v| point(points, v)).sum::<DVec3>() / corners.len() as f64;
    // Signed six-volumes from a point: their sum is six times the cell's volume whatever the point.
    let from = |p: DVec3| -> Vec<f64> {
        tris.iter()
            .map(|t| {
                let a = point(points, t[0]);
                (point(points, t[1]) - a).cross(point(points, t[2]) - a).dot(p - a)
            })
            .collect()
    };
    let at_mean = from(mean);
    let total: f64 = at_mean.iter().sum();
    // Faces may be given outward or inward; the sign of the total says which.
    let sign = if total < 0.0 { -1.0 } else { 1.0 };
    let tiny = 1e-12 * total.abs();
    let centroid = tris.iter().zip(&at_mean).map(|(t, &v)| v * (point(points, t[0]) + point(points, t[1]) + point(points, t[2]) + mean) / 4.0).sum::<DVec3>() / total;
    let push = |apex: u32, skip: Option<u32>, out: &mut Vec<[u32; 4]>| {
        for t in tris.iter().filter(|t| skip.is_none_or(|v| !t.contains(&v))) {
            out.push(if sign > 0.0 { [t[0], t[1], t[2], apex] } else { [t[0], t[2], t[1], apex] });
        }
    };
    // The candidates: the corners' mean, the volume centroid, then each corner (its own faces left
    // out). A first pass wants every tet of positive volume; a second allows flat ones (a corner in
    // the plane of a face it is not on), which still fill the cell exactly.
    let corner_count = if corners.len() <= MAX_CORNERS_TRIED { corners.len() } else { 0 };
    let volumes = |k: usize| -> (Vec<f64>, Option<u32>) {
        match k {
            0 => (at_mean.clone(), None),
            1 => (if total != 0.0 { from(centroid) } else { vec![-1.0] }, None),
            _ => {
                let c = corners[k - 2];
                let p = point(points, c);
                let v = tris.iter().filter(|t| !t.contains(&c)).map(|t| {
                    let a = point(points, t[0]);
                    (point(points, t[1]) - a).cross(point(points, t[2]) - a).dot(p - a)
                });
                (v.collect(), Some(c))
            }
        }
    };
    for floor in [tiny, -tiny] {
        for k in 0..2 + corner_count {
            let (v, corner) = volumes(k);
            if !v.iter().all(|&x| sign * x > floor || (floor < 0.0 && sign * x >= floor)) {
                continue;
            }
            return match corner {
                Some(c) => {
                    push(c, Some(c), out);
                    Cut::FromCorner
                }
                None => {
                    push(added, None, out);
                    Cut::AroundPoint(if k == 0 { mean } else { centroid })
                }
            };
        }
    }
    push(added, None, out);
    Cut::Overlapping(mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An L-shaped prism: three unit squares (0..2 x 0..1 and 0..1 x 1..2) extruded by 1, as one cell
    /// with outward faces (the caps are L-shaped octagons).
    fn l_prism() -> (Vec<[f64; 3]>, Vec<Vec<u32>>) {
        let ring = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0], [0.0, 1.0]];
        let mut points: Vec<[f64; 3]> = ring.iter().map(|p| [p[0], p[1], 0.0]).collect();
        points.extend(ring.iter().map(|p| [p[0], p[1], 1.0]));
        let n = ring.len() as u32;
        let mut faces = vec![(0..n).rev().collect::<Vec<_>>(), (n..2 * n).collect()];
        for i in 0..n {
            let j = (i + 1) % n;
            faces.push(vec![i, j, j + n, i + n]);
        }
        (points, faces)
    }

    fn volume(points: &[[f64; 3]], tets: &[[u32; 4]]) -> f64 {
        tets.iter().map(|&t| six_volume(points, t) / 6.0).sum()
    }

    #[test]
    fn an_l_shaped_cell_gets_its_own_volume_not_its_hulls() {
        let (mut points, faces) = l_prism();
        let faces: Vec<&[u32]> = faces.iter().map(|f| f.as_slice()).collect();
        let corners = corners(&faces);
        assert!(recognise(&points, &faces).is_none());
        let mut tets = Vec::new();
        let cut = split(&points, &faces, &corners, points.len() as u32, &mut tets);
        if let Cut::AroundPoint(p) = cut {
            points.push(p.to_array());
        }
        assert!(!matches!(cut, Cut::Overlapping(_)), "{cut:?}");
        assert!(tets.iter().all(|&t| six_volume(&points, t) >= 0.0), "no tet negative");
        assert!((volume(&points, &tets) - 3.0).abs() < 1e-12, "volume {}", volume(&points, &tets));
    }

    #[test]
    fn reversed_faces_give_the_same_positive_split() {
        let (mut points, faces) = l_prism();
        let reversed: Vec<Vec<u32>> = faces.iter().map(|f| f.iter().rev().copied().collect()).collect();
        let faces: Vec<&[u32]> = reversed.iter().map(|f| f.as_slice()).collect();
        let corners = corners(&faces);
        let mut tets = Vec::new();
        if let Cut::AroundPoint(p) = split(&points, &faces, &corners, points.len() as u32, &mut tets) {
            points.push(p.to_array());
        }
        assert!(tets.iter().all(|&t| six_volume(&points, t) >= 0.0));
        assert!((volume(&points, &tets) - 3.0).abs() < 1e-12);
    }

    /// A standard cell: its shape, points, outward faces and volume.
    type StandardCell = (Shape, Vec<[f64; 3]>, Vec<Vec<u32>>, f64);

    fn standard_cells() -> Vec<StandardCell> {
        let cube: Vec<[f64; 3]> = (0..8).map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64]).collect();
        vec![
            (Shape::Tet, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], vec![vec![0, 2, 1], vec![0, 1, 3], vec![1, 2, 3], vec![0, 3, 2]], 1.0 / 6.0),
            (Shape::Hex, cube, vec![vec![0, 2, 3, 1], vec![4, 5, 7, 6], vec![0, 1, 5, 4], vec![2, 6, 7, 3], vec![0, 4, 6, 2], vec![1, 3, 7, 5]], 1.0),
            (
                Shape::Wedge,
                vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]],
                vec![vec![0, 2, 1], vec![3, 4, 5], vec![0, 1, 4, 3], vec![1, 2, 5, 4], vec![2, 0, 3, 5]],
                0.5,
            ),
            (
                Shape::Pyramid,
                vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.5, 0.5, 1.0]],
                vec![vec![0, 3, 2, 1], vec![0, 1, 4], vec![1, 2, 4], vec![2, 3, 4], vec![3, 0, 4]],
                1.0 / 3.0,
            ),
        ]
    }

    #[test]
    fn standard_cells_are_recognised_whatever_their_faces_order_rotation_orientation_and_numbers() {
        let mut state = 12345u64;
        let mut next = |n: usize| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 33) as usize % n
        };
        for (shape, points, faces, cell_volume) in standard_cells() {
            for trial in 0..200 {
                // Global numbers: the corners shuffled among 20 points, the rest far away.
                let mut numbers: Vec<u32> = (0..20).collect();
                for i in (1..numbers.len()).rev() {
                    numbers.swap(i, next(i + 1));
                }
                let mut global = vec![[9.0, 9.0, 9.0]; 20];
                for (k, p) in points.iter().enumerate() {
                    global[numbers[k] as usize] = *p;
                }
                let mut shuffled: Vec<Vec<u32>> = faces
                    .iter()
                    .map(|f| {
                        let r = next(f.len());
                        let mut g: Vec<u32> = (0..f.len()).map(|i| numbers[f[(i + r) % f.len()] as usize]).collect();
                        if trial % 2 == 1 {
                            g.reverse();
                        }
                        g
                    })
                    .collect();
                for i in (1..shuffled.len()).rev() {
                    shuffled.swap(i, next(i + 1));
                }
                let faces: Vec<&[u32]> = shuffled.iter().map(|f| f.as_slice()).collect();
                let mut stream = vec![faces.len() as u32];
                for f in &faces {
                    stream.push(f.len() as u32);
                    stream.extend_from_slice(f);
                }
                let cell = recognise(&global, &faces).unwrap_or_else(|| panic!("{shape:?}, trial {trial}: not recognised"));
                assert_eq!(recognise_stream(&global, &stream, |k| fan_is_flat(&global, faces[k])), Some(cell));
                assert_eq!(cell.shape, shape);
                let cell = oriented(cell, &global);
                let mut tets = Vec::new();
                crate::mesh::split::split_cell(cell.shape, cell.corners(), &mut tets);
                assert!(tets.iter().all(|&t| six_volume(&global, t) > 0.0), "{shape:?}, trial {trial}");
                assert!((volume(&global, &tets) - cell_volume).abs() < 1e-12, "{shape:?}, trial {trial}");
            }
        }
    }

    #[test]
    fn faces_that_do_not_close_a_standard_cell_are_not_recognised() {
        let (_, points, faces, _) = standard_cells().swap_remove(1);
        let mut repeated = faces.clone();
        repeated[0] = vec![0, 2, 2, 1];
        let mut ninth = faces.clone();
        ninth[1] = vec![4, 5, 7, 8];
        let mut points9 = points.clone();
        points9.push([0.5, 0.5, 2.0]);
        for (what, faces) in [("repeated", repeated), ("ninth corner", ninth)] {
            let faces: Vec<&[u32]> = faces.iter().map(|f| f.as_slice()).collect();
            assert_eq!(recognise(&points9, &faces), None, "{what}");
        }
    }

    #[test]
    fn a_hexahedron_given_as_faces_is_recognised_and_oriented() {
        let points: Vec<[f64; 3]> = (0..8).map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64]).collect();
        // Outward faces of the unit cube, corners numbered by bits (x, y, z).
        let faces: Vec<Vec<u32>> = vec![vec![0, 2, 3, 1], vec![4, 5, 7, 6], vec![0, 1, 5, 4], vec![2, 6, 7, 3], vec![0, 4, 6, 2], vec![1, 3, 7, 5]];
        let faces: Vec<&[u32]> = faces.iter().map(|f| f.as_slice()).collect();
        let cell = recognise(&points, &faces).expect("a hex");
        assert_eq!(cell.shape, Shape::Hex);
        let cell = oriented(cell, &points);
        let mut tets = Vec::new();
        crate::mesh::split::split_cell(cell.shape, cell.corners(), &mut tets);
        assert!(tets.iter().all(|&t| six_volume(&points, t) > 0.0));
        assert!((volume(&points, &tets) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_face_with_a_hanging_point_is_ear_clipped_the_same_from_both_sides() {
        // A rectangle with a point on its bottom edge, a hair off the line as real coordinates are.
        let mut points = vec![[0.0; 3]; 5];
        points[0] = [0.5833333333333331, 0.0833333333333333, 0.0];
        points[1] = [0.5833333333333331, 0.24999999999999997, 0.0];
        points[2] = [0.7499999999999999, 0.24999999999999997, 0.0];
        points[3] = [0.7499999999999999, 0.08333333333333331, 0.0];
        points[4] = [0.6666666666666665, 0.0833333333333333, 0.0];
        let face = [0u32, 1, 2, 3, 4];
        let reversed: Vec<u32> = face.iter().rev().copied().collect();
        let (a, b) = (triangles(&points, &[&face]), triangles(&points, &[&reversed]));
        assert!(a.iter().all(|&t| !flat(&points, t)), "{a:?}");
        let unordered = |t: &[[u32; 3]]| {
            let mut v: Vec<[u32; 3]> = t.iter().map(|t| {
                let mut s = *t;
                s.sort();
                s
            }).collect();
            v.sort();
            v
        };
        assert_eq!(unordered(&a), unordered(&b), "both cells cut the face the same way");
    }

    #[test]
    fn malformed_face_streams_say_what_is_wrong() {
        assert!(faces(&[]).unwrap_err().contains("empty"));
        assert!(faces(&[4, 3, 0, 1]).unwrap_err().contains("face"));
        assert!(faces(&[4, 3, 0, 1, 2, 3, 0, 1, 3, 3, 1, 2, 3, 3, 0, 2, 3, 9]).unwrap_err().contains("follow"));
        assert_eq!(faces(&[4, 3, 0, 1, 2, 3, 0, 1, 3, 3, 1, 2, 3, 3, 0, 2, 3]).unwrap().len(), 4);
    }
}
