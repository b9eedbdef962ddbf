//! Conforming split of hexahedra, wedges, pyramids and pentagonal and hexagonal prisms into tets.
//!
//! Every quadrilateral face is cut along the diagonal through its smallest *global* vertex index, so the
//! two cells sharing a face always cut it the same way and the tet mesh has no cracks (Dompierre et al.,
//! "How to subdivide pyramids, prisms and hexahedra into tetrahedra", 1999). For each pattern of face
//! diagonals, the tets are found once, by an exact search over the reference cell's corners: a set of
//! positively oriented tets whose faces pair up inside the cell, cover each cut boundary triangle once and
//! whose volumes sum to the cell's. The rule guarantees a pattern with a solution needing no extra
//! (Steiner) point; the table is built for every pattern the rule can produce and a test checks them all.
//!
//! Pentagonal and hexagonal prisms (`split_prism`) have no such guarantee (their caps alone have 5 or
//! 14 triangulations), so they get one extra point at their centroid: every face is triangulated by
//! the same rule as above (quads through the smallest global index, the polygon caps fanned from
//! their smallest global index), and each triangle is joined to the centroid. Neighbours still agree
//! on every shared face, whatever their shape.

use super::cell_type::Shape;
use std::collections::{HashMap, HashSet};
use std::sync::OnceLock;

type Tri = [u8; 3];

struct RefCell {
    coords: &'static [[i64; 3]],
    /// Quadrilateral faces, corners in cyclic order.
    quads: &'static [[u8; 4]],
    tris: &'static [[u8; 3]],
}

