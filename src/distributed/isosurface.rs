//! Distributed isosurfaces: each rank extracts its piece's surface with every vertex keyed by the
//! global keys of its edge's ends (`iso::extract_keyed`), and rank 0 welds the pieces by those
//! keys: one surface with the single process's triangles, closed where that one is, each interface
//! vertex's normal summed over the tets of every rank.

use super::comm::{Comm, CommExt};
use super::piece::{LocalPiece, PointKey};
use crate::iso::marching_tets::{Key, AT_VERTEX};
use crate::iso::{extract_keyed, IsoSurface};
use crate::render::IsoOptions;
use crate::{Error, Result};
use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};
use std::collections::HashMap;
use web_time::Instant;

/// A vertex as it travels to rank 0.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct WireVertex {
    /// The sorted keys of its edge's ends, or a mesh vertex's key and `[u64::MAX; 3]`.
    key: [u64; 6],
    position: [f64; 3],
    gradient_sum: [f32; 3],
    colour: f32,
    surface: u32,
    _pad: u32,
}

/// A triangle as it travels: its corners (indices into its rank's vertices) and isovalue.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct WireTriangle {
    corners: [u32; 3],
    surface: u32,
}

/// What a distributed extraction did, on rank 0.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DistributedIso {
    /// Each rank's own piece of the surface: triangles and extraction time.
    pub rank_triangles: Vec<usize>,
    pub rank_ms: Vec<f64>,
    /// Welding on rank 0.
    pub weld_ms: f64,
}

/// One rank's piece of a surface, with what welding needs of each vertex.
pub struct PieceSurface {
    pub surface: IsoSurface,
    /// The global keys of the vertex's edge's ends (see `WireVertex::key`).
    pub keys: Vec<[u64; 6]>,
    pub gradient_sums: Vec<[f32; 3]>,
}

/// This rank's piece of the isosurfaces of point field `field` at `isovalues`, with each vertex's
/// global key and gradient sum.
pub fn piece_surface(piece: &LocalPiece, field: &str, isovalues: &[f32], options: &IsoOptions) -> Result<PieceSurface> {
    if let Some(v) = isovalues.iter().find(|v| !v.is_finite()) {
        return Err(Error::Usage(format!("isovalue {v}: give finite values")));
    }
    let (values, colour) = options.fields(&piece.mesh, field)?;
    let (surface, keyed) = extract_keyed(&piece.mesh, values, isovalues, colour);
    let keys = keyed.keys.iter().map(|&k| global_key(&piece.keys, k)).collect();
    Ok(PieceSurface { surface, keys, gradient_sums: keyed.gradient_sums })
}

/// A local vertex key in the global keys of its edge's ends (sorted), or of its mesh vertex.
fn global_key(keys: &[PointKey], k: Key) -> [u64; 6] {
    let (a, b) = (k >> 32, k & AT_VERTEX);
    let ka = keys[a as usize];
    let kb = if b == AT_VERTEX { [u64::MAX; 3] } else { keys[b as usize] };
    let (lo, hi) = if b == AT_VERTEX || ka <= kb { (ka, kb) } else { (kb, ka) };
    bytemuck::cast([lo, hi])
}

