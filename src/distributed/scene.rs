//! A rank's scene: its piece of the mesh, with everything that must be the same on every rank found
//! over all of them, so each rank's picture is its share of the whole mesh's picture:
//! - the field's range, min and max over every rank, percentiles over every point counted once;
//! - the default opacity unit, from the whole mesh's volume and boundary area (interfaces are no
//!   boundary) and its volume-weighted extinction;
//! - the pre-integration table's length, the longest edge of any piece;
//! - the bounds the camera frames, and the tet count the statistics give.

use super::comm::{Comm, CommExt};
use super::interfaces::{boundary_points, counted_points, piece_boundary};
use super::piece::{LocalPiece, PointKey};
use super::rendezvous::rendezvous;
use crate::mesh::Association;
use crate::optics::context::ContextKind;
use crate::optics::opacity_unit::ChordSums;
use crate::render::scene::{default_context, derive_fields_with, resolve_range_with, Resolved};
use crate::render::{Input, Scene, SceneOptions};
use crate::{FaceAdjacency, Field, Result, TetMesh};
use glam::DVec3;
use std::sync::Arc;

/// One rank's scene with what it needs of the whole mesh.
#[derive(Debug)]
pub struct DistributedScene {
    pub scene: Scene,
    /// The whole mesh's bounds.
    pub bounds: (DVec3, DVec3),
    /// Tets over all ranks.
    pub tets: usize,
    /// What this rank read (`LocalPiece::read`), and whether it read more than its piece.
    pub read: String,
    pub read_whole: bool,
}

impl DistributedScene {
    /// The camera `options` describe, framing the whole mesh.
    pub fn camera(&self, options: &crate::render::RenderOptions) -> Result<crate::camera::Camera> {
        options.camera.camera(self.bounds)
    }
}

/// The scene `options` describe on this rank's piece (collective).
pub fn scene(comm: &dyn Comm, piece: LocalPiece, options: &SceneOptions) -> Result<DistributedScene> {
    let LocalPiece { label, default_scene, mesh, keys, read, read_whole, read_ms } = piece;
    let mut input = Input { label, mesh: Arc::new(mesh), load_ms: read_ms, default_scene, source: None };
    let adjacency = Arc::new(comm.agree(FaceAdjacency::build(&input.mesh))?);
    // Collective when called (cell to point), so agreed on after.
    let derived = derive_fields_with(&mut input, options, &|mesh, cells| cell_to_point(comm, mesh, &keys, &adjacency, cells));
    let (field, log) = comm.agree(derived)?;
    let mesh = &input.mesh;
    let context = options.context.unwrap_or(default_context(default_scene));
    let boundary = piece_boundary(comm, mesh, &keys, &adjacency, context == ContextKind::Outline)?;
    let values = mesh.field(&field)?;
    let counted = match values.association {
        Association::Point => Some(counted_points(comm, mesh, &keys, &adjacency)?),
        Association::Cell => None,
    };
    let (lo, hi) = values.range();
    let min_max = (comm.min(&[lo as f64])?[0], comm.max(&[hi as f64])?[0]);
    let range = comm.agree(resolve_range_with(options.range, min_max, log, |p| percentile(comm, values, counted.as_deref(), p)))?;
    let (local_lo, local_hi) = mesh.bounds();
    let bounds = (DVec3::from_slice(&comm.min(&local_lo.to_array())?), DVec3::from_slice(&comm.max(&local_hi.to_array())?));
    let opacity_unit = match options.given_opacity_unit()? {
        Some(unit) => unit,
        None => {
            let tf = comm.agree(options.transfer_function_per_unit_one(range))?;
            let local = ChordSums::of(mesh, &boundary.outer_faces, values, &tf);
            let s = comm.sum(&[local.volume, local.boundary_area, local.weighted_extinction])?;
            let whole = ChordSums { volume: s[0], boundary_area: s[1], weighted_extinction: s[2] };
            whole.unit().unwrap_or((bounds.1 - bounds.0).length() / 20.0)
        }
    };
    let longest_edge = comm.max(&[mesh.longest_edge()])?[0];
    let tets = comm.sum(&[mesh.tet_count() as f64])?[0] as usize;
    let resolved = Resolved { field, log, range, opacity_unit, longest_edge, diagonal: (bounds.1 - bounds.0).length() };
    let scene = comm.agree(Scene::from_resolved(input, options, resolved, Some(adjacency.clone()), Some(Arc::new(boundary))))?;
    // Smooth isosurfaces' vertex gradients, each interface vertex's sums added over the ranks that
    // share it: collective, so made here rather than on first use.
    comm.agree(scene.iso_normals_with(|sums| add_over_ranks(comm, scene.mesh(), &keys, &adjacency, sums)))?;
    Ok(DistributedScene { scene, bounds, tets, read, read_whole })
}

