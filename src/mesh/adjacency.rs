//! `FaceAdjacency`: for each face of each tet, the tet face on the other side, or `BOUNDARY`.
//!
//! One u32 per tet face (16 bytes per tet): `neighbor(t, f) = 4 * t' + f'`, so a ray leaving tet `t`
//! through face `f` knows both the next tet and which of its faces it enters by. Face `f` is the face
//! opposite vertex `f` (see `split::TET_FACES` for the outward vertex order).
//!
//! Built in O(n) with a counting sort: every face is bucketed by its smallest vertex index (buckets are
//! small, about 4 x tets / points), then matched within its bucket. Both passes run in parallel.

use super::tet_mesh::TetMesh;
use crate::{Error, Result};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

pub const BOUNDARY: u32 = u32::MAX;

#[derive(Debug, Clone)]
pub struct FaceAdjacency {
    neighbors: Vec<u32>,
    boundary_faces: Vec<u32>,
}

/// The face opposite vertex `f` of `t`, as its three vertex indices sorted ascending.
fn sorted_face(t: &[u32; 4], f: usize) -> [u32; 3] {
    let mut v = [0u32; 3];
    let mut k = 0;
    for (i, &x) in t.iter().enumerate() {
        if i != f {
            v[k] = x;
            k += 1;
        }
    }
    v.sort_unstable();
    v
}

/// A face in its bucket: the two larger vertex indices and the tet face it belongs to.
#[derive(Clone, Copy)]
struct Entry {
    b: u32,
    c: u32,
    tet_face: u32,
}

impl FaceAdjacency {
    pub fn build(mesh: &TetMesh) -> Result<FaceAdjacency> {
        let tets = mesh.tets();
        let n_faces = tets.len() * 4;
        if n_faces > BOUNDARY as usize {
            return Err(Error::mesh(format!("{} tets is more than the adjacency's limit of {}", tets.len(), BOUNDARY / 4)));
        }
        let n_points = mesh.point_count();
        // Pass 1: bucket sizes.
        let counts: Vec<AtomicU32> = (0..n_points + 1).map(|_| AtomicU32::new(0)).collect();
        tets.par_iter().for_each(|t| {
            for f in 0..4 {
                counts[sorted_face(t, f)[0] as usize + 1].fetch_add(1, Relaxed);
            }
        });
        let mut starts: Vec<u32> = counts.into_iter().map(AtomicU32::into_inner).collect();
        for i in 1..starts.len() {
            starts[i] += starts[i - 1];
        }
        // Pass 2: scatter each face into its bucket.
        let cursor: Vec<AtomicU32> = starts[..n_points].iter().map(|&s| AtomicU32::new(s)).collect();
        let slots: Vec<AtomicU64Pair> = (0..n_faces).map(|_| AtomicU64Pair::default()).collect();
        tets.par_iter().enumerate().for_each(|(ti, t)| {
            for f in 0..4 {
                let [a, b, c] = sorted_face(t, f);
                let slot = cursor[a as usize].fetch_add(1, Relaxed) as usize;
                slots[slot].store(Entry { b, c, tet_face: (ti * 4 + f) as u32 });
            }
        });
        drop(cursor);
        let mut entries: Vec<Entry> = slots.into_iter().map(AtomicU64Pair::into_inner).collect();
        // Pass 3: match within buckets. Chunks of whole buckets are handed to threads.
        let neighbors: Vec<AtomicU32> = (0..n_faces).map(|_| AtomicU32::new(BOUNDARY)).collect();
        let chunks = bucket_chunks(&starts, &mut entries, rayon::current_num_threads() * 16);
        chunks.into_par_iter().try_for_each(|(first_bucket, slice)| {
            match_buckets(tets, &starts, first_bucket, slice, &neighbors)
        })?;
        let neighbors: Vec<u32> = neighbors.into_iter().map(AtomicU32::into_inner).collect();
        let boundary_faces: Vec<u32> =
            (0..n_faces as u32).into_par_iter().filter(|&i| neighbors[i as usize] == BOUNDARY).collect();
        Ok(FaceAdjacency { neighbors, boundary_faces })
    }

