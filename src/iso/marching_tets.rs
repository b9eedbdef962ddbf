//! Marching Tetrahedra: the isosurface of a point field, as an indexed triangle mesh.
//!
//! Rule for values equal to the isovalue: a vertex is *inside* when f >= iso. An edge crosses when one end
//! is inside and the other not; its surface vertex sits where the linear field equals iso. Each crossing
//! edge gives exactly one shared vertex, keyed by (isovalue, the edge's two global vertex indices), so
//! shared faces give identical pieces on both sides and closed isosurfaces are closed 2-manifolds. Where
//! the crossing lands exactly on a mesh vertex (f = iso there), the surface vertex is keyed by that mesh
//! vertex instead, so every edge meeting there shares it; triangles that collapse (two equal keys) are
//! dropped, which leaves no zero-area and no duplicate triangles. Triangles face increasing f.
//! Normals are the normalised volume-weighted average of the field gradients of the crossing tets around
//! each surface vertex, gathered while vertices are numbered (no second pass over the mesh).

use crate::mesh::TetMesh;
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

/// A surface vertex's identity within one isovalue: `a << 32 | b` for the crossing on edge a < b,
/// `v << 32 | AT_VERTEX` for a crossing exactly at mesh vertex v. Corners are bucketed by `a`.
pub type Key = u64;
pub const AT_VERTEX: u64 = u32::MAX as u64;

/// Per vertex of an extracted surface, what a distributed extraction welds pieces by: its key
/// (`Key`, within its isovalue) and the sum of its tets' volume-weighted gradients (its normal
/// before normalising: a vertex on an interface sums the tets of every piece).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VertexKeys {
    pub keys: Vec<Key>,
    pub gradient_sums: Vec<[f32; 3]>,
}

/// One emitted triangle: its corners' keys (oriented along the gradient) and its tet's gradient times
/// the tet's volume (summed per vertex for the normals).
#[derive(Clone, Copy)]
struct Triangle {
    keys: [Key; 3],
    weighted_gradient: [f32; 3],
}

#[derive(Debug, Clone, Default)]
pub struct IsoSurface {
    /// Positions relative to the mesh origin.
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// For each triangle, the index of the isovalue it belongs to.
    pub surface_of: Vec<u32>,
    /// For each vertex, a second point field interpolated there (see `extract`).
    pub colour_values: Option<Vec<f32>>,
}

/// The gradient of the linear interpolant of `f` over the tet with corners `p`.
pub fn tet_gradient(p: [DVec3; 4], f: [f32; 4]) -> DVec3 {
    let (scaled, det) = gradient_times_det(p, f);
    if det == 0.0 {
        return DVec3::ZERO;
    }
    scaled / det
}

/// (the gradient times `det`, `det`), `det` being six times the tet's signed volume: the sum of the
/// face normals weighted by the value differences, before the one division a caller may not need.
fn gradient_times_det(p: [DVec3; 4], f: [f32; 4]) -> (DVec3, f64) {
    let (e1, e2, e3) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
    let (n1, n2, n3) = (e2.cross(e3), e3.cross(e1), e1.cross(e2));
    let (d1, d2, d3) = ((f[1] - f[0]) as f64, (f[2] - f[0]) as f64, (f[3] - f[0]) as f64);
    (n1 * d1 + n2 * d2 + n3 * d3, e1.dot(n1))
}

/// For each inside mask (bit c: corner c has f >= iso), whether the case's triangles, enumerated as
/// `tet_triangles` does, must be flipped to face increasing f in a positively oriented tet (det > 0).
/// Negatively oriented tets flip the others; flat ones (det = 0) flip none. Orientation follows from
/// the tet's sign and the case's corner permutation alone, never from a cross product of crossing
/// points that may nearly coincide (shaders/iso_scan.wgsl reads the same table; a test derives it
/// from the geometry).
pub const POSITIVE_FLIPS: u16 = 0x32da;

/// The inside mask of a tet's corners.
pub fn inside_mask(inside: [bool; 4]) -> u32 {
    inside.iter().enumerate().map(|(c, &i)| (i as u32) << c).sum()
}