/// A cell field's point version over every rank (collective): each point's sums of its tets'
/// volumes and volume-weighted values, added over the ranks that share it (they all hold it on
/// their boundary), divided.
fn cell_to_point(comm: &dyn Comm, mesh: &TetMesh, keys: &[PointKey], adjacency: &FaceAdjacency, cells: &Field) -> Result<Field> {
    let mut sums = mesh.cell_sums_at_points(cells);
    add_over_ranks(comm, mesh, keys, adjacency, &mut sums)?;
    Ok(Field::from_point_sums(cells, &sums))
}

/// Per-point sums completed over every rank (collective): each point on the piece's boundary takes
/// the total of the ranks that hold it (they all hold it on their boundary).
fn add_over_ranks<const N: usize>(comm: &dyn Comm, mesh: &TetMesh, keys: &[PointKey], adjacency: &FaceAdjacency, sums: &mut [[f64; N]]) -> Result<()>
where
    [f64; N]: bytemuck::Pod,
{
    let shared = boundary_points(mesh, adjacency);
    let offers: Vec<(PointKey, [f64; N])> = shared.iter().map(|&v| (keys[v as usize], sums[v as usize])).collect();
    let totals = rendezvous(comm, &offers, |_, o| {
        let total = o.iter().fold([0.0; N], |mut a, x| {
            a.iter_mut().zip(x.1).for_each(|(a, b)| *a += b);
            a
        });
        vec![total; o.len()]
    })?;
    for (&v, t) in shared.iter().zip(totals) {
        sums[v as usize] = t;
    }
    Ok(())
}

/// The `p`-th percentile (nearest rank) of the field over every rank, each value counted once (a
/// point's by the rank `counted` says; every cell), found by bisecting on the values' order: 32
/// rounds of one sum each, exact.
pub fn percentile(comm: &dyn Comm, field: &Field, counted: Option<&[bool]>, p: f64) -> Result<f64> {
    let mine = || field.values.iter().enumerate().filter(|(i, _)| counted.is_none_or(|c| c[*i])).map(|(_, v)| order_key(*v));
    let n = comm.sum(&[mine().count() as f64])?[0] as u64;
    if n == 0 {
        return Ok(0.0);
    }
    let rank = ((p.clamp(0.0, 100.0) / 100.0) * (n - 1) as f64).round() as u64;
    // The least key with more than `rank` values at or below it.
    let (mut lo, mut hi) = (0u32, u32::MAX);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        let below = comm.sum(&[mine().filter(|&k| k <= mid).count() as f64])?[0] as u64;
        if below > rank {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    Ok(from_order_key(lo) as f64)
}

/// f32 bits reordered so integers compare as `f32::total_cmp` does.
fn order_key(v: f32) -> u32 {
    let b = v.to_bits();
    if b >> 31 == 1 { !b } else { b | 1 << 31 }
}

fn from_order_key(k: u32) -> f32 {
    f32::from_bits(if k >> 31 == 1 { k & !(1 << 31) } else { !k })
}

#[cfg(test)]
mod tests {
    use super::super::comm::LocalComm;
    use super::*;

    #[test]
    fn order_keys_sort_as_floats_and_invert() {
        let v = [-3.5f32, -0.0, 0.0, 1e-30, 2.0, f32::MAX, f32::MIN];
        for &x in &v {
            assert_eq!(from_order_key(order_key(x)).to_bits(), x.to_bits());
        }
        let mut sorted = v;
        sorted.sort_by(f32::total_cmp);
        let mut by_key = v;
        by_key.sort_by_key(|x| order_key(*x));
        assert_eq!(sorted.map(f32::to_bits), by_key.map(f32::to_bits));
    }

    /// Values dealt over three ranks, some counted twice but marked on one: the percentiles of the
    /// whole list.
    #[test]
    fn percentiles_over_ranks_are_the_whole_fields() {
        let all: Vec<f32> = (0..1000).map(|i| ((i * 7919) % 1000) as f32 * 0.37 - 50.0).collect();
        let whole = Field { name: "f".into(), association: Association::Point, components: 1, values: all.clone() };
        let out = LocalComm::run(3, |c| {
            let r = c.rank() as usize;
            // Each rank holds its third and, uncounted, the first ten of the next rank's.
            let mine: Vec<f32> = all.iter().copied().skip(r * 334).take(334).chain(all.iter().copied().skip((r + 1) * 334).take(10)).collect();
            let counted: Vec<bool> = (0..mine.len()).map(|i| i < 334.min(all.len() - r * 334)).collect();
            let field = Field { values: mine, ..whole.clone() };
            [0.0, 2.0, 50.0, 98.0, 100.0].map(|p| percentile(c, &field, Some(&counted), p).unwrap())
        });
        for ps in out {
            assert_eq!(ps, [0.0, 2.0, 50.0, 98.0, 100.0].map(|p| whole.percentile(p).unwrap() as f64));
        }
    }
}
