//! Empty-space skipping: the tets a transfer function makes wholly transparent are left out of the
//! walk, and rays jump over them.
//!
//! A tet is hidden when every table entry a segment inside it can read has zero optical depth (its
//! colour is then zero too: the table stores colour per unit opacity) and it holds no isosurface. The
//! walk then sees only the visible tets, as a mesh of its own: a face into a hidden tet is a boundary
//! face, and a BVH over those faces (with the visible tets' faces on the mesh's boundary) finds where
//! a ray enters the visible part next, exactly as it finds a re-entry into a non-convex mesh. The CPU
//! walk reads one bit per tet to know a hidden neighbour; the GPU's cells are built with those faces
//! as boundaries (`visible_links`). A segment in a hidden tet composites as zero, so the picture is
//! the same up to rounding where a jump's entry point is computed from the entry face rather than
//! carried from the previous tet's exit.
//!
//! Built once per transfer function, field and isosurfaces, reused across frames.

use super::bvh::BoundaryBvh;
use crate::mesh::adjacency::BOUNDARY;
use crate::mesh::{Association, FaceAdjacency, Field, TetMesh};
use crate::optics::{IsoLayer, PreintegrationTable};
use rayon::prelude::*;
use web_time::Instant;

crate::render::options::named!(
    /// Whether rays skip the tets the transfer function hides (`--empty-space`).
    EmptySpaceMode {
        /// Where at least `AUTO_MIN_HIDDEN` of the tets are hidden and, for ray casting, the hidden
        /// part is deep enough for a jump to pay (`AUTO_MIN_DEPTH`).
        Auto = "auto",
        /// Whenever any tet is hidden.
        On = "on",
        /// Walk every tet.
        Off = "off",
    }
);

/// The share of hidden tets from which `Auto` skips: below it the walk saves little and the visible
/// part's boundary BVH costs memory and entry searches.
pub const AUTO_MIN_HIDDEN: f64 = 0.1;

/// The hidden tets per face between a visible and a hidden tet from which `Auto` lets rays jump:
/// about how many tets a jump skips. A jump is a BVH search, dearer than a few dozen tet steps: the
/// default scene under a colormap transparent below 90% of its range, its two isosurfaces kept,
/// has about 3 and rendered 0.8x as fast skipping, where post.vtk and kiefer, with hundreds, render
/// 9.5x and 12.9x as fast (`benches/empty_space.sh`, 2026-12-22; RESULTS.md has the table).
pub const AUTO_MIN_DEPTH: f64 = 16.0;

/// The visible part of a mesh: which tets are hidden (one bit each) and its boundary's BVH.
pub struct EmptySpace {
    pub hidden: HiddenTets,
    pub bvh: BoundaryBvh,
    pub stats: EmptySpaceStats,
}

/// One bit per tet, set where the tet is hidden.
pub struct HiddenTets(Vec<u64>);

impl HiddenTets {
    fn of(hidden: &[bool]) -> HiddenTets {
        HiddenTets(hidden.chunks(64).map(|c| c.iter().enumerate().fold(0u64, |bits, (k, &h)| bits | (h as u64) << k)).collect())
    }

    #[inline(always)]
    pub fn contains(&self, tet: usize) -> bool {
        self.0[tet >> 6] >> (tet & 63) & 1 == 1
    }

    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.0.as_slice())
    }
}

/// What skipping costs and leaves out.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct EmptySpaceStats {
    pub hidden_tets: u64,
    /// Boundary faces of the visible part (where rays may enter it).
    pub faces: u64,
    /// Those of them between a visible and a hidden tet (the rest are on the mesh's boundary).
    pub interface_faces: u64,
    pub build_ms: f64,
    /// The hidden tets' bits and the visible part's boundary BVH.
    pub bytes: u64,
}

impl EmptySpace {
    /// The visible part of `mesh` under `table` with `isos` drawn, or None where `mode` asks for no
    /// skipping or too few tets are hidden.
    pub fn build(mesh: &TetMesh, field: &Field, adjacency: &FaceAdjacency, table: &PreintegrationTable, isos: &[IsoLayer], mode: EmptySpaceMode) -> Option<EmptySpace> {
        let start = Instant::now();
        let (hidden, count) = worth_skipping(mesh, field, table, isos, mode)?;
        let boundary = visible_boundary(adjacency, &hidden);
        let interface = boundary.iter().filter(|&&f| adjacency.neighbors()[f as usize] != BOUNDARY).count();
        if mode == EmptySpaceMode::Auto && (count as f64) < AUTO_MIN_DEPTH * interface as f64 {
            return None;
        }
        let bvh = BoundaryBvh::over(mesh, &boundary);
        let hidden = HiddenTets::of(&hidden);
        let bytes = (hidden.memory_bytes() + bvh.memory_bytes()) as u64;
        let stats = EmptySpaceStats { hidden_tets: count as u64, faces: bvh.faces.len() as u64, interface_faces: interface as u64, build_ms: start.elapsed().as_secs_f64() * 1e3, bytes };
        Some(EmptySpace { hidden, bvh, stats })
    }