/// Whether a tet of inside mask `mask` and orientation `det` (six times its signed volume) flips its
/// triangles (`POSITIVE_FLIPS`).
pub fn flips(mask: u32, det: f64) -> bool {
    let positive = POSITIVE_FLIPS >> mask & 1 == 1;
    if det > 0.0 {
        positive
    } else {
        det < 0.0 && !positive
    }
}

/// A tet's orientation as the extractor sees it: 1 positive, -1 negative, 0 flat (in f64 from the f32
/// corners; what the GPU extractor is given per tet).
pub fn tet_orientation(p: [DVec3; 4]) -> i32 {
    let (e1, e2, e3) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
    let det = e1.dot(e2.cross(e3));
    (det > 0.0) as i32 - (det < 0.0) as i32
}

/// Append the triangles of tet `t` (corner values `f`) to `out`, as vertex keys oriented along the
/// gradient. Each crossing edge's key and point are computed once.
#[inline]
fn tet_triangles(mesh: &TetMesh, t: [u32; 4], f: [f32; 4], iso: f32, out: &mut Vec<Triangle>) {
    let inside = f.map(|v| v >= iso);
    let (mut ins, mut outs) = ([0usize; 4], [0usize; 4]);
    let (mut ni, mut no) = (0, 0);
    for (c, &is_in) in inside.iter().enumerate() {
        if is_in {
            ins[ni] = c;
            ni += 1;
        } else {
            outs[no] = c;
            no += 1;
        }
    }
    // The crossing edges as (inside corner, outside corner), in cyclic order around the surface piece.
    let (edges, count) = match ni {
        1 => ([(ins[0], outs[0]), (ins[0], outs[1]), (ins[0], outs[2]), (0, 0)], 3),
        3 => ([(ins[0], outs[0]), (ins[1], outs[0]), (ins[2], outs[0]), (0, 0)], 3),
        2 => ([(ins[0], outs[0]), (ins[0], outs[1]), (ins[1], outs[1]), (ins[1], outs[0])], 4),
        _ => return,
    };
    let p = t.map(|v| Vec3::from_array(mesh.positions()[v as usize]).as_dvec3());
    let (mut keys, mut points) = ([0 as Key; 4], [DVec3::ZERO; 4]);
    for e in 0..count {
        let (i, j) = edges[e];
        // Only the inside end can equal the isovalue (the outside one is below it).
        keys[e] = if f[i] == iso { (t[i] as u64) << 32 | AT_VERTEX } else { (t[i].min(t[j]) as u64) << 32 | t[i].max(t[j]) as u64 };
        points[e] = p[i] + (p[j] - p[i]) * ((iso - f[i]) / (f[j] - f[i])) as f64;
    }
    // The gradient times the tet's volume: (gradient x det) / 6 with the orientation's sign, no
    // division, and zero for a flat tet.
    let (scaled, det) = gradient_times_det(p, f);
    let weighted = if det == 0.0 { DVec3::ZERO } else { scaled * (det.signum() / 6.0) };
    let weighted_gradient = weighted.as_vec3().to_array();
    let flip = flips(inside_mask(inside), det);
    let mut emit = |a: usize, b: usize, c: usize| {
        let (ka, kb, kc) = (keys[a], keys[b], keys[c]);
        if ka == kb || kb == kc || ka == kc {
            return;
        }
        let keys = if flip { [ka, kc, kb] } else { [ka, kb, kc] };
        out.push(Triangle { keys, weighted_gradient });
    };
    if count == 3 {
        emit(0, 1, 2);
    } else if splits_on_02(keys, (points[0] - points[2]).length_squared(), (points[1] - points[3]).length_squared()) {
        emit(0, 1, 2);
        emit(0, 2, 3);
    } else {
        emit(0, 1, 3);
        emit(1, 2, 3);
    }
}

/// Diagonals of a quad whose squared lengths differ by at most this fraction of their sum tie.
pub const DIAGONAL_TIE: f64 = 1e-3;