    /// An adjacency from its parts, as `order::MeshOrder::adjacency` renumbers them.
    pub(crate) fn from_parts(neighbors: Vec<u32>, boundary_faces: Vec<u32>) -> FaceAdjacency {
        FaceAdjacency { neighbors, boundary_faces }
    }

    /// The tet face across face `f` of tet `t` (`4 * t' + f'`), or `BOUNDARY`.
    pub fn neighbor(&self, t: usize, f: usize) -> u32 {
        self.neighbors[t * 4 + f]
    }

    /// All neighbours, four per tet, in the layout the GPU reads.
    pub fn neighbors(&self) -> &[u32] {
        &self.neighbors
    }

    /// Boundary faces as `4 * tet + face`.
    pub fn boundary_faces(&self) -> &[u32] {
        &self.boundary_faces
    }

    /// Check the invariants from scratch: every neighbour link is mutual and joins faces with the same
    /// three vertices, and the boundary list holds exactly the unmatched faces. For tests and debugging.
    pub fn verify(&self, mesh: &TetMesh) -> Result<()> {
        let tets = mesh.tets();
        if self.neighbors.len() != 4 * tets.len() {
            return Err(Error::mesh(format!("adjacency: {} faces for a mesh of {} tets", self.neighbors.len(), tets.len())));
        }
        let mut boundary = 0;
        for t in 0..tets.len() {
            boundary += self.check_tet(tets, t)?;
        }
        if boundary != self.boundary_faces.len() {
            return Err(Error::mesh(format!("adjacency: {boundary} unmatched faces but {} listed", self.boundary_faces.len())));
        }
        Ok(())
    }

    /// A quick check that this adjacency is `mesh`'s, for one handed over by a caller: its size, and
    /// the links of a sample of tets spread over the mesh. One of another mesh (or of the same mesh
    /// in another numbering) would send rays astray.
    pub fn check_fits(&self, mesh: &TetMesh) -> Result<()> {
        let tets = mesh.tets();
        let fits = self.neighbors.len() == 4 * tets.len() && (0..tets.len()).step_by((tets.len() / 256).max(1)).all(|t| self.check_tet(tets, t).is_ok());
        if fits { Ok(()) } else { Err(Error::Usage("the face adjacency given is not this mesh's (built on another mesh, or on this one in another numbering)".into())) }
    }

    /// Tet `t`'s links are mutual and join faces of the same three vertices; its boundary faces.
    fn check_tet(&self, tets: &[[u32; 4]], t: usize) -> Result<usize> {
        let mut boundary = 0;
        for f in 0..4 {
            let n = self.neighbor(t, f);
            if n == BOUNDARY {
                boundary += 1;
                continue;
            }
            let (t2, f2) = ((n / 4) as usize, (n % 4) as usize);
            if t2 >= tets.len() || self.neighbor(t2, f2) != (t * 4 + f) as u32 || sorted_face(&tets[t], f) != sorted_face(&tets[t2], f2) {
                return Err(Error::mesh(format!("adjacency: face {f} of tet {t} and face {f2} of tet {t2} disagree")));
            }
        }
        Ok(boundary)
    }

    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.neighbors.as_slice()) + std::mem::size_of_val(self.boundary_faces.as_slice())
    }
}

/// An `Entry` written by one thread into a slot no other thread writes: two relaxed atomics avoid
/// `unsafe` for what is a plain parallel scatter.
#[derive(Default)]
struct AtomicU64Pair(std::sync::atomic::AtomicU64, AtomicU32);

impl AtomicU64Pair {
    fn store(&self, e: Entry) {
        self.0.store((e.b as u64) << 32 | e.c as u64, Relaxed);
        self.1.store(e.tet_face, Relaxed);
    }
    fn into_inner(self) -> Entry {
        let bc = self.0.into_inner();
        Entry { b: (bc >> 32) as u32, c: bc as u32, tet_face: self.1.into_inner() }
    }
}

/// Split `entries` into about `pieces` runs of whole buckets: (first bucket index, its entries).
fn bucket_chunks<'a>(starts: &[u32], entries: &'a mut [Entry], pieces: usize) -> Vec<(usize, &'a mut [Entry])> {
    let n_buckets = starts.len() - 1;
    let target = (entries.len() / pieces.max(1)).max(1);
    let mut out = Vec::new();
    let mut rest = entries;
    let mut bucket = 0;
    while bucket < n_buckets {
        let begin = starts[bucket] as usize;
        let mut end_bucket = bucket + 1;
        while end_bucket < n_buckets && (starts[end_bucket] as usize) - begin < target {
            end_bucket += 1;
        }
        let len = starts[end_bucket] as usize - begin;
        let (head, tail) = rest.split_at_mut(len);
        out.push((bucket, head));
        rest = tail;
        bucket = end_bucket;
    }
    out
}