    /// `adjacency` with every link into a hidden tet, and every link of one, made a boundary: the
    /// visible part's links, as the GPU's cells hold them (built for the upload, not kept).
    pub fn visible_links(&self, adjacency: &FaceAdjacency) -> Vec<u32> {
        let hidden = |tet: usize| self.hidden.contains(tet);
        adjacency.neighbors().par_iter().enumerate().map(|(face, &next)| if links_visible(face, next, hidden) { next } else { BOUNDARY }).collect()
    }
}

impl HiddenTets {
    /// The tets projection leaves out (`Projector::with_empty_space`), as `mode` says, with what
    /// finding them took (no boundary faces: projection needs no entries).
    pub fn build(mesh: &TetMesh, field: &Field, table: &PreintegrationTable, isos: &[IsoLayer], mode: EmptySpaceMode) -> Option<(HiddenTets, EmptySpaceStats)> {
        let start = Instant::now();
        let (hidden, count) = worth_skipping(mesh, field, table, isos, mode)?;
        let hidden = HiddenTets::of(&hidden);
        let stats = EmptySpaceStats { hidden_tets: count as u64, faces: 0, interface_faces: 0, build_ms: start.elapsed().as_secs_f64() * 1e3, bytes: hidden.memory_bytes() as u64 };
        Some((hidden, stats))
    }

    /// The bits as 32-bit words (little-endian: bit `t % 32` of word `t / 32` is tet t's), as the
    /// GPU's binning reads them.
    pub fn words(&self) -> &[u32] {
        bytemuck::cast_slice(&self.0)
    }
}

/// `hidden_tets` and how many are hidden, where `mode` asks for skipping and enough are hidden for it.
fn worth_skipping(mesh: &TetMesh, field: &Field, table: &PreintegrationTable, isos: &[IsoLayer], mode: EmptySpaceMode) -> Option<(Vec<bool>, usize)> {
    if mode == EmptySpaceMode::Off || mesh.tet_count() == 0 {
        return None;
    }
    let hidden = hidden_tets(mesh, field, table, isos);
    let count = hidden.iter().filter(|&&h| h).count();
    let least = match mode {
        EmptySpaceMode::Auto => (AUTO_MIN_HIDDEN * mesh.tet_count() as f64).max(1.0) as usize,
        _ => 1,
    };
    (count >= least).then_some((hidden, count))
}

/// Which tets `table` makes transparent and no isosurface crosses.
pub fn hidden_tets(mesh: &TetMesh, field: &Field, table: &PreintegrationTable, isos: &[IsoLayer]) -> Vec<bool> {
    let clear = ClearIntervals::of(table);
    let isos: Vec<f32> = if field.association == Association::Point { isos.iter().map(|i| i.value as f32).collect() } else { Vec::new() };
    let values = &field.values;
    (0..mesh.tet_count())
        .into_par_iter()
        .map(|t| {
            let (lo, hi) = match field.association {
                Association::Cell => (values[t], values[t]),
                Association::Point => mesh.tets()[t].iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| (lo.min(values[v as usize]), hi.max(values[v as usize]))),
            };
            // Widened by one f32 step: a segment's end, a weighted mean of the corners, may round
            // just outside them. NaN is never hidden (every comparison fails).
            let (lo, hi) = (lo.next_down(), hi.next_up());
            lo <= hi && clear.covers(table, lo, hi) && !isos.iter().any(|&v| v >= lo && v <= hi)
        })
        .collect()
}

/// Which of the table's entries have zero optical depth at every length: each node's own entry
/// (front and back on it), and for each interval between two nodes whether every entry with both
/// ends on them is, as a running count of the intervals that are not. A span of intervals is clear
/// when the count does not grow across it.
struct ClearIntervals {
    zero_node: Vec<bool>,
    not_clear_before: Vec<u32>,
}

impl ClearIntervals {
    fn of(table: &PreintegrationTable) -> ClearIntervals {
        let (n, nl) = (table.header.n_scalar as usize, table.header.n_length as usize);
        let zero = |front: usize, back: usize| table.data[(front * n + back) * nl..][..nl].iter().all(|e| e[3] == 0.0);
        let zero_node: Vec<bool> = (0..n).map(|k| zero(k, k)).collect();
        let mut not_clear_before = Vec::with_capacity(n);
        let mut count = 0;
        not_clear_before.push(0);
        for k in 0..n - 1 {
            let clear = zero_node[k] && zero(k, k + 1) && zero(k + 1, k) && zero_node[k + 1];
            count += (!clear) as u32;
            not_clear_before.push(count);
        }
        ClearIntervals { zero_node, not_clear_before }
    }