/// Whether a quad (corner keys in cyclic order) is split on its diagonal 0-2: the shorter diagonal,
/// or where the two tie (as on every symmetric grid), the one holding the lowest key. The tie rule
/// makes the choice the same in f32 on the GPU as in f64 here: lengths that differ by rounding alone
/// are decided by the keys.
fn splits_on_02(keys: [Key; 4], d02: f64, d13: f64) -> bool {
    if (d02 - d13).abs() <= DIAGONAL_TIE * (d02 + d13) {
        keys[0].min(keys[2]) < keys[1].min(keys[3])
    } else {
        d02 < d13
    }
}

/// Extract the isosurfaces of point field `values` at `isovalues`. For isovalue k only `candidates[k]`
/// are visited (from an `IntervalTree`); all tets when `candidates` is None. `colour` is a second point
/// field to interpolate at the surface vertices.
pub fn extract(mesh: &TetMesh, values: &[f32], isovalues: &[f32], candidates: Option<&[Vec<u32>]>, colour: Option<&[f32]>) -> IsoSurface {
    // Waking the thread pool costs more than a few thousand tets of work; small queries (a user
    // dragging an isovalue through sparse regions) run on this thread alone so their cost stays
    // proportional to their output.
    let work = candidates.map_or(mesh.tet_count(), |c| c.iter().map(Vec::len).sum());
    if work < SMALL_QUERY {
        if let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(1).use_current_thread().build() {
            return pool.install(|| extract_with_pool(mesh, values, isovalues, candidates, colour, None));
        }
    }
    extract_with_pool(mesh, values, isovalues, candidates, colour, None)
}

/// `extract` over every tet, with each vertex's key and gradient sum.
pub fn extract_keyed(mesh: &TetMesh, values: &[f32], isovalues: &[f32], colour: Option<&[f32]>) -> (IsoSurface, VertexKeys) {
    let mut keyed = VertexKeys::default();
    let surface = extract_with_pool(mesh, values, isovalues, None, colour, Some(&mut keyed));
    (surface, keyed)
}

/// Candidate tets below which extraction stays on the calling thread.
const SMALL_QUERY: usize = 20_000;

fn extract_with_pool(mesh: &TetMesh, values: &[f32], isovalues: &[f32], candidates: Option<&[Vec<u32>]>, colour: Option<&[f32]>, mut keyed: Option<&mut VertexKeys>) -> IsoSurface {
    let mut out = IsoSurface { colour_values: colour.map(|_| Vec::new()), ..Default::default() };
    for (k, &iso) in isovalues.iter().enumerate() {
        // Chunks of tets scan in parallel into their own buffers (no allocation per tet). A candidate
        // almost always crosses (about 1.3 triangles); a full scan's tets mostly do not.
        let parts: Vec<Vec<Triangle>> = match candidates {
            Some(c) => {
                let c = in_mesh_order(&c[k], mesh.tet_count());
                c.par_chunks(SCAN_CHUNK).map(|chunk| scan(mesh, values, iso, chunk.iter().map(|&t| t as usize), chunk.len() * 5 / 4)).collect()
            }
            None => (0..mesh.tet_count().div_ceil(SCAN_CHUNK))
                .into_par_iter()
                .map(|c| scan(mesh, values, iso, c * SCAN_CHUNK..((c + 1) * SCAN_CHUNK).min(mesh.tet_count()), SCAN_CHUNK / 4))
                .collect(),
        };
        append_surface(mesh, values, iso, k as u32, &parts, colour, &mut out, keyed.as_deref_mut());
    }
    out
}

/// `candidates` (distinct tet indices below `tets`) in ascending order, through a bitmap: in mesh order
/// the scan reads the mesh's arrays forward, with far fewer cache and TLB misses than in the tree's
/// order, and the bitmap costs one bit per tet, swept a word at a time.
fn in_mesh_order(candidates: &[u32], tets: usize) -> Vec<u32> {
    let mut bits = vec![0u64; tets.div_ceil(64)];
    for &c in candidates {
        bits[c as usize / 64] |= 1 << (c % 64);
    }
    let mut sorted = Vec::with_capacity(candidates.len());
    for (w, &word) in bits.iter().enumerate() {
        let mut rest = word;
        while rest != 0 {
            sorted.push(64 * w as u32 + rest.trailing_zeros());
            rest &= rest - 1;
        }
    }
    sorted
}