/// The whole surface on rank 0 (positions relative to `origin`), None elsewhere (collective).
pub fn isosurface(comm: &dyn Comm, piece: &LocalPiece, field: &str, isovalues: &[f32], options: &IsoOptions, origin: DVec3) -> Result<Option<(IsoSurface, DistributedIso)>> {
    let start = Instant::now();
    let PieceSurface { surface, keys, gradient_sums: sums } = comm.agree(piece_surface(piece, field, isovalues, options))?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let piece_origin = piece.mesh.origin();
    let mut surface_of_vertex = vec![0u32; surface.positions.len()];
    for (t, &k) in surface.triangles.iter().zip(&surface.surface_of) {
        for &c in t {
            surface_of_vertex[c as usize] = k;
        }
    }
    let vertices: Vec<WireVertex> = (0..surface.positions.len())
        .map(|i| WireVertex {
            key: keys[i],
            position: (Vec3::from_array(surface.positions[i]).as_dvec3() + piece_origin).to_array(),
            gradient_sum: sums[i],
            colour: surface.colour_values.as_ref().map_or(0.0, |c| c[i]),
            surface: surface_of_vertex[i],
            _pad: 0,
        })
        .collect();
    let triangles: Vec<WireTriangle> = surface.triangles.iter().zip(&surface.surface_of).map(|(&corners, &surface)| WireTriangle { corners, surface }).collect();
    let mut message = Vec::with_capacity(16 + vertices.len() * 96 + triangles.len() * 16);
    message.extend((vertices.len() as u64).to_le_bytes());
    message.extend((triangles.len() as u64).to_le_bytes());
    message.extend_from_slice(bytemuck::cast_slice(&vertices));
    message.extend_from_slice(bytemuck::cast_slice(&triangles));
    let stats = comm.gather(&[ms.to_le_bytes(), (triangles.len() as f64).to_le_bytes()].concat())?;
    let Some(pieces) = comm.gather(&message)? else { return Ok(None) };
    let stats = stats.expect("rank 0 gathers both");
    let start = Instant::now();
    let whole = weld(&pieces, isovalues.len() as u32, options.colour_by.is_some(), origin)?;
    let read = |b: &[u8], k: usize| f64::from_le_bytes(b[8 * k..8 * k + 8].try_into().expect("8 bytes"));
    let report = DistributedIso {
        rank_ms: stats.iter().map(|s| read(s, 0)).collect(),
        rank_triangles: stats.iter().map(|s| read(s, 1) as usize).collect(),
        weld_ms: start.elapsed().as_secs_f64() * 1e3,
    };
    Ok(Some((whole, report)))
}

/// Every rank's piece in one surface: vertices with equal keys merged (the first rank's position
/// and colour, the gradient sums added), triangles by isovalue, then by rank.
fn weld(pieces: &[Vec<u8>], surfaces: u32, colour: bool, origin: DVec3) -> Result<IsoSurface> {
    let mut decoded = Vec::with_capacity(pieces.len());
    for (rank, m) in pieces.iter().enumerate() {
        let bad = || Error::Rank { rank: rank as u32, message: format!("sent a {}-byte surface that does not hold its counts", m.len()) };
        let count = |k: usize| m.get(8 * k..8 * k + 8).map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")) as usize).ok_or_else(bad);
        let (nv, nt) = (count(0)?, count(1)?);
        let vertex_end = 16 + nv * std::mem::size_of::<WireVertex>();
        if m.len() != vertex_end + nt * std::mem::size_of::<WireTriangle>() {
            return Err(bad());
        }
        let vertices: Vec<WireVertex> = bytemuck::pod_collect_to_vec(&m[16..vertex_end]);
        let triangles: Vec<WireTriangle> = bytemuck::pod_collect_to_vec(&m[vertex_end..]);
        decoded.push((vertices, triangles));
    }
    let mut out = IsoSurface { colour_values: colour.then(Vec::new), ..Default::default() };
    let mut sums: Vec<DVec3> = Vec::new();
    let mut index: HashMap<(u32, [u64; 6]), u32> = HashMap::new();
    for k in 0..surfaces {
        for (vertices, triangles) in &decoded {
            let mut local = vec![u32::MAX; vertices.len()];
            for t in triangles.iter().filter(|t| t.surface == k) {
                let mut corners = [0u32; 3];
                for (slot, &c) in corners.iter_mut().zip(&t.corners) {
                    let v = vertices.get(c as usize).ok_or_else(|| Error::Usage(format!("a triangle's corner {c} past its piece's {} vertices", vertices.len())))?;
                    if local[c as usize] == u32::MAX {
                        local[c as usize] = *index.entry((k, v.key)).or_insert_with(|| {
                            out.positions.push((DVec3::from_array(v.position) - origin).as_vec3().to_array());
                            out.normals.push([0.0; 3]);
                            sums.push(DVec3::ZERO);
                            if let Some(c) = &mut out.colour_values {
                                c.push(v.colour);
                            }
                            (out.positions.len() - 1) as u32
                        });
                        sums[local[c as usize] as usize] += Vec3::from_array(v.gradient_sum).as_dvec3();
                    }
                    *slot = local[c as usize];
                }
                out.triangles.push(corners);
                out.surface_of.push(k);
            }
        }
    }
    for (n, s) in out.normals.iter_mut().zip(&sums) {
        *n = s.normalize_or_zero().as_vec3().to_array();
    }
    Ok(out)
}