    /// Whether every segment with both ends in [lo, hi] reads only clear entries: those of the nodes
    /// from the one below `lo` to the one above `hi`. A value outside the axis reads its end node
    /// alone (the other corner's weight is exactly 0), so a span below a narrowed range where the
    /// transfer function starts transparent is clear. The optical depth of a segment is its length
    /// times the mean extinction over its scalar span, so an entry between two nodes is zero exactly
    /// when every interval between them is.
    fn covers(&self, table: &PreintegrationTable, lo: f32, hi: f32) -> bool {
        let nodes = table.axis.nodes();
        let last = nodes.len() - 1;
        // The nodes a value's lookup weighs: one at or beyond either end, else its interval's two.
        let read = |s: f32| match s {
            s if s <= nodes[0] => (0, 0),
            s if s >= nodes[last] => (last, last),
            s => {
                let k = table.axis.coordinate(s).0;
                (k, k + 1)
            }
        };
        let (first, end) = (read(lo).0, read(hi).1);
        self.zero_node[first] && self.not_clear_before[end] == self.not_clear_before[first]
    }
}

/// The visible part's boundary: the visible tets' faces (as `4 * tet + face`, in order) that lead
/// to the mesh's boundary or a hidden tet.
fn visible_boundary(adjacency: &FaceAdjacency, hidden: &[bool]) -> Vec<u32> {
    let (neighbors, hidden) = (adjacency.neighbors(), |tet: usize| hidden[tet]);
    (0..neighbors.len() as u32).into_par_iter().filter(|&f| !hidden((f / 4) as usize) && !links_visible(f as usize, neighbors[f as usize], hidden)).collect()
}

/// Whether face `face` (`4 * tet + face`) of the mesh, leading to `next`, joins two visible tets:
/// a link of the visible part. Both the walk's boundary (`visible_boundary`) and the GPU's cells
/// (`EmptySpace::visible_links`) follow it.
fn links_visible(face: usize, next: u32, hidden: impl Fn(usize) -> bool) -> bool {
    next != BOUNDARY && !hidden(face / 4) && !hidden((next / 4) as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{structured_grid, GridSplit};
    use crate::optics::preintegration::TableSize;
    use crate::optics::TransferFunction;

    #[test]
    fn a_tet_is_hidden_exactly_when_its_span_is_transparent_and_holds_no_isosurface() {
        // The field runs from 0 to 1 along x; the transfer function is transparent below 0.5.
        let mesh = structured_grid([8, 2, 2], GridSplit::Five, |p| ((p.x + 1.0) / 2.0) as f32);
        let tf = TransferFunction::new(&[(0.0, [1.0; 3]), (1.0, [1.0; 3])], &[(0.0, 0.0), (0.5, 0.0), (1.0, 0.8)], 1.0).unwrap();
        let table = PreintegrationTable::build(&tf, (0.0, 1.0), 1.0, TableSize { scalar: 32, length: 8 }).unwrap();
        let field = mesh.field("f").unwrap();
        let hidden = hidden_tets(&mesh, field, &table, &[]);
        for (t, &h) in hidden.iter().enumerate() {
            let hi = mesh.tets()[t].iter().map(|&v| field.values[v as usize]).fold(f32::NEG_INFINITY, f32::max);
            // The grid's cells end on multiples of 1/8: a tet reaching 0.5 touches the opaque part.
            assert_eq!(h, hi < 0.5, "tet {t} reaching {hi}");
        }
        assert!(hidden.iter().any(|&h| h) && !hidden.iter().all(|&h| h));
        // An isosurface at 0.25 keeps the tets it crosses.
        let iso = IsoLayer { value: 0.25, color: [1.0; 3], opacity: 1.0 };
        let with_iso = hidden_tets(&mesh, field, &table, &[iso]);
        for (t, (&a, &b)) in hidden.iter().zip(&with_iso).enumerate() {
            let (lo, hi) = mesh.tets()[t].iter().map(|&v| field.values[v as usize]).fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
            assert_eq!(b, a && !(lo <= 0.25 && 0.25 <= hi), "tet {t}");
        }
    }

    #[test]
    fn the_visible_part_links_only_visible_tets_and_its_boundary_is_where_they_end() {
        let mesh = structured_grid([6, 3, 3], GridSplit::Five, |p| p.x as f32);
        let adjacency = FaceAdjacency::build(&mesh).unwrap();
        let hidden: Vec<bool> = (0..mesh.tet_count()).map(|t| t % 3 == 0).collect();
        let bits = HiddenTets::of(&hidden);
        assert!((0..mesh.tet_count()).all(|t| bits.contains(t) == hidden[t]));
        let part = EmptySpace { bvh: BoundaryBvh::over(&mesh, &visible_boundary(&adjacency, &hidden)), hidden: bits, stats: EmptySpaceStats::default() };
        let links = part.visible_links(&adjacency);
        for face in 0..4 * mesh.tet_count() {
            let next = links[face];
            if next != BOUNDARY {
                assert!(!hidden[face / 4] && !hidden[(next / 4) as usize]);
                assert_eq!(next, adjacency.neighbors()[face]);
            }
            let listed = part.bvh.faces.contains(&(face as u32));
            assert_eq!(listed, next == BOUNDARY && !hidden[face / 4], "face {face}");
        }
    }
}