/// The triangles of the tets in `tets` that the isosurface crosses (room reserved for `expected`).
/// The min/max test (some corner inside, f >= iso, and some not) rejects most tets of a full scan
/// before any other work.
fn scan(mesh: &TetMesh, values: &[f32], iso: f32, tets: impl Iterator<Item = usize>, expected: usize) -> Vec<Triangle> {
    let mut out = Vec::with_capacity(expected);
    for tet in tets {
        let t = mesh.tets()[tet];
        let f = t.map(|v| values[v as usize]);
        let (lo, hi) = (f[0].min(f[1]).min(f[2].min(f[3])), f[0].max(f[1]).max(f[2].max(f[3])));
        if hi >= iso && lo < iso {
            tet_triangles(mesh, t, f, iso, &mut out);
        }
    }
    out
}

/// Tets per parallel scan job.
const SCAN_CHUNK: usize = 16_384;

/// A triangle corner in the scan's output: its part in the high half, its index in the part (3 x
/// triangle + corner) in the low half.
type CornerId = u64;

/// Number the distinct keys of one isovalue's triangles (the scan's parts, in order) and append the
/// vertices, normals and triangles to `out`. After one sort of the corner occurrences, runs of equal
/// keys are the vertices; the runs are cut into groups numbered and filled in parallel, straight into
/// `out`, and each run's corners sum their tets' gradients for the vertex normal.
#[allow(clippy::too_many_arguments)]
fn append_surface(mesh: &TetMesh, values: &[f32], iso: f32, k: u32, parts: &[Vec<Triangle>], colour: Option<&[f32]>, out: &mut IsoSurface, keyed: Option<&mut VertexKeys>) {
    let first_triangle = piece_starts(parts.iter().map(Vec::len));
    let triangles = *first_triangle.last().unwrap();
    if triangles == 0 {
        return;
    }
    let occurrences = sorted_occurrences(parts, triangles * 3, mesh.point_count());
    let n = occurrences.len();
    // Group boundaries, each moved forward to the start of a run.
    let mut bounds = vec![0];
    for g in 1..GROUPS {
        let mut i = (g * n / GROUPS).max(*bounds.last().unwrap_or(&0));
        while i > 0 && i < n && occurrences[i].0 == occurrences[i - 1].0 {
            i += 1;
        }
        if i > *bounds.last().unwrap_or(&0) && i < n {
            bounds.push(i);
        }
    }
    bounds.push(n);
    let groups: Vec<&[(Key, CornerId)]> = bounds.windows(2).map(|w| &occurrences[w[0]..w[1]]).collect();
    let runs: Vec<usize> = groups.par_iter().map(|g| 1 + g.windows(2).filter(|w| w[0].0 != w[1].0).count()).collect();
    let first_vertex = piece_starts(runs.iter().copied());
    let (base, vertices) = (out.positions.len(), *first_vertex.last().unwrap());
    out.positions.resize(base + vertices, [0.0; 3]);
    out.normals.resize(base + vertices, [0.0; 3]);
    let colour_bounds = match &mut out.colour_values {
        Some(c) => {
            c.resize(base + vertices, 0.0);
            first_vertex.clone()
        }
        None => vec![0; first_vertex.len()],
    };
    let colours: &mut [f32] = match &mut out.colour_values {
        Some(c) => &mut c[base..],
        None => &mut [],
    };
    let (key_bounds, keys, sums): (Vec<usize>, &mut [Key], &mut [[f32; 3]]) = match keyed {
        Some(k) => {
            k.keys.resize(base + vertices, 0);
            k.gradient_sums.resize(base + vertices, [0.0; 3]);
            (first_vertex.clone(), &mut k.keys[base..], &mut k.gradient_sums[base..])
        }
        None => (vec![0; first_vertex.len()], &mut [], &mut []),
    };
    let corner: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
    let pos = |v: u64| Vec3::from_array(mesh.positions()[v as usize]).as_dvec3();
    groups
        .into_par_iter()
        .zip(split_mut(&mut out.positions[base..], &first_vertex))
        .zip(split_mut(&mut out.normals[base..], &first_vertex))
        .zip(split_mut(colours, &colour_bounds))
        .zip(split_mut(keys, &key_bounds))
        .zip(split_mut(sums, &key_bounds))
        .zip(first_vertex.par_iter())
        .for_each(|((((((group, positions), normals), colours), keys), sums), &first)| {
            for (v, run) in group.chunk_by(|x, y| x.0 == y.0).enumerate() {
                let (a, b) = (run[0].0 >> 32, run[0].0 & AT_VERTEX);
                let (p, c) = if b == AT_VERTEX {
                    (pos(a), colour.map_or(0.0, |c| c[a as usize]))
                } else {
                    let s = (iso - values[a as usize]) / (values[b as usize] - values[a as usize]);
                    (pos(a).lerp(pos(b), s as f64), colour.map_or(0.0, |c| c[a as usize] + (c[b as usize] - c[a as usize]) * s))
                };
                positions[v] = p.as_vec3().to_array();
                if let Some(slot) = colours.get_mut(v) {
                    *slot = c;
                }
                let mut sum = Vec3::ZERO;
                for &(_, id) in run {
                    let (part, local) = ((id >> 32) as usize, (id & u32::MAX as u64) as usize);
                    sum += Vec3::from_array(parts[part][local / 3].weighted_gradient);
                    corner[3 * first_triangle[part] + local].store((base + first + v) as u32, Relaxed);
                }
                normals[v] = sum.normalize_or_zero().to_array();
                if let (Some(key), Some(slot)) = (keys.get_mut(v), sums.get_mut(v)) {
                    (*key, *slot) = (run[0].0, sum.to_array());
                }
            }
        });
    let corner: Vec<u32> = corner.into_iter().map(AtomicU32::into_inner).collect();
    out.triangles.extend(corner.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
    out.surface_of.extend(std::iter::repeat_n(k, triangles));
}

/// Where each of a sequence of pieces starts when they are laid end to end, then the total.
fn piece_starts(lengths: impl Iterator<Item = usize>) -> Vec<usize> {
    let mut starts = vec![0];
    for len in lengths {
        starts.push(starts[starts.len() - 1] + len);
    }
    starts
}

/// Sort a bucket: usually a handful of entries, where insertion sort beats a general sort's setup.
fn sort_bucket(bucket: &mut [(Key, CornerId)]) {
    if bucket.len() > 32 {
        bucket.sort_unstable();
        return;
    }
    for i in 1..bucket.len() {
        let x = bucket[i];
        let mut j = i;
        while j > 0 && bucket[j - 1] > x {
            bucket[j] = bucket[j - 1];
            j -= 1;
        }
        bucket[j] = x;
    }
}

/// Groups of runs numbered and filled in parallel.
const GROUPS: usize = 64;

/// `v` cut at `bounds` (ascending, first 0, last v.len()) into disjoint mutable pieces.
fn split_mut<'a, T>(mut v: &'a mut [T], bounds: &[usize]) -> Vec<&'a mut [T]> {
    let mut pieces = Vec::with_capacity(bounds.len().saturating_sub(1));
    for w in bounds.windows(2) {
        let (piece, rest) = std::mem::take(&mut v).split_at_mut(w[1] - w[0]);
        pieces.push(piece);
        v = rest;
    }
    pieces
}

