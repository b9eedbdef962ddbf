//! Marching Tetrahedra: the isosurface of a point field, as an indexed triangle mesh.
//!
//! Rule for values equal to the isovalue: a vertex is *inside* when f >= iso. An edge crosses when one end
//! is inside and the other not; its surface vertex sits where the linear field equals iso. Each crossing
//! edge gives exactly one shared vertex, keyed by (isovalue, the edge's two global vertex indices), so
//! shared faces give identical pieces on both sides and closed isosurfaces are closed 2-manifolds. Where
//! the crossing lands exactly on a mesh vertex (f = iso there), the surface vertex is keyed by that mesh
//! vertex instead, so every edge meeting there shares it; triangles that collapse (two equal keys) are
//! dropped, which leaves no zero-area and no duplicate triangles. Triangles face increasing f.
//! Normals are the normalised field gradient at the mesh vertices (volume-weighted average over the
//! crossing tets that contain them), interpolated along the edge.

use crate::mesh::TetMesh;
use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// A surface vertex's identity: (isovalue index, a, b) for the crossing on edge a < b, or
/// (isovalue index, v, u32::MAX) for a crossing exactly at mesh vertex v.
type Key = (u32, u32, u32);
const AT_VERTEX: u32 = u32::MAX;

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
fn tet_triangles(mesh: &TetMesh, values: &[f32], tet: usize, k: u32, iso: f32, out: &mut Vec<[Key; 3]>) {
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
            (k, t[i], AT_VERTEX)
        } else {
            (k, t[i].min(t[j]), t[i].max(t[j]))
        }
    };
    let p = mesh.corners(tet);
    let point = |(i, j): (usize, usize)| p[i] + (p[j] - p[i]) * ((iso - f[i]) / (f[j] - f[i])) as f64;
    let gradient = tet_gradient(p, f);
    let mut emit = |a: (usize, usize), b: (usize, usize), c: (usize, usize)| {
        let (ka, kb, kc) = (key(a), key(b), key(c));
        if ka == kb || kb == kc || ka == kc {
            return;
        }
        let n = (point(b) - point(a)).cross(point(c) - point(a));
        out.push(if n.dot(gradient) >= 0.0 { [ka, kb, kc] } else { [ka, kc, kb] });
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
    let mut tris: Vec<[Key; 3]> = Vec::new();
    let mut crossing: Vec<u32> = Vec::new();
    for (k, &iso) in isovalues.iter().enumerate() {
        // One growing buffer per rayon job, no allocation per tet.
        let visit = |(mut t_acc, mut c_acc): (Vec<[Key; 3]>, Vec<u32>), t: usize| {
            let before = t_acc.len();
            tet_triangles(mesh, values, t, k as u32, iso, &mut t_acc);
            if t_acc.len() > before {
                c_acc.push(t as u32);
            }
            (t_acc, c_acc)
        };
        let merge = |(mut a, mut ca): (Vec<[Key; 3]>, Vec<u32>), (b, cb): (Vec<[Key; 3]>, Vec<u32>)| {
            a.extend(b);
            ca.extend(cb);
            (a, ca)
        };
        let (t, c) = match candidates {
            Some(c) => c[k].par_iter().map(|&t| t as usize).fold(Default::default, visit).reduce(Default::default, merge),
            None => (0..mesh.tet_count()).into_par_iter().fold(Default::default, visit).reduce(Default::default, merge),
        };
        tris.extend(t);
        crossing.extend(c);
    }
    // One vertex per key: sort the key occurrences once, number distinct keys in order.
    let mut occurrences: Vec<(Key, u32)> = tris.iter().flatten().enumerate().map(|(i, &k)| (k, i as u32)).collect();
    occurrences.par_sort_unstable_by_key(|o| o.0);
    let mut keys: Vec<Key> = Vec::new();
    let mut corner = vec![0u32; occurrences.len()];
    for (k, i) in occurrences {
        if keys.last() != Some(&k) {
            keys.push(k);
        }
        corner[i as usize] = (keys.len() - 1) as u32;
    }
    let triangles: Vec<[u32; 3]> = corner.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let surface_of: Vec<u32> = tris.iter().map(|t| t[0].0).collect();
    let gradients = vertex_gradients(mesh, values, &mut crossing);
    let grad_at = |v: u32| gradients.binary_search_by_key(&v, |g| g.0).map(|i| gradients[i].1).unwrap_or(DVec3::ZERO);
    let pos = |v: u32| Vec3::from_array(mesh.positions()[v as usize]).as_dvec3();
    let lerp_t = |k: &Key| ((isovalues[k.0 as usize] - values[k.1 as usize]) / (values[k.2 as usize] - values[k.1 as usize])) as f64;
    let verts: Vec<([f32; 3], [f32; 3], f32)> = keys
        .par_iter()
        .map(|k| {
            let (p, g, c) = if k.2 == AT_VERTEX {
                (pos(k.1), grad_at(k.1), colour.map_or(0.0, |c| c[k.1 as usize]))
            } else {
                let s = lerp_t(k);
                let c = colour.map_or(0.0, |c| c[k.1 as usize] + (c[k.2 as usize] - c[k.1 as usize]) * s as f32);
                (pos(k.1).lerp(pos(k.2), s), grad_at(k.1).lerp(grad_at(k.2), s), c)
            };
            (p.as_vec3().to_array(), g.normalize_or_zero().as_vec3().to_array(), c)
        })
        .collect();
    IsoSurface {
        positions: verts.iter().map(|v| v.0).collect(),
        normals: verts.iter().map(|v| v.1).collect(),
        triangles,
        surface_of,
        colour_values: colour.map(|_| verts.iter().map(|v| v.2).collect()),
    }
}

/// Volume-weighted field gradient at every vertex of the crossing tets, sorted by vertex.
fn vertex_gradients(mesh: &TetMesh, values: &[f32], crossing: &mut Vec<u32>) -> Vec<(u32, DVec3)> {
    crossing.par_sort_unstable();
    crossing.dedup();
    // Each crossing tet's gradient times its volume, and its volume.
    let per_tet: Vec<(DVec3, f64)> = crossing
        .par_iter()
        .map(|&t| {
            let p = mesh.corners(t as usize);
            let g = tet_gradient(p, mesh.tets()[t as usize].map(|v| values[v as usize]));
            let vol = ((p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0])) / 6.0).abs();
            (g * vol, vol)
        })
        .collect();
    // (vertex, crossing tet) pairs, sorted by vertex: small entries sort fast.
    let mut pairs: Vec<(u32, u32)> = crossing.iter().enumerate().flat_map(|(i, &t)| mesh.tets()[t as usize].map(|v| (v, i as u32))).collect();
    pairs.par_sort_unstable();
    let mut out: Vec<(u32, DVec3)> = Vec::new();
    let mut weight = 0.0;
    for (v, i) in pairs {
        let (g, w) = per_tet[i as usize];
        match out.last_mut() {
            Some(last) if last.0 == v => {
                last.1 += g;
                weight += w;
            }
            _ => {
                if let Some(last) = out.last_mut() {
                    last.1 /= weight.max(f64::MIN_POSITIVE);
                }
                out.push((v, g));
                weight = w;
            }
        }
    }
    if let Some(last) = out.last_mut() {
        last.1 /= weight.max(f64::MIN_POSITIVE);
    }
    out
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