const HEX: RefCell = RefCell {
    coords: &[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
    quads: &[[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]],
    tris: &[],
};
const WEDGE: RefCell = RefCell {
    coords: &[[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1]],
    quads: &[[0, 1, 4, 3], [1, 2, 5, 4], [2, 0, 3, 5]],
    tris: &[[0, 1, 2], [3, 4, 5]],
};
const PYRAMID: RefCell = RefCell {
    coords: &[[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0], [1, 1, 2]],
    quads: &[[0, 1, 2, 3]],
    tris: &[[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
};
/// VTK voxel node `VOXEL_TO_HEX[i]` is hexahedron node `i`.
pub const VOXEL_TO_HEX: [usize; 8] = [0, 1, 3, 2, 4, 5, 7, 6];

/// Outward faces of a positively oriented tet: face `f` is opposite vertex `f`.
pub const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

fn reference(shape: Shape) -> &'static RefCell {
    match shape {
        Shape::Hex | Shape::Voxel => &HEX,
        Shape::Wedge => &WEDGE,
        Shape::Pyramid => &PYRAMID,
        Shape::Tet | Shape::PentagonalPrism | Shape::HexagonalPrism => unreachable!("not split by table"),
    }
}

/// Bit `q` set: quad `q` is cut along its second diagonal (corners 1-3) rather than its first (0-2).
/// A repeated global index (a collapsed cell) is ordered by corner number, one order for every quad,
/// so the pattern is one a permutation of distinct indices gives and the table has it.
fn diagonal_pattern<T: Ord + Copy>(cell: &RefCell, ids: &[T]) -> usize {
    let mut pattern = 0;
    for (q, quad) in cell.quads.iter().enumerate() {
        let smallest = (0..4).min_by_key(|&k| (ids[quad[k] as usize], quad[k])).unwrap();
        if smallest % 2 == 1 {
            pattern |= 1 << q;
        }
    }
    pattern
}

/// Six times the signed volume of tet `t` of the reference cell.
fn orient(c: &[[i64; 3]], t: [u8; 4]) -> i64 {
    let a = c[t[0] as usize];
    let edge = |i: u8| std::array::from_fn::<i64, 3, _>(|k| c[i as usize][k] - a[k]);
    det(edge(t[1]), edge(t[2]), edge(t[3]))
}

/// Rotate an oriented triangle so its smallest vertex comes first (orientation kept).
fn canonical(t: Tri) -> Tri {
    let k = (0..3).min_by_key(|&k| t[k]).unwrap();
    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
}

/// A triangle's vertex set, ignoring orientation: the reference cell lists its faces unoriented.
fn unoriented(mut t: Tri) -> Tri {
    t.sort_unstable();
    t
}

fn reversed(t: Tri) -> Tri {
    canonical([t[0], t[2], t[1]])
}

fn outward_faces(t: [u8; 4]) -> [Tri; 4] {
    TET_FACES.map(|f| canonical([t[f[0]], t[f[1]], t[f[2]]]))
}

struct Search<'a> {
    coords: &'a [[i64; 3]],
    boundary: HashSet<Tri>,
    candidates: Vec<([u8; 4], i64)>,
    target: i64,
}

#[derive(Clone, Default)]
struct State {
    tets: Vec<[u8; 4]>,
    covered: HashSet<Tri>,
    open: HashSet<Tri>,
    closed: HashSet<Tri>,
    volume: i64,
}

impl Search<'_> {
    fn new(cell: &RefCell, pattern: usize) -> Search<'_> {
        let mut boundary = HashSet::new();
        for (q, &[a, b, c, d]) in cell.quads.iter().enumerate() {
            let halves = if pattern >> q & 1 == 0 { [[a, b, c], [a, c, d]] } else { [[a, b, d], [b, c, d]] };
            boundary.extend(halves.map(unoriented));
        }
        boundary.extend(cell.tris.iter().map(|&t| unoriented(t)));
        // Any face whose corners all lie on one face of the cell must be one of the cut triangles.
        let faces: Vec<Vec<u8>> =
            cell.quads.iter().map(|q| q.to_vec()).chain(cell.tris.iter().map(|t| t.to_vec())).collect();
        let on_boundary = |t: &Tri| faces.iter().any(|f| t.iter().all(|v| f.contains(v)));
        let n = cell.coords.len() as u8;
        let mut candidates = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                for c in b + 1..n {
                    for d in c + 1..n {
                        let mut t = [a, b, c, d];
                        let mut vol = orient(cell.coords, t);
                        if vol == 0 {
                            continue;
                        }
                        if vol < 0 {
                            t.swap(2, 3);
                            vol = -vol;
                        }
                        if outward_faces(t).iter().all(|f| !on_boundary(f) || boundary.contains(&unoriented(*f))) {
                            candidates.push((t, vol));
                        }
                    }
                }
            }
        }
        Search { coords: cell.coords, boundary, candidates, target: volume_of(cell) }
    }

    fn solve(&self) -> Option<Vec<[u8; 4]>> {
        (1..=8).find_map(|limit| self.extend(State::default(), limit))
    }

    fn extend(&self, state: State, limit: usize) -> Option<Vec<[u8; 4]>> {
        let complete = state.covered.len() == self.boundary.len() && state.open.is_empty();
        if complete {
            return (state.volume == self.target).then_some(state.tets);
        }
        if state.tets.len() == limit {
            return None;
        }
        // Fill the first uncovered boundary triangle, else close the first open inner face.
        let mut wanted: Vec<Tri> = self.boundary.difference(&state.covered).copied().collect();
        wanted.sort();
        let need = match wanted.first() {
            Some(&t) => t,
            None => {
                let mut open: Vec<Tri> = state.open.iter().map(|&f| reversed(f)).collect();
                open.sort();
                open[0]
            }
        };
        let filling_boundary = !wanted.is_empty();
        for &(tet, vol) in &self.candidates {
            let faces = outward_faces(tet);
            let fits = if filling_boundary { faces.iter().any(|&f| unoriented(f) == need) } else { faces.contains(&need) };
            if !fits || state.volume + vol > self.target {
                continue;
            }
            if let Some(next) = self.add(&state, tet, vol) {
                if let Some(found) = self.extend(next, limit) {
                    return Some(found);
                }
            }
        }
        None
    }

    fn add(&self, state: &State, tet: [u8; 4], vol: i64) -> Option<State> {
        let mut s = state.clone();
        for f in outward_faces(tet) {
            if self.boundary.contains(&unoriented(f)) {
                if !s.covered.insert(unoriented(f)) {
                    return None;
                }
            } else if s.open.remove(&reversed(f)) {
                s.closed.insert(f);
            } else if s.open.contains(&f) || s.closed.contains(&f) || s.closed.contains(&reversed(f)) {
                return None;
            } else {
                s.open.insert(f);
            }
        }
        s.tets.push(tet);
        s.volume += vol;
        debug_assert!(orient(self.coords, tet) > 0);
        Some(s)
    }
}