/// (key, corner) of all `n` triangle corners, sorted by key. A counting sort on the leading bits of the
/// key's lower vertex, with about a quarter as many buckets as corners (so the cost follows the output,
/// not the mesh: a small query touches no per-mesh-vertex array), then each bucket, a handful of
/// corners, sorted in place (buckets in parallel groups).
fn sorted_occurrences(parts: &[Vec<Triangle>], n: usize, points: usize) -> Vec<(Key, CornerId)> {
    let vertex_bits = usize::BITS - (points.max(1) - 1).leading_zeros();
    let shift = vertex_bits - (n / 4).max(1).ilog2().min(vertex_bits);
    let buckets = ((points.max(1) - 1) >> shift) + 1;
    let bucket = |k: Key| ((k >> 32) >> shift) as usize;
    let mut next = vec![0u32; buckets + 1];
    for t in parts.iter().flatten() {
        for &k in &t.keys {
            next[bucket(k) + 1] += 1;
        }
    }
    for b in 1..next.len() {
        next[b] += next[b - 1];
    }
    let starts: Vec<usize> = next.iter().map(|&s| s as usize).collect();
    let mut sorted = vec![(0 as Key, 0 as CornerId); n];
    for (p, part) in parts.iter().enumerate() {
        for (i, t) in part.iter().enumerate() {
            for (corner, &k) in t.keys.iter().enumerate() {
                let slot = &mut next[bucket(k)];
                sorted[*slot as usize] = (k, (p as u64) << 32 | (3 * i + corner) as u64);
                *slot += 1;
            }
        }
    }
    let group_bounds: Vec<usize> = (0..=GROUPS).map(|g| starts[g * buckets / GROUPS]).collect();
    split_mut(&mut sorted, &group_bounds).into_par_iter().zip(group_bounds.par_windows(2)).for_each(|(piece, w)| {
        let first = starts.partition_point(|&s| s < w[0]);
        for b in first..buckets {
            let (lo, hi) = (starts[b], starts[b + 1]);
            if lo >= w[1] {
                break;
            }
            sort_bucket(&mut piece[lo - w[0]..hi - w[0]]);
        }
    });
    sorted
}

