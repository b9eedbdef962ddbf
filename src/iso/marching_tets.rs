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

/// A surface vertex's identity within one isovalue: `a << 32 | b` for the crossing on edge a < b,
/// `v << 32 | AT_VERTEX` for a crossing exactly at mesh vertex v. Corners are bucketed by `a`.
type Key = u64;
const AT_VERTEX: u64 = u32::MAX as u64;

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
    let (e1, e2, e3) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
    let det = e1.dot(e2.cross(e3));
    if det == 0.0 {
        return DVec3::ZERO;
    }
    let (d1, d2, d3) = ((f[1] - f[0]) as f64, (f[2] - f[0]) as f64, (f[3] - f[0]) as f64);
    (e2.cross(e3) * d1 + e3.cross(e1) * d2 + e1.cross(e2) * d3) / det
}

/// Append the triangles of one tet (as vertex keys, oriented along the gradient) to `out`.
fn tet_triangles(mesh: &TetMesh, values: &[f32], tet: usize, iso: f32, out: &mut Vec<Triangle>) {
    let t = mesh.tets()[tet];
    let f = t.map(|v| values[v as usize]);
    let inside = f.map(|v| v >= iso);
    let n_in = inside.iter().filter(|&&b| b).count();
    if n_in == 0 || n_in == 4 {
        return;
    }
    let (mut ins, mut outs) = ([0usize; 3], [0usize; 3]);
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
    // (inside corner, outside corner) pairs name crossing edges.
    let key = |(i, j): (usize, usize)| -> Key {
        if f[i] == iso {
            (t[i] as u64) << 32 | AT_VERTEX
        } else {
            (t[i].min(t[j]) as u64) << 32 | t[i].max(t[j]) as u64
        }
    };
    let p = mesh.corners(tet);
    let point = |(i, j): (usize, usize)| p[i] + (p[j] - p[i]) * ((iso - f[i]) / (f[j] - f[i])) as f64;
    let gradient = tet_gradient(p, f);
    let volume = ((p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0])) / 6.0).abs();
    let weighted_gradient = (gradient * volume).as_vec3().to_array();
    let mut emit = |a: (usize, usize), b: (usize, usize), c: (usize, usize)| {
        let (ka, kb, kc) = (key(a), key(b), key(c));
        if ka == kb || kb == kc || ka == kc {
            return;
        }
        let normal = (point(b) - point(a)).cross(point(c) - point(a));
        let keys = if normal.dot(gradient) >= 0.0 { [ka, kb, kc] } else { [ka, kc, kb] };
        out.push(Triangle { keys, weighted_gradient });
    };
    match n_in {
        1 => emit((ins[0], outs[0]), (ins[0], outs[1]), (ins[0], outs[2])),
        3 => emit((ins[0], outs[0]), (ins[1], outs[0]), (ins[2], outs[0])),
        _ => {
            // A quad with corners on edges (i0,o0), (i0,o1), (i1,o1), (i1,o0), in cyclic order; split on
            // the shorter diagonal.
            let q = [(ins[0], outs[0]), (ins[0], outs[1]), (ins[1], outs[1]), (ins[1], outs[0])];
            if (point(q[0]) - point(q[2])).length_squared() <= (point(q[1]) - point(q[3])).length_squared() {
                emit(q[0], q[1], q[2]);
                emit(q[0], q[2], q[3]);
            } else {
                emit(q[0], q[1], q[3]);
                emit(q[1], q[2], q[3]);
            }
        }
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
            return pool.install(|| extract_with_pool(mesh, values, isovalues, candidates, colour));
        }
    }
    extract_with_pool(mesh, values, isovalues, candidates, colour)
}

/// Candidate tets below which extraction stays on the calling thread.
const SMALL_QUERY: usize = 20_000;

fn extract_with_pool(mesh: &TetMesh, values: &[f32], isovalues: &[f32], candidates: Option<&[Vec<u32>]>, colour: Option<&[f32]>) -> IsoSurface {
    let mut out = IsoSurface { colour_values: colour.map(|_| Vec::new()), ..Default::default() };
    for (k, &iso) in isovalues.iter().enumerate() {
        // Chunks of tets scan in parallel into their own buffers (no allocation per tet), joined once.
        let parts: Vec<Vec<Triangle>> = match candidates {
            Some(c) => c[k].par_chunks(SCAN_CHUNK).map(|chunk| scan(mesh, values, iso, chunk.iter().map(|&t| t as usize))).collect(),
            None => (0..mesh.tet_count().div_ceil(SCAN_CHUNK))
                .into_par_iter()
                .map(|c| scan(mesh, values, iso, c * SCAN_CHUNK..((c + 1) * SCAN_CHUNK).min(mesh.tet_count())))
                .collect(),
        };
        let tris = parts.concat();
        append_surface(mesh, values, iso, k as u32, &tris, colour, &mut out);
    }
    out
}