/// Six times the cell's volume (the unit of `orient`): the boundary triangles fanned to the centroid.
/// Coordinates are scaled by the corner count so the centroid is an integer point; all cells are convex.
fn volume_of(cell: &RefCell) -> i64 {
    let c = cell.coords;
    let n = c.len() as i64;
    let centroid: [i64; 3] = std::array::from_fn(|k| c.iter().map(|p| p[k]).sum());
    let scaled = |i: u8| std::array::from_fn::<i64, 3, _>(|k| c[i as usize][k] * n - centroid[k]);
    let mut tris: Vec<[u8; 3]> = cell.tris.to_vec();
    for &[a, b, cc, d] in cell.quads {
        tris.extend([[a, b, cc], [a, cc, d]]);
    }
    let total: i64 = tris.iter().map(|t| det(scaled(t[0]), scaled(t[1]), scaled(t[2])).abs()).sum();
    total / (n * n * n)
}

fn det(u: [i64; 3], v: [i64; 3], w: [i64; 3]) -> i64 {
    u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])
}

/// The tets of every diagonal pattern the smallest-index rule can produce, per shape.
struct SplitTables {
    hex: HashMap<usize, Vec<[u8; 4]>>,
    wedge: HashMap<usize, Vec<[u8; 4]>>,
    pyramid: HashMap<usize, Vec<[u8; 4]>>,
}

fn reachable_patterns(cell: &RefCell) -> HashSet<usize> {
    // Every ordering of the corners' global indices, as a permutation of 0..n.
    let n = cell.coords.len();
    let mut perm: Vec<usize> = (0..n).collect();
    let mut out = HashSet::new();
    heap_permutations(&mut perm, n, &mut |p| {
        out.insert(diagonal_pattern(cell, p));
    });
    out
}

fn heap_permutations(a: &mut Vec<usize>, k: usize, visit: &mut impl FnMut(&[usize])) {
    if k <= 1 {
        visit(a);
        return;
    }
    for i in 0..k {
        heap_permutations(a, k - 1, visit);
        let j = if k.is_multiple_of(2) { i } else { 0 };
        a.swap(j, k - 1);
    }
}

fn table_for(cell: &RefCell) -> HashMap<usize, Vec<[u8; 4]>> {
    reachable_patterns(cell)
        .into_iter()
        .map(|p| {
            let tets = Search::new(cell, p).solve().unwrap_or_else(|| panic!("no Steiner-free split for pattern {p}"));
            (p, tets)
        })
        .collect()
}

fn tables() -> &'static SplitTables {
    static TABLES: OnceLock<SplitTables> = OnceLock::new();
    TABLES.get_or_init(|| SplitTables { hex: table_for(&HEX), wedge: table_for(&WEDGE), pyramid: table_for(&PYRAMID) })
}