impl IsoSurface {
    /// Total area (in the mesh's units).
    pub fn area(&self) -> f64 {
        self.triangles.par_iter().map(|t| {
            let p = t.map(|i| Vec3::from_array(self.positions[i as usize]).as_dvec3());
            (p[1] - p[0]).cross(p[2] - p[0]).length() * 0.5
        }).sum()
    }

    /// Signed volume enclosed (divergence theorem); positive when the triangles face outward.
    pub fn enclosed_volume(&self) -> f64 {
        self.triangles.par_iter().map(|t| {
            let p = t.map(|i| Vec3::from_array(self.positions[i as usize]).as_dvec3());
            p[0].dot(p[1].cross(p[2])) / 6.0
        }).sum()
    }

    /// True when every edge belongs to exactly two triangles, used once in each direction (a closed,
    /// consistently oriented 2-manifold surface).
    pub fn is_closed(&self) -> bool {
        let mut edges: Vec<(u32, u32)> = self.triangles.iter().flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]).collect();
        edges.par_sort_unstable();
        if edges.windows(2).any(|w| w[0] == w[1]) {
            return false;
        }
        edges.par_iter().all(|&(a, b)| edges.binary_search(&(b, a)).is_ok())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{structured_grid, GridSplit};

    #[test]
    fn a_sphere_distance_field_gives_a_closed_sphere_converging_to_the_analytic_area_and_volume() {
        let r = 0.6f64;
        let mut last = (f64::INFINITY, f64::INFINITY);
        for n in [8, 16, 32] {
            let mesh = structured_grid([n, n, n], GridSplit::Five, |p| p.length() as f32);
            let values = &mesh.field("f").unwrap().values;
            let s = extract(&mesh, values, &[r as f32], None, None);
            assert!(s.is_closed(), "n = {n}");
            let (area, vol) = (s.area(), s.enclosed_volume());
            let (ea, ev) = ((area / (4.0 * std::f64::consts::PI * r * r) - 1.0).abs(), (vol / (4.0 / 3.0 * std::f64::consts::PI * r.powi(3)) - 1.0).abs());
            assert!(ea < last.0 && ev < last.1, "n = {n}: errors {ea} {ev} after {last:?}");
            last = (ea, ev);
        }
        assert!(last.0 < 0.01 && last.1 < 0.01, "{last:?}");
    }

    /// The orientation table against the geometry: every case's triangles face increasing f, in tets
    /// of both orientations and random shapes.
    #[test]
    fn the_flip_table_makes_every_case_face_increasing_values() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut checked = [0u32; 16];
        for _ in 0..4000 {
            let p: [DVec3; 4] = std::array::from_fn(|_| DVec3::new(next(), next(), next()));
            let f: [f32; 4] = std::array::from_fn(|_| next() as f32);
            let iso = 0.5f32;
            let Ok(mesh) = TetMesh::from_tets(&p.map(|q| q.to_array()), vec![[0, 1, 2, 3]], Vec::new()) else { continue };
            // Both orientations: the stored tet is positive, its first two corners swapped negative.
            let t = if next() < 0.5 { [0, 1, 2, 3] } else { [1, 0, 2, 3] };
            let p = t.map(|v| Vec3::from_array(mesh.positions()[v as usize]).as_dvec3());
            let mut out = Vec::new();
            tet_triangles(&mesh, t, f, iso, &mut out);
            let gradient = tet_gradient(p, f);
            for tri in &out {
                let q = tri.keys.map(|k| {
                    let corner = |v: u64| t.iter().position(|&x| x as u64 == v).unwrap();
                    let (a, b) = (corner(k >> 32), corner(k & AT_VERTEX));
                    let s = ((iso - f[a]) / (f[b] - f[a])) as f64;
                    p[a] + (p[b] - p[a]) * s
                });
                let normal = (q[1] - q[0]).cross(q[2] - q[0]);
                if normal.length() > 1e-6 && gradient.length() > 1e-6 {
                    assert!(normal.dot(gradient) > 0.0, "f {f:?}, p {p:?}: a triangle faces decreasing f");
                    checked[inside_mask(f.map(|v| v >= iso)) as usize] += 1;
                }
            }
        }
        assert!(checked[1..15].iter().all(|&c| c > 20), "every case is exercised: {checked:?}");
    }

    #[test]
    fn isovalues_exactly_at_vertex_values_and_flat_regions_leave_no_cracks_or_duplicates() {
        // Integer-valued fields on a grid whose vertices sit at multiples of 1/4: the isovalues hit
        // vertex values exactly, and the clamped field is constant (= iso) over a whole region.
        type Named = (&'static str, fn(DVec3) -> f32);
        let fields: [Named; 3] = [
            ("plane", |p| (4.0 * p.x).round() as f32),
            ("clamped", |p| (4.0 * p.length()).round().min(2.0) as f32),
            ("manhattan", |p| (4.0 * (p.x.abs() + p.y.abs() + p.z.abs())).round() as f32),
        ];
        for (name, f) in fields {
            let mesh = structured_grid([8, 8, 8], GridSplit::Six, f);
            let values = &mesh.field("f").unwrap().values;
            for iso in [1.0f32, 2.0, 3.0] {
                let s = extract(&mesh, values, &[iso], None, None);
                if s.triangles.is_empty() {
                    continue;
                }
                let mut seen: Vec<[u32; 3]> = s.triangles.iter().map(|t| { let mut t = *t; t.sort(); t }).collect();
                seen.sort();
                assert!(seen.windows(2).all(|w| w[0] != w[1]), "{name} iso {iso}: duplicate triangles");
                let mut pos: Vec<[u32; 3]> = s.positions.iter().map(|p| p.map(f32::to_bits)).collect();
                pos.sort();
                assert!(pos.windows(2).all(|w| w[0] != w[1]), "{name} iso {iso}: duplicate vertices");
                let min_area = s.triangles.iter().map(|t| {
                    let p = t.map(|i| Vec3::from_array(s.positions[i as usize]).as_dvec3());
                    (p[1] - p[0]).cross(p[2] - p[0]).length()
                }).fold(f64::INFINITY, f64::min);
                assert!(min_area > 0.0, "{name} iso {iso}: zero-area triangle");
                // Surfaces that do not reach the box boundary must be closed.
                if name != "plane" && iso < 3.0 {
                    assert!(s.is_closed(), "{name} iso {iso}: not closed");
                }
            }
        }
    }
}
