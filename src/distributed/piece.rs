//! Each rank's share of the mesh. The pieces of a partitioned dataset (`.pvtu`, `.pvtk`, a `.pvd`
//! step) are dealt to the ranks in contiguous blocks balanced by the cell counts in their headers,
//! and each rank reads only its own. A single-file mesh is read by every rank and cut by recursive
//! coordinate bisection (which needs the whole mesh in every rank: the note says so).
//!
//! Every point carries a key naming it on every rank: its global id where the file has them (or the
//! whole mesh's point index), else its exact coordinates, as the serial `.pvtu` merge welds.

use super::comm::Comm;
use crate::io::partitioned::PieceIndex;
use crate::io::ReadOptions;
use crate::mesh::build::build_with_origins;
use crate::mesh::partition::{partition, piece, PartitionMethod};
use crate::{Error, FieldSelection, Result, TetMesh};
use std::ops::Range;
use std::path::Path;
use web_time::Instant;

/// A point's name on every rank: `[global id, 0, 0]`, or its coordinates' f64 bits.
pub type PointKey = [u64; 3];

/// One rank's part of a distributed mesh.
#[derive(Debug)]
pub struct LocalPiece {
    /// The whole mesh's name (its file).
    pub label: String,
    /// The built-in default scene's mesh, which draws its isosurfaces and outline.
    pub default_scene: bool,
    pub mesh: TetMesh,
    /// Each point's key, by the mesh's point index.
    pub keys: Vec<PointKey>,
    /// What this rank read: "pieces 2-3 of 8 (1.2 M cells)", or "the whole file, part 2 of 4 by bisection".
    pub read: String,
    /// Whether this rank read more than its part (a single file, cut after reading).
    pub read_whole: bool,
    pub read_ms: f64,
}

impl LocalPiece {
    /// Part `rank` of `mesh` (named `label`) as `part_of` cuts it; the keys are the mesh's point indices.
    pub fn of_mesh(mesh: &TetMesh, label: &str, part_of: &[u32], rank: u32) -> Result<LocalPiece> {
        let start = Instant::now();
        let (mesh, ids) = piece(mesh, part_of, rank)?;
        let keys = ids.into_iter().map(|g| [g, 0, 0]).collect();
        Ok(LocalPiece { label: label.into(), default_scene: false, mesh, keys, read: format!("part {rank} of a mesh in memory"), read_whole: false, read_ms: ms(start) })
    }

    /// This rank's part of `path`, or of the built-in default scene where there is none.
    pub fn read_or_default(comm: &dyn Comm, path: Option<&Path>, fields: &FieldSelection, options: impl Into<ReadOptions>) -> Result<LocalPiece> {
        let Some(path) = path else {
            let whole = crate::render::Input::default_scene();
            let part_of = partition(&whole.mesh, comm.size(), PartitionMethod::Rcb)?;
            let mut piece = LocalPiece::of_mesh(&whole.mesh, &whole.label, &part_of, comm.rank())?;
            piece.default_scene = true;
            piece.read = format!("the default scene, part {} of {} by bisection", comm.rank(), comm.size());
            return Ok(piece);
        };
        LocalPiece::read(comm, path, fields, options)
    }