/// Split one cell, given its corner nodes' global indices in VTK order, appending tets to `out`.
/// Tets are positively oriented for a cell of the reference shape; `build` re-checks real geometry.
pub fn split_cell(shape: Shape, corners: &[u32], out: &mut Vec<[u32; 4]>) {
    let hex_order;
    let corners = if shape == Shape::Voxel {
        hex_order = VOXEL_TO_HEX.map(|i| corners[i]);
        &hex_order[..]
    } else {
        corners
    };
    let t = tables();
    let table = match shape {
        Shape::Tet => {
            out.push([corners[0], corners[1], corners[2], corners[3]]);
            return;
        }
        Shape::PentagonalPrism | Shape::HexagonalPrism => unreachable!("prisms need a centroid: split_prism"),
        Shape::Hex | Shape::Voxel => &t.hex,
        Shape::Wedge => &t.wedge,
        Shape::Pyramid => &t.pyramid,
    };
    let pattern = diagonal_pattern(reference(shape), corners);
    for local in &table[&pattern] {
        out.push(local.map(|i| corners[i as usize]));
    }
}

/// Split an n-gonal prism (corners 0..n one cap, n..2n the other, i + n opposite i; n = 5 or 6) around
/// its centroid, the point with global index `centroid`: every face triangle joined to it, the quads cut
/// through their smallest global index and the caps fanned from theirs. Orientation is left to `build`.
pub fn split_prism(corners: &[u32], centroid: u32, out: &mut Vec<[u32; 4]>) {
    let n = corners.len() / 2;
    let mut tri = |a: u32, b: u32, c: u32| out.push([a, b, c, centroid]);
    for cap in [&corners[..n], &corners[n..]] {
        let apex = (0..n).min_by_key(|&k| cap[k]).expect("a cap has corners");
        for k in 1..n - 1 {
            tri(cap[apex], cap[(apex + k) % n], cap[(apex + k + 1) % n]);
        }
    }
    for i in 0..n {
        let j = (i + 1) % n;
        let quad = [corners[i], corners[j], corners[j + n], corners[i + n]];
        let smallest = (0..4).min_by_key(|&k| (quad[k], k)).expect("four corners");
        let [a, b, c, d] = quad;
        if smallest % 2 == 0 {
            tri(a, b, c);
            tri(a, c, d);
        } else {
            tri(a, b, d);
            tri(b, c, d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collapsed_cells_with_repeated_indices_have_a_split() {
        // Every assignment of four index values to the corners (repeats: collapsed cells, as a fuzzed
        // Exodus file had) picks a pattern the table holds.
        for (shape, corners) in [(Shape::Hex, 8u32), (Shape::Wedge, 6), (Shape::Pyramid, 5)] {
            for code in 0..4u32.pow(corners) {
                let ids: Vec<u32> = (0..corners).map(|k| (code / 4u32.pow(k)) % 4).collect();
                let mut out = Vec::new();
                split_cell(shape, &ids, &mut out);
                assert!(!out.is_empty(), "{shape:?} {ids:?}");
            }
        }
    }

    #[test]
    fn every_reachable_pattern_has_a_split_with_the_cells_volume() {
        for (cell, name, min_tets, max_tets) in [(&HEX, "hex", 5, 6), (&WEDGE, "wedge", 3, 3), (&PYRAMID, "pyramid", 2, 2)] {
            let table = table_for(cell);
            assert!(!table.is_empty(), "{name}");
            for (pattern, tets) in &table {
                let total: i64 = tets.iter().map(|&t| orient(cell.coords, t)).sum();
                assert_eq!(total, volume_of(cell), "{name} pattern {pattern}");
                assert!(tets.iter().all(|&t| orient(cell.coords, t) > 0), "{name} pattern {pattern}");
                assert!((min_tets..=max_tets).contains(&tets.len()), "{name} pattern {pattern}: {} tets", tets.len());
            }
        }
        // Of the 2^6 hex patterns the rule reaches only those where some corner touches three diagonals.
        assert!(table_for(&HEX).len() < 64);
        assert_eq!(table_for(&WEDGE).len(), 6, "the two cyclic wedge patterns are unreachable");
    }
}
