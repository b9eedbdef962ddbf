//! `RawMesh`: the cell soup a reader produces, before it becomes a `TetMesh`.
//!
//! Readers only decode; every check on the mesh itself (indices, NaN, cell types, orientation) happens
//! once, in `build`, so all formats get the same validation and the same error messages.

/// A connectivity entry that does not fit u32 (a negative index, or one past tetvr's limit on points).
pub const OUT_OF_RANGE: u32 = u32::MAX;

/// A file's point index as a connectivity entry: itself, or [`OUT_OF_RANGE`].
pub fn point_index(v: u64) -> u32 {
    u32::try_from(v).unwrap_or(OUT_OF_RANGE)
}

/// Whether a field has one value per point or one per cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Association {
    Point,
    Cell,
}

impl std::fmt::Display for Association {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Association::Point => "point",
            Association::Cell => "cell",
        })
    }
}

/// Which fields a reader decodes. Decoding is the expensive part of loading a big file, and a render
/// needs one field, so readers skip (never decompress or parse) the arrays nobody asked for.
#[derive(Debug, Clone, Default)]
pub enum FieldSelection {
    #[default]
    All,
    None,
    Names(Vec<String>),
    /// `fields`, and the one-component arrays `exact` kept as the file's numbers (`RawMesh::exact`)
    /// instead of f32 fields: global point ids, which f32 holds exactly only below 2^24.
    WithExact { fields: Box<FieldSelection>, exact: Vec<String> },
}

impl FieldSelection {
    pub fn wants(&self, name: &str) -> bool {
        match self {
            FieldSelection::All => true,
            FieldSelection::None => false,
            FieldSelection::Names(names) => names.iter().any(|n| n == name),
            FieldSelection::WithExact { fields, exact } => exact.iter().any(|n| n == name) || fields.wants(name),
        }
    }

    /// `name` is to be kept exactly (`WithExact`).
    pub fn wants_exact(&self, name: &str) -> bool {
        matches!(self, FieldSelection::WithExact { exact, .. } if exact.iter().any(|n| n == name))
    }
}

/// A decoded field. Vector and tensor fields arrive here as their magnitude.
#[derive(Debug, Clone)]
pub struct RawField {
    pub name: String,
    pub association: Association,
    /// Components per tuple in the file (3 for a vector); `values` holds one scalar per tuple.
    pub components: usize,
    pub values: Vec<f32>,
}

/// Cells as VTK cell-type codes with a flat connectivity, whatever the file format was.
#[derive(Debug, Clone, Default)]
pub struct RawMesh {
    pub points: Vec<[f64; 3]>,
    pub cell_types: Vec<u8>,
    /// `cell_offsets[i]..cell_offsets[i + 1]` indexes `connectivity` for cell `i`; length is cells + 1.
    /// u32, 4 bytes a cell: past `u32::MAX` node references (some 500M hexahedra, more than one machine
    /// holds) the offsets stop there ([`offset`]) and `build` refuses the mesh by name.
    pub cell_offsets: Vec<u32>,
    /// Point indices (and a polyhedron's face counts) as u32, tetvr's limit on points: half the memory
    /// of the u64 a file may hold. An index that does not fit (negative, or past u32) is stored as
    /// [`OUT_OF_RANGE`], which `build` refuses by name.
    pub connectivity: Vec<u32>,
    pub fields: Vec<RawField>,
    /// Every field the file holds, decoded or not, so a request for a missing one can list the choices.
    pub available_fields: Vec<(String, Association)>,
    /// Things the reader noticed that the user should know but that do not stop the load.
    pub warnings: Vec<String>,
    /// Dataset-level values that belong to no point or cell (VTK's field data: time values, global
    /// variables), by name.
    pub metadata: Vec<(String, Vec<f64>)>,
    /// Copies of points shared by the pieces of a partitioned file, welded into one.
    pub welded_points: usize,
    /// Arrays asked for exactly (`FieldSelection::WithExact`), as the file's numbers, by name.
    pub exact: Vec<(String, Association, Vec<f64>)>,
}

/// A connectivity length as a cell offset, stopping at `u32::MAX` (see `RawMesh::cell_offsets`).
pub fn offset(len: usize) -> u32 {
    u32::try_from(len).unwrap_or(u32::MAX)
}

impl RawMesh {
    pub fn cell_count(&self) -> usize {
        self.cell_types.len()
    }

    /// Append a cell; a node that does not fit u32 (a negative or huge index) becomes [`OUT_OF_RANGE`].
    pub fn push_cell<I: TryInto<u32>>(&mut self, vtk_type: u8, nodes: impl IntoIterator<Item = I>) {
        if self.cell_offsets.is_empty() {
            self.cell_offsets.push(0);
        }
        self.cell_types.push(vtk_type);
        self.connectivity.extend(nodes.into_iter().map(|v| v.try_into().unwrap_or(OUT_OF_RANGE)));
        self.cell_offsets.push(offset(self.connectivity.len()));
    }