    /// This rank's share of `path` (see the module's comment), with the fields `fields`.
    pub fn read(comm: &dyn Comm, path: &Path, fields: &FieldSelection, options: impl Into<ReadOptions>) -> Result<LocalPiece> {
        let options = options.into();
        let start = Instant::now();
        let (rank, ranks) = (comm.rank(), comm.size());
        let Some(index) = PieceIndex::of(path, options.step)? else {
            let whole = crate::io::load_step(path, fields, options)?;
            let part_of = partition(&whole, ranks, PartitionMethod::Rcb)?;
            let mut piece = LocalPiece::of_mesh(&whole, &path.display().to_string(), &part_of, rank)?;
            piece.read = format!("the whole file ({} tets), part {rank} of {ranks} by bisection", whole.tet_count());
            (piece.read_whole, piece.read_ms) = (true, ms(start));
            return Ok(piece);
        };
        let (weights, cells) = index.weights()?;
        let mine = deal(&weights, ranks).map_err(|e| Error::Usage(format!("{}: {e}", path.display())))?[rank as usize].clone();
        let raw = index.read(mine.clone(), &with_ids(fields, index.global_ids.as_deref()))?;
        let ids = match &index.global_ids {
            Some(name) => Some(raw.exact.iter().find(|e| &e.0 == name).map(|e| e.2.clone()).ok_or_else(|| {
                Error::format(path, None, format!("pieces {mine:?}: the index names global ids '{name}', but not every piece holds them"))
            })?),
            None => None,
        };
        let points = raw.points.clone();
        let (mesh, origins) = build_with_origins(raw).map_err(|e| e.in_file(path))?;
        let keys = origins
            .iter()
            .enumerate()
            .map(|(i, &o)| match (&ids, points.get(o)) {
                (Some(ids), Some(_)) => [ids[o] as u64, 0, 0],
                (None, Some(p)) => p.map(f64::to_bits),
                // A prism's centroid, made here: no other rank has it.
                (_, None) => [u64::MAX, rank as u64, i as u64],
            })
            .collect();
        let weight: u64 = weights[mine.clone()].iter().sum();
        let what = if cells { format!("{weight} cells") } else { format!("{:.1} MB", weight as f64 / 1e6) };
        let which = if mine.len() == 1 { format!("piece {}", mine.start) } else { format!("pieces {}-{}", mine.start, mine.end - 1) };
        let read = format!("{which} of {} ({what})", weights.len());
        Ok(LocalPiece { label: path.display().to_string(), default_scene: false, mesh, keys, read, read_whole: false, read_ms: ms(start) })
    }
}

/// The fields to read, with the global id array kept exactly (f32 holds whole numbers below 2^24 only).
fn with_ids(fields: &FieldSelection, global_ids: Option<&str>) -> FieldSelection {
    match global_ids {
        None => fields.clone(),
        Some(name) => FieldSelection::WithExact { fields: Box::new(fields.clone()), exact: vec![name.to_string()] },
    }
}

fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// Deal pieces of these weights to `ranks` in contiguous blocks, each block's total as near its
/// share of the whole as the pieces allow; every rank gets at least one piece.
pub fn deal(weights: &[u64], ranks: u32) -> Result<Vec<Range<usize>>> {
    let (n, ranks) = (weights.len(), ranks as usize);
    if n < ranks {
        return Err(Error::Usage(format!(
            "{n} pieces for {ranks} ranks: run at most {n} ranks, or cut the mesh finer (tetvr partition FILE --parts {ranks} -o OUT.pvtu)"
        )));
    }
    let mut before = vec![0u64; n + 1];
    for (i, w) in weights.iter().enumerate() {
        before[i + 1] = before[i] + w;
    }
    let total = before[n] as f64;
    let mut starts = vec![0usize];
    for r in 1..ranks {
        let share = total * r as f64 / ranks as f64;
        // Leave at least one piece for each rank after this one, take at least one for each before.
        let (lo, hi) = (starts[r - 1] + 1, n - (ranks - r));
        let cut = (lo..=hi).min_by(|&a, &b| (before[a] as f64 - share).abs().total_cmp(&(before[b] as f64 - share).abs())).expect("lo <= hi");
        starts.push(cut);
    }
    starts.push(n);
    Ok(starts.windows(2).map(|w| w[0]..w[1]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_are_dealt_in_balanced_contiguous_blocks() {
        assert_eq!(deal(&[10, 10, 10, 10], 2).unwrap(), vec![0..2, 2..4]);
        assert_eq!(deal(&[30, 5, 5, 5, 5], 2).unwrap(), vec![0..1, 1..5]);
        assert_eq!(deal(&[1, 1, 100], 3).unwrap(), vec![0..1, 1..2, 2..3]);
        assert_eq!(deal(&[0, 0, 0], 2).unwrap().len(), 2);
        let e = deal(&[5, 5], 3).unwrap_err().to_string();
        assert!(e.contains("2 pieces for 3 ranks") && e.contains("--parts 3"), "{e}");
    }
}
