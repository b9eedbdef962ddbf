//! The cell-to-cell walk of one ray: enter at a boundary face, leave each tet through the face the
//! Plücker signs pick, integrate the segment, continue in the neighbour; after a boundary face, look for
//! the next entry (non-convex meshes). Flat arrays, no recursion, no allocation.

// Index loops over the 4 corners and faces mirror the shader this walk will twin.
#![allow(clippy::needless_range_loop)]

use super::bvh::{entry_near, BoundaryBvh, Entry};
use super::plucker::{Projected, RayFrame};
use crate::mesh::adjacency::BOUNDARY;
use crate::mesh::convexity::ConvexBoundary;
use crate::mesh::split::TET_FACES;
use crate::mesh::{Association, FaceAdjacency, TetMesh};
use crate::optics::iso_layer::composite_segment;
use crate::optics::segment::{composite, Rgba};
pub use crate::optics::{Integrator, IsoLayer};
use glam::Vec3;

/// Everything the walk reads, built once per mesh and field.
pub struct Walker<'a> {
    pub mesh: &'a TetMesh,
    pub adjacency: &'a FaceAdjacency,
    pub bvh: &'a BoundaryBvh,
    pub values: &'a [f32],
    pub association: Association,
    /// Slack for finding the re-entry face at the exit point of a concave edge (1e-9 of the diagonal):
    /// used only to search the boundary, never inside the walk.
    pub reentry_slack: f64,
    /// Present when the mesh is convex (`mesh::convexity`): a ray that leaves it is done, with no
    /// re-entry search, and its entry is first looked for next to the previous ray's. (Rounded
    /// projections can fold the boundary by a rounding-level amount where the ray grazes the
    /// silhouette; a second entry there would add a segment of rounding-level length, nothing visible.)
    pub convex: Option<&'a ConvexBoundary>,
    /// Isosurfaces to draw (point fields only).
    pub isos: &'a [IsoLayer],
}

#[derive(Debug, Clone, Copy, Default)]
pub struct RayResult {
    pub rgba: Rgba,
    pub steps: u32,
    /// A tet where no face qualified as the exit (rounding made the edge signs inconsistent): the walk
    /// took the least-violated face and may have left the ray's true path.
    pub lost: bool,
    /// Hit the step cap.
    pub stuck: bool,
}

/// Where a ray starts: outside the mesh, or inside tet `tet` at its origin with these corner weights.
#[derive(Debug, Clone, Copy)]
pub enum Start {
    Outside,
    Inside { tet: u32, weights: [f64; 4] },
}

const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
/// `EDGE_INDEX[i][j]`: the position of edge {i, j} in `EDGES`.
const EDGE_INDEX: [[usize; 4]; 4] = [[0, 0, 1, 2], [0, 0, 3, 4], [1, 3, 0, 5], [2, 4, 5, 0]];

/// Face k's three edges (y, z), (z, x), (x, y) for `TET_FACES[k]` = (x, y, z): their positions in
/// `EDGES`, and which run against the i < j order of `EDGES` (their product is then negated).
struct FaceEdges {
    edge: [usize; 3],
    against: [bool; 3],
    /// Bit n set for each of the face's edges n ...
    mask: u8,
    /// ... and for those of them taken against the `EDGES` order.
    flip: u8,
}

const FACE_EDGES: [FaceEdges; 4] = [face_edges(0), face_edges(1), face_edges(2), face_edges(3)];

const fn face_edges(k: usize) -> FaceEdges {
    let [x, y, z] = TET_FACES[k];
    let pairs = [(y, z), (z, x), (x, y)];
    let mut f = FaceEdges { edge: [0; 3], against: [false; 3], mask: 0, flip: 0 };
    let mut m = 0;
    while m < 3 {
        let (a, b) = pairs[m];
        f.edge[m] = EDGE_INDEX[a][b];
        f.against[m] = a > b;
        f.mask |= 1 << f.edge[m];
        if a > b {
            f.flip |= 1 << f.edge[m];
        }
        m += 1;
    }
    f
}

/// The tet the walk is in: its vertices' global indices, projections into the ray frame and values.
#[derive(Clone, Copy)]
struct Cell {
    tet: usize,
    ids: [u32; 4],
    proj: [Projected; 4],
    values: [f64; 4],
}