/// The triangles of the tets in `tets` that the isosurface crosses.
fn scan(mesh: &TetMesh, values: &[f32], iso: f32, tets: impl Iterator<Item = usize>) -> Vec<Triangle> {
    let mut out = Vec::new();
    for t in tets {
        if crosses(mesh, values, t, iso) {
            tet_triangles(mesh, values, t, iso, &mut out);
        }
    }
    out
}

/// Tets per parallel scan job.
const SCAN_CHUNK: usize = 16_384;

/// Whether the isosurface crosses tet `t` (some corner inside, f >= iso, and some not): the cheap test
/// that rejects most tets of a full scan before any per-tet work.
#[inline]
fn crosses(mesh: &TetMesh, values: &[f32], t: usize, iso: f32) -> bool {
    let f = mesh.tets()[t].map(|v| values[v as usize]);
    let (lo, hi) = (f[0].min(f[1]).min(f[2].min(f[3])), f[0].max(f[1]).max(f[2].max(f[3])));
    hi >= iso && lo < iso
}

/// Number the distinct keys of one isovalue's triangles (one integer sort of the corner occurrences)
/// and append the vertices, normals and triangles to `out`.
fn append_surface(mesh: &TetMesh, values: &[f32], iso: f32, k: u32, tris: &[Triangle], colour: Option<&[f32]>, out: &mut IsoSurface) {
    let occurrences = sorted_occurrences(tris, mesh.point_count() as u64);
    let base = out.positions.len() as u32;
    // Runs of equal keys are the vertices; each run's corners sum their tets' gradients.
    let starts: Vec<usize> = (0..occurrences.len()).into_par_iter().filter(|&i| i == 0 || occurrences[i].0 != occurrences[i - 1].0).collect();
    let run = |v: usize| &occurrences[starts[v]..starts.get(v + 1).copied().unwrap_or(occurrences.len())];
    let keys: Vec<Key> = starts.par_iter().map(|&s| occurrences[s].0).collect();
    let sums: Vec<Vec3> = (0..starts.len()).into_par_iter().map(|v| run(v).iter().map(|&(_, i)| Vec3::from_array(tris[i as usize / 3].weighted_gradient)).sum()).collect();
    let mut corner = vec![0u32; occurrences.len()];
    for v in 0..starts.len() {
        for &(_, i) in run(v) {
            corner[i as usize] = base + v as u32;
        }
    }
    let pos = |v: u64| Vec3::from_array(mesh.positions()[v as usize]).as_dvec3();
    let verts: Vec<([f32; 3], f32)> = keys
        .par_iter()
        .map(|&key| {
            let (a, b) = (key >> 32, key & AT_VERTEX);
            if b == AT_VERTEX {
                return (pos(a).as_vec3().to_array(), colour.map_or(0.0, |c| c[a as usize]));
            }
            let s = (iso - values[a as usize]) / (values[b as usize] - values[a as usize]);
            let c = colour.map_or(0.0, |c| c[a as usize] + (c[b as usize] - c[a as usize]) * s);
            (pos(a).lerp(pos(b), s as f64).as_vec3().to_array(), c)
        })
        .collect();
    out.positions.extend(verts.iter().map(|v| v.0));
    out.normals.extend(sums.iter().map(|g| g.normalize_or_zero().to_array()));
    if let Some(values) = &mut out.colour_values {
        values.extend(verts.iter().map(|v| v.1));
    }
    out.triangles.extend(corner.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
    out.surface_of.extend(std::iter::repeat_n(k, tris.len()));
}

/// (key, corner index) of every triangle corner, sorted by key: a counting sort by the key's lower
/// vertex (linear; a mesh vertex has a handful of crossing edges), then each bucket sorted in place.
fn sorted_occurrences(tris: &[Triangle], points: u64) -> Vec<(Key, u32)> {
    let mut start = vec![0u32; points as usize + 1];
    for t in tris {
        for &k in &t.keys {
            start[(k >> 32) as usize + 1] += 1;
        }
    }
    for i in 1..start.len() {
        start[i] += start[i - 1];
    }
    let mut sorted = vec![(0u64, 0u32); tris.len() * 3];
    let mut next = start.clone();
    for (i, t) in tris.iter().enumerate() {
        for (c, &k) in t.keys.iter().enumerate() {
            let slot = &mut next[(k >> 32) as usize];
            sorted[*slot as usize] = (k, (3 * i + c) as u32);
            *slot += 1;
        }
    }
    for w in start.windows(2) {
        if w[1] - w[0] > 1 {
            sorted[w[0] as usize..w[1] as usize].sort_unstable();
        }
    }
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