fn match_buckets(
    tets: &[[u32; 4]],
    starts: &[u32],
    first_bucket: usize,
    slice: &mut [Entry],
    neighbors: &[AtomicU32],
) -> Result<()> {
    let base = starts[first_bucket] as usize;
    let mut bucket = first_bucket;
    let mut pos = 0;
    while pos < slice.len() {
        while starts[bucket + 1] as usize <= base + pos {
            bucket += 1;
        }
        let end = starts[bucket + 1] as usize - base;
        let group = &mut slice[pos..end];
        group.sort_unstable_by_key(|e| (e.b, e.c, e.tet_face));
        let mut i = 0;
        while i < group.len() {
            let mut j = i + 1;
            while j < group.len() && (group[j].b, group[j].c) == (group[i].b, group[i].c) {
                j += 1;
            }
            let face = [bucket as u32, group[i].b, group[i].c];
            match j - i {
                1 => {}
                2 => {
                    let (x, y) = (group[i].tet_face, group[i + 1].tet_face);
                    let (tx, ty) = ((x / 4) as usize, (y / 4) as usize);
                    if tets[tx][(x % 4) as usize] == tets[ty][(y % 4) as usize] {
                        return Err(Error::mesh(format!("tets {tx} and {ty} are duplicates (same four vertices)")));
                    }
                    neighbors[x as usize].store(y, Relaxed);
                    neighbors[y as usize].store(x, Relaxed);
                }
                _ => {
                    let run = &group[i..j];
                    let opposite = |e: &Entry| tets[(e.tet_face / 4) as usize][(e.tet_face % 4) as usize];
                    for (k, x) in run.iter().enumerate() {
                        if let Some(y) = run[k + 1..].iter().find(|y| opposite(y) == opposite(x)) {
                            let (tx, ty) = (x.tet_face / 4, y.tet_face / 4);
                            return Err(Error::mesh(format!("tets {tx} and {ty} are duplicates (same four vertices)")));
                        }
                    }
                    let cells: Vec<String> = group[i..j].iter().map(|e| (e.tet_face / 4).to_string()).collect();
                    return Err(Error::mesh(format!(
                        "non-manifold face (points {}, {}, {}) is shared by {} tets: {}",
                        face[0],
                        face[1],
                        face[2],
                        j - i,
                        cells.join(", ")
                    )));
                }
            }
            i = j;
        }
        pos = end;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::structured::{structured_grid, GridSplit};

    #[test]
    fn grid_adjacency_is_symmetric_and_its_boundary_is_the_box_surface() {
        for split in [GridSplit::Five, GridSplit::Six] {
            let mesh = structured_grid([4, 3, 5], split, |_| 0.0);
            let adj = FaceAdjacency::build(&mesh).unwrap();
            adj.verify(&mesh).unwrap();
            // Each square of the box surface is two boundary triangles.
            assert_eq!(adj.boundary_faces().len(), 2 * 2 * (4 * 3 + 3 * 5 + 4 * 5));
        }
    }

    #[test]
    fn non_manifold_faces_and_duplicate_tets_are_errors_naming_the_tets() {
        let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.3, 0.3, 1.0]];
        let mesh = TetMesh::from_tets(&pts, vec![[0, 1, 2, 3], [0, 1, 2, 4], [0, 1, 2, 5]], vec![]).unwrap();
        let e = FaceAdjacency::build(&mesh).unwrap_err().to_string();
        assert!(e.contains("shared by 3 tets: 0, 1, 2"), "{e}");
        let mesh = TetMesh::from_tets(&pts, vec![[0, 1, 2, 3], [1, 0, 2, 3]], vec![]).unwrap();
        let e = FaceAdjacency::build(&mesh).unwrap_err().to_string();
        assert!(e.contains("tets 0 and 1 are duplicates"), "{e}");
    }
}