impl Walker<'_> {
    fn vertex(&self, ray: &RayFrame, v: u32) -> (Projected, f64) {
        let p = Vec3::from_array(self.mesh.positions()[v as usize]).as_dvec3();
        let value = match self.association {
            Association::Point => self.values[v as usize] as f64,
            Association::Cell => 0.0,
        };
        (ray.project(p), value)
    }

    fn cell(&self, ray: &RayFrame, tet: usize) -> Cell {
        let ids = self.mesh.tets()[tet];
        let mut c = Cell { tet, ids, proj: [Projected::default(); 4], values: [0.0; 4] };
        for k in 0..4 {
            (c.proj[k], c.values[k]) = self.vertex(ray, ids[k]);
        }
        c
    }

    /// Enter `tet` through `face` from `prev`: three vertices are shared, only the fourth is projected.
    fn next_cell(&self, ray: &RayFrame, prev: &Cell, tet: usize, face: usize) -> Cell {
        let ids = self.mesh.tets()[tet];
        let mut c = Cell { tet, ids, proj: [Projected::default(); 4], values: [0.0; 4] };
        for k in 0..4 {
            if k == face {
                (c.proj[k], c.values[k]) = self.vertex(ray, ids[k]);
                continue;
            }
            let mut j = 0;
            while prev.ids[j] != ids[k] {
                j += 1;
            }
            (c.proj[k], c.values[k]) = (prev.proj[j], prev.values[j]);
        }
        c
    }

    fn scalar(&self, c: &Cell, local: [usize; 3], w: [f64; 3]) -> f64 {
        match self.association {
            Association::Cell => self.values[c.tet] as f64,
            Association::Point => w[0] * c.values[local[0]] + w[1] * c.values[local[1]] + w[2] * c.values[local[2]],
        }
    }

    /// Where the ray next enters the mesh. For a convex mesh `hint` holds the boundary face (its position
    /// in the adjacency's list) the previous ray entered through, or `NO_HINT`, and is updated.
    fn entry(&self, ray: &RayFrame, t_min: f64, after: (f64, u32), hint: &mut u32) -> Option<Entry> {
        let Some(boundary) = self.convex else {
            return self.bvh.first_entry(self.mesh, ray, t_min, after, false);
        };
        let faces = self.adjacency.boundary_faces();
        if let Some((e, i)) = entry_near(self.mesh, boundary, faces, ray, *hint, t_min) {
            *hint = i;
            return Some(e);
        }
        let e = self.bvh.first_entry(self.mesh, ray, t_min, after, true)?;
        *hint = faces.binary_search(&e.tet_face).map_or(NO_HINT, |i| i as u32);
        Some(e)
    }

    /// Walk one ray; stop at `max_alpha` accumulated opacity or `max_steps` tets. `hint`: see `entry`
    /// (one per run of neighbouring rays).
    #[allow(clippy::too_many_arguments)]
    pub fn cast(&self, ray: &RayFrame, start: Start, integrator: Integrator, max_alpha: f64, max_steps: u32, hint: &mut u32) -> RayResult {
        let mut r = RayResult::default();
        // (cell, entry face or 4 for "starts inside", entry depth, entry scalar)
        let mut state = match start {
            Start::Inside { tet, weights } => {
                let c = self.cell(ray, tet as usize);
                let s = match self.association {
                    Association::Cell => self.values[tet as usize] as f64,
                    Association::Point => (0..4).map(|k| weights[k] * c.values[k]).sum(),
                };
                Some((c, 4usize, 0.0f64, s))
            }
            Start::Outside => None,
        };
        let mut t_min = 0.0;
        let mut last_entry = (f64::NEG_INFINITY, 0u32);
        // Without isosurfaces, segments wait in a short queue and are looked up a few steps behind the
        // walk, so the table lookups (long dependent chains) overlap with the walk's own work. Compositing
        // still stops at the same segment: the picture is the same, the walk may run LAG - 1 steps on.
        let queued = self.isos.is_empty() || self.association == Association::Cell;
        let mut queue = [(0.0f64, 0.0f64, 0.0f64); LAG];
        let mut waiting = 0;
        loop {
            let (mut cell, mut face, mut t_in, mut s_in) = match state.take() {
                Some(s) => s,
                None => match self.entry(ray, t_min, last_entry, hint) {
                    None => {
                        drain(&mut r, integrator, &queue[..waiting], max_alpha);
                        return r;
                    }
                    Some(e) => {
                        last_entry = (e.t, e.tet_face);
                        let (tet, face) = ((e.tet_face / 4) as usize, (e.tet_face % 4) as usize);
                        let c = self.cell(ray, tet);
                        let s = self.scalar(&c, TET_FACES[face], e.weights);
                        (c, face, e.t, s)
                    }
                },
            };
            loop {
                if r.steps >= max_steps {
                    r.stuck = true;
                    drain(&mut r, integrator, &queue[..waiting], max_alpha);
                    return r;
                }
                r.steps += 1;
                // The six edge products, each once (EDGES[n] = (i, j) with i < j): values, and the
                // resolved signs as bits. The ray leaves through the face whose three edges, each
                // taken in the face's outward order, are all positive.
                let (mut value, mut positive) = ([0.0f64; 6], 0u8);
                for (n, &(i, j)) in EDGES.iter().enumerate() {
                    let side = ray.side(cell.ids[i], cell.proj[i], cell.ids[j], cell.proj[j]);
                    value[n] = side.value;
                    positive |= (side.positive as u8) << n;
                }
                let oriented = |k: usize| -> [f64; 3] {
                    let f = &FACE_EDGES[k];
                    [0, 1, 2].map(|m| if f.against[m] { -value[f.edge[m]] } else { value[f.edge[m]] })
                };
                let exits = |k: usize| (positive ^ FACE_EDGES[k].flip) & FACE_EDGES[k].mask == FACE_EDGES[k].mask;
                let k = match (0..4).find(|&k| k != face && exits(k)) {
                    Some(k) => k,
                    None => {
                        // No face qualified (rounding made the signs inconsistent): take the
                        // least-violated one.
                        r.lost = true;
                        let worst = |k: usize| oriented(k).into_iter().fold(f64::INFINITY, f64::min);
                        let mut least = (usize::MAX, f64::NEG_INFINITY);
                        for k in (0..4).filter(|&k| k != face) {
                            if least.0 == usize::MAX || worst(k) > least.1 {
                                least = (k, worst(k));
                            }
                        }
                        least.0
                    }
                };
                let w = oriented(k).map(|v| v.max(0.0));
                let local = TET_FACES[k];
                let sum = w[0] + w[1] + w[2];
                let w = if sum > 0.0 { w.map(|x| x / sum) } else { [1.0 / 3.0; 3] };
                let t_out = (w[0] * cell.proj[local[0]].z + w[1] * cell.proj[local[1]].z + w[2] * cell.proj[local[2]].z).max(t_in);
                let s_out = self.scalar(&cell, local, w);
                if queued {
                    queue[waiting] = (s_in, s_out, t_out - t_in);
                    waiting += 1;
                    if waiting == LAG {
                        if drain(&mut r, integrator, &queue, max_alpha) {
                            return r;
                        }
                        waiting = 0;
                    }
                } else if composite_segment(&mut r.rgba, integrator, self.isos, s_in, s_out, t_out - t_in, || headlight_cos(&cell), max_alpha) {
                    // Isosurfaces on a point field: each segment composites at once, with its crossings.
                    return r;
                }
                let next = self.adjacency.neighbor(cell.tet, k);
                if next == BOUNDARY {
                    if self.convex.is_some() {
                        drain(&mut r, integrator, &queue[..waiting], max_alpha);
                        return r;
                    }
                    t_min = t_out - self.reentry_slack;
                    break;
                }
                let (tet, f) = ((next / 4) as usize, (next % 4) as usize);
                cell = self.next_cell(ray, &cell, tet, f);
                (face, t_in, s_in) = (f, t_out, s_out);
            }
        }
    }
}

/// No entry face known yet (see `Walker::entry`).
pub const NO_HINT: u32 = u32::MAX;

/// Segments a ray may walk ahead of its compositing.
const LAG: usize = 4;

/// Composite queued segments (s_in, s_out, length) front to back; true once opaque enough to stop
/// (the rest of the queue is dropped, as if the walk had stopped there).
fn drain(r: &mut RayResult, integrator: Integrator, queue: &[(f64, f64, f64)], max_alpha: f64) -> bool {
    for &(s0, s1, length) in queue {
        composite(&mut r.rgba, integrator.segment(s0, s1, length));
        if r.rgba[3] >= max_alpha {
            return true;
        }
    }
    false
}

/// |cos| between the tet's field gradient and the ray, computed in the ray frame (the ray is +z).
fn headlight_cos(cell: &Cell) -> f64 {
    let p = cell.proj.map(|q| glam::DVec3::new(q.x, q.y, q.z));
    let g = crate::iso::marching_tets::tet_gradient(p, cell.values.map(|v| v as f32));
    if g.length_squared() > 0.0 {
        (g.z / g.length()).abs()
    } else {
        1.0
    }
}