    pub fn cell(&self, i: usize) -> &[u32] {
        &self.connectivity[self.cell_offsets[i] as usize..self.cell_offsets[i + 1] as usize]
    }

    /// Record a field the file holds and decode it only if `selection` wants it.
    pub fn offer_field(
        &mut self,
        selection: &FieldSelection,
        name: &str,
        association: Association,
        decode: impl FnOnce() -> crate::Result<(usize, Vec<f32>)>,
    ) -> crate::Result<()> {
        self.available_fields.push((name.to_string(), association));
        if selection.wants(name) {
            let (components, values) = decode()?;
            self.fields.push(RawField { name: name.to_string(), association, components, values });
        }
        Ok(())
    }
}

impl RawMesh {
    /// `offer_field` for a reader that decodes to f64 tuples: an array asked for exactly (one
    /// component) is kept as it is in `exact`, any other as an f32 field.
    pub fn offer_values(&mut self, selection: &FieldSelection, name: &str, association: Association, decode: impl FnOnce() -> crate::Result<(usize, Vec<f64>)>) -> crate::Result<()> {
        if selection.wants_exact(name) {
            let (components, values) = decode()?;
            if components == 1 {
                self.available_fields.push((name.to_string(), association));
                self.exact.push((name.to_string(), association, values));
                return Ok(());
            }
            return self.offer_field(selection, name, association, || Ok((components, tuples_to_scalar(values.into_iter(), components))));
        }
        self.offer_field(selection, name, association, || decode().map(|(c, v)| (c, tuples_to_scalar(v.into_iter(), c))))
    }
}

/// Several parts' points merged into one soup (EnSight parts, CGNS zones): a point equal, bit for bit,
/// to one of an earlier part is welded to it. Every copy stays in `points` (so each part's fields keep
/// their length); connectivity uses the first copy, and `build` drops the unused ones. A part is
/// indexed only when a later one comes, so a file of one part hashes nothing.
#[derive(Debug, Default)]
pub struct PointWelder {
    first_of: std::collections::HashMap<[u64; 3], u32>,
    /// The last part's points in `raw.points`, not yet in `first_of`.
    unindexed: std::ops::Range<usize>,
}

impl PointWelder {
    /// Push one part's points into `raw`; the index each point's cells should use (an earlier part's
    /// copy, or its own).
    pub fn push_part(&mut self, raw: &mut RawMesh, points: impl Iterator<Item = [f64; 3]>) -> Vec<u32> {
        let start = raw.points.len();
        raw.points.extend(points);
        self.weld_part(raw, start)
    }

    /// `push_part` for a part whose points are already `raw.points[start..]`.
    pub fn weld_part(&mut self, raw: &mut RawMesh, start: usize) -> Vec<u32> {
        for i in self.unindexed.clone() {
            self.first_of.entry(raw.points[i].map(f64::to_bits)).or_insert(point_index(i as u64));
        }
        let at: Vec<u32> = (start..raw.points.len())
            .map(|i| {
                let own = point_index(i as u64);
                if self.first_of.is_empty() {
                    return own;
                }
                self.first_of.get(&raw.points[i].map(f64::to_bits)).copied().unwrap_or(own)
            })
            .collect();
        raw.welded_points += at.iter().zip(start..).filter(|&(&first, own)| first as usize != own).count();
        self.unindexed = start..raw.points.len();
        at
    }
}

/// Collapse tuples of `components` values into one scalar each: the value itself, or the Euclidean norm.
pub fn tuples_to_scalar(values: impl Iterator<Item = f64>, components: usize) -> Vec<f32> {
    if components <= 1 {
        return values.map(|v| v as f32).collect();
    }
    let mut out = Vec::new();
    let mut acc = 0.0;
    for (i, v) in values.enumerate() {
        acc += v * v;
        if i % components == components - 1 {
            out.push(acc.sqrt() as f32);
            acc = 0.0;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_weld_to_earlier_parts_points_only() {
        let mut raw = RawMesh::default();
        let mut welder = PointWelder::default();
        let first = welder.push_part(&mut raw, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]].into_iter());
        assert_eq!(first, vec![0, 1, 2], "a part's own copies stay apart");
        let second = welder.push_part(&mut raw, [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 0.0]].into_iter());
        assert_eq!(second, vec![1, 4, 0]);
        let third = welder.push_part(&mut raw, [[2.0, 0.0, 0.0], [-0.0, 0.0, 0.0]].into_iter());
        assert_eq!(third, vec![4, 7], "-0 is not +0 bit for bit");
        assert_eq!((raw.points.len(), raw.welded_points), (8, 3));
    }

    #[test]
    fn an_index_past_u32_is_kept_as_out_of_range() {
        let mut raw = RawMesh::default();
        raw.push_cell(10, [0u64, 1, 2, 1 << 33]);
        raw.push_cell(10, [0i64, 1, 2, -1]);
        assert_eq!(raw.cell(0), &[0, 1, 2, OUT_OF_RANGE]);
        assert_eq!(raw.cell(1), &[0, 1, 2, OUT_OF_RANGE]);
    }
}
