//! `RawMesh` (any reader's cell soup) to `TetMesh`: the one place input is validated and repaired.

use super::cell_type::{classify, CellClass, NodeCount};
use super::raw_mesh::{Association, RawMesh, OUT_OF_RANGE};
use super::cell_type::Shape;
use super::polyhedron;
use super::split::{split_cell, split_prism};
use super::tet_mesh::{check_points, BuildReport, Field, TetMesh};
use crate::{Error, Result};

/// Validate and convert. Errors name the cell or point index; repairs (reorientation, skipped surface
/// cells, corner-only quadratic cells, dropped unused points) are counted in the report.
pub fn build(raw: RawMesh) -> Result<TetMesh> {
    Ok(build_with_origins(raw)?.0)
}

/// The same, with each mesh point's index in `raw.points` (at or past `raw.points.len()`: a centroid
/// `build` added to split a prism), so arrays of the file's points can follow the mesh's.
pub fn build_with_origins(raw: RawMesh) -> Result<(TetMesh, Vec<usize>)> {
    check_points(&raw.points)?;
    // The offsets stop at u32::MAX past that many node references (`raw_mesh::offset`).
    if raw.cell_offsets.last() == Some(&u32::MAX) {
        return Err(Error::mesh(format!(
            "{} cell node references is more than tetvr's limit of {} on one machine: write the mesh in pieces (a .pvtu) and render it under mpiexec",
            raw.connectivity.len(),
            u32::MAX - 1
        )));
    }
    let mut report = BuildReport {
        points_in_file: raw.points.len(),
        cells_in_file: raw.cell_count(),
        warnings: raw.warnings.clone(),
        points_welded: raw.welded_points,
        metadata: raw.metadata.iter().map(|(name, values)| super::tet_mesh::Metadata { name: name.clone(), values: values.clone() }).collect(),
        ..Default::default()
    };
    let wants_cell_map = raw.fields.iter().any(|f| f.association == Association::Cell);
    let (mut tets, tet_cell, centroids) = cells_to_tets(&raw, &mut report, wants_cell_map)?;
    tets.shrink_to_fit();
    // The cells are tets now: free them before the mesh is assembled, so the peak holds one of the two.
    let RawMesh { points, fields: raw_fields, cell_types, cell_offsets, connectivity, .. } = raw;
    drop((cell_types, cell_offsets, connectivity));
    let cells = report.cells_in_file;
    if tets.is_empty() {
        return Err(Error::mesh(format!(
            "no volume cells (tets, hexes, wedges, pyramids) among the {} cells{}",
            cells,
            if report.lower_dimensional_skipped > 0 {
                format!("; {} are points, lines or surfaces", report.lower_dimensional_skipped)
            } else {
                String::new()
            }
        )));
    }
    let mut fields = Vec::with_capacity(raw_fields.len());
    for f in raw_fields {
        let expected = match f.association {
            Association::Point => points.len(),
            Association::Cell => cells,
        };
        if f.values.len() != expected {
            return Err(Error::mesh(format!(
                "{} field '{}' has {} values but the file has {expected} {}s",
                f.association,
                f.name,
                f.values.len(),
                f.association
            )));
        }
        let values = match f.association {
            // A point added inside a prism or polyhedron takes the mean of its corners' values.
            Association::Point => f.values.iter().copied().chain(centroids.iter().map(|c| c.corners.iter().map(|&v| f.values[v as usize]).sum::<f32>() / c.corners.len() as f32)).collect(),
            Association::Cell => tet_cell.iter().map(|&c| f.values[c as usize]).collect(),
        };
        fields.push(Field { name: f.name, association: f.association, components: f.components, values });
    }
    drop(tet_cell);
    let mut points = points;
    points.extend(centroids.iter().map(|c| c.position));
    report.prism_centroids_added = centroids.len();
    report.volume = total_volume(&points, &tets);
    let (points, tets, kept) = drop_unused_points(points, tets, &mut fields, &mut report);
    if report.higher_order_cells > 0 {
        report.warnings.push(format!(
            "{} quadratic or higher-order cells were reduced to their corner nodes",
            report.higher_order_cells
        ));
    }
    if report.polyhedra_overlapping > 0 {
        report.warnings.push(format!(
            "{} of {} polyhedral cells are not star-shaped from any point tried: their tets overlap, adding volume",
            report.polyhedra_overlapping, report.polyhedra_split
        ));
    }
    if report.collapsed_tets_dropped > 0 {
        report.warnings.push(format!(
            "{} tets with a repeated vertex (collapsed cells) were dropped",
            report.collapsed_tets_dropped
        ));
    }
    Ok((TetMesh::assemble(&points, tets, fields, report)?, kept))
}

/// A point `build` adds inside a cell to split it: where, and the corners whose mean value it takes.
struct AddedPoint {
    corners: Vec<u32>,
    position: [f64; 3],
}

/// Split every volume cell into tets; `tet_cell[t]` is the input cell tet `t` came from (when asked).
/// Pentagonal and hexagonal prisms and polyhedra are split around a new point: the last return value
/// lists them, in the order the new points are numbered after the file's.
#[allow(clippy::type_complexity)]
fn cells_to_tets(raw: &RawMesh, report: &mut BuildReport, wants_cell_map: bool) -> Result<(Vec<[u32; 4]>, Vec<u32>, Vec<AddedPoint>)> {
    let n_points = raw.points.len();
    if n_points > u32::MAX as usize {
        return Err(Error::mesh(format!("{n_points} points is more than tetvr's limit of {}", u32::MAX)));
    }
    let mut tets = Vec::with_capacity(tet_estimate(raw));
    let mut tet_cell = Vec::new();
    let mut centroids: Vec<AddedPoint> = Vec::new();
    let mut corners = [0u32; 12];
    for i in 0..raw.cell_count() {
        let code = raw.cell_types[i];
        let nodes = raw.cell(i);
        let (shape, count, higher_order) = match classify(code) {
            None => return Err(Error::mesh(format!("cell {i}: unknown VTK cell type {code}"))),
            Some(CellClass::Unsupported(what)) => {
                return Err(Error::mesh(format!(
                    "cell {i}: {what} cells (VTK type {code}) are not supported; convert them to tets first"
                )))
            }
            Some(CellClass::LowerDimensional) => {
                report.lower_dimensional_skipped += 1;
                continue;
            }
            Some(CellClass::Polyhedron) => {
                let before = tets.len();
                split_polyhedron(raw, i, n_points + centroids.len(), report, &mut tets, &mut centroids)?;
                report.cells_split += (tets.len() - before > 1) as usize;
                drop_collapsed(&mut tets, before, report);
                if wants_cell_map {
                    tet_cell.resize(tets.len(), i as u32);
                }
                continue;
            }
            Some(CellClass::Volume { shape, nodes, higher_order }) => (shape, nodes, higher_order),
        };
        let count_ok = match count {
            NodeCount::Exactly(n) => nodes.len() == n,
            NodeCount::AtLeast(n) => nodes.len() >= n,
        };
        if !count_ok {
            let want = match count {
                NodeCount::Exactly(n) => format!("{n}"),
                NodeCount::AtLeast(n) => format!("at least {n}"),
            };
            return Err(Error::mesh(format!(
                "cell {i}: VTK type {code} needs {want} nodes, the file gives {}",
                nodes.len()
            )));
        }
        let k = shape.corners();
        for (slot, &v) in corners.iter_mut().zip(&nodes[..k]) {
            if v as usize >= n_points {
                return Err(out_of_range(i, v, n_points));
            }
            *slot = v;
        }
        report.higher_order_cells += higher_order as usize;
        report.cells_split += (k > 4) as usize;
        let before = tets.len();
        if matches!(shape, Shape::PentagonalPrism | Shape::HexagonalPrism) {
            let centroid = n_points + centroids.len();
            if centroid > u32::MAX as usize {
                return Err(Error::mesh(format!("cell {i}: {centroid} points with the prisms' centroids is more than tetvr's limit of {}", u32::MAX)));
            }
            split_prism(&corners[..k], centroid as u32, &mut tets);
            let sum = corners[..k].iter().fold([0.0; 3], |a, &v| std::array::from_fn(|d| a[d] + raw.points[v as usize][d]));
            centroids.push(AddedPoint { corners: corners[..k].to_vec(), position: sum.map(|x| x / k as f64) });
        } else {
            split_cell(shape, &corners[..k], &mut tets);
        }
        drop_collapsed(&mut tets, before, report);
        if wants_cell_map {
            tet_cell.resize(tets.len(), i as u32);
        }
    }
    Ok((tets, tet_cell, centroids))
}

/// Drop the tets from `from` on that repeat a vertex: a collapsed cell (a hex collapsed into a wedge, a
/// polyhedron face listing a point twice) leaves such tets, with no volume and no faces.
fn drop_collapsed(tets: &mut Vec<[u32; 4]>, from: usize, report: &mut BuildReport) {
    let mut kept = from;
    for j in from..tets.len() {
        let t = tets[j];
        if t[0] == t[1] || t[0] == t[2] || t[0] == t[3] || t[1] == t[2] || t[1] == t[3] || t[2] == t[3] {
            report.collapsed_tets_dropped += 1;
        } else {
            tets[kept] = t;
            kept += 1;
        }
    }
    tets.truncate(kept);
}

/// Split polyhedral cell `i` (its connectivity a face stream): as the standard cell its faces make, or
/// around a point added as number `added` (see `polyhedron`).
fn split_polyhedron(raw: &RawMesh, i: usize, added: usize, report: &mut BuildReport, tets: &mut Vec<[u32; 4]>, centroids: &mut Vec<AddedPoint>) -> Result<()> {
    let faces = polyhedron::faces(raw.cell(i)).map_err(|e| Error::mesh(format!("cell {i}: {e}")))?;
    let corners = polyhedron::corners(&faces);
    let n_points = raw.points.len();
    if let Some(&v) = corners.iter().find(|&&v| v as usize >= n_points) {
        return Err(out_of_range(i, v, n_points));
    }
    if let Some(cell) = polyhedron::recognise(&raw.points, &faces) {
        let cell = polyhedron::oriented(cell, &raw.points);
        split_cell(cell.shape, cell.corners(), tets);
        return Ok(());
    }
    if added > u32::MAX as usize {
        return Err(Error::mesh(format!("cell {i}: {added} points with the points added inside cells is more than tetvr's limit of {}", u32::MAX)));
    }
    report.polyhedra_split += 1;
    let position = match polyhedron::split(&raw.points, &faces, &corners, added as u32, tets) {
        polyhedron::Cut::FromCorner => return Ok(()),
        polyhedron::Cut::AroundPoint(p) => p,
        polyhedron::Cut::Overlapping(p) => {
            report.polyhedra_overlapping += 1;
            p
        }
    };
    centroids.push(AddedPoint { corners, position: position.to_array() });
    Ok(())
}

/// Cell `i` names point `v`, which the file does not have.
fn out_of_range(i: usize, v: u32, n_points: usize) -> Error {
    if v == OUT_OF_RANGE {
        return Error::mesh(format!("cell {i}: a point index is negative or past {} (the file has {n_points} points)", OUT_OF_RANGE - 1));
    }
    Error::mesh(format!("cell {i}: point index {v} out of range (the file has {n_points} points)"))
}

/// The tets the cells will make, at most (a hexahedron's 6, a wedge's 3 ...; a polyhedron's by its
/// face corners): `cells_to_tets` reserves them once, so the largest array of a load never grows by
/// copying.
fn tet_estimate(raw: &RawMesh) -> usize {
    (0..raw.cell_count())
        .map(|i| match classify(raw.cell_types[i]) {
            Some(CellClass::Volume { shape, .. }) => match shape.corners() {
                4 => 1,
                5 => 2,
                6 => 3,
                8 => 6,
                k => 2 * k,
            },
            Some(CellClass::Polyhedron) => raw.cell(i).len(),
            _ => 0,
        })
        .sum()
}

/// The sum of the tets' unsigned volumes, in f64, in tet order (the same sum every run).
fn total_volume(points: &[[f64; 3]], tets: &[[u32; 4]]) -> f64 {
    tets.iter()
        .map(|t| {
            let p = |i: usize| glam::DVec3::from_array(points[t[i] as usize]);
            let a = p(0);
            (p(1) - a).cross(p(2) - a).dot(p(3) - a).abs() / 6.0
        })
        .sum()
}

/// Keep only the points some tet uses, renumbering tets and point fields.
fn drop_unused_points(
    points: Vec<[f64; 3]>,
    mut tets: Vec<[u32; 4]>,
    fields: &mut [Field],
    report: &mut BuildReport,
) -> (Vec<[f64; 3]>, Vec<[u32; 4]>, Vec<usize>) {
    let mut new_index = vec![u32::MAX; points.len()];
    for t in &tets {
        for &v in t {
            new_index[v as usize] = 0;
        }
    }
    let mut kept = Vec::with_capacity(points.len());
    for (i, slot) in new_index.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = kept.len() as u32;
            kept.push(i);
        }
    }
    report.unused_points_dropped = points.len() - kept.len();
    if kept.len() == points.len() {
        return (points, tets, kept);
    }
    for t in &mut tets {
        *t = t.map(|v| new_index[v as usize]);
    }
    for f in fields.iter_mut().filter(|f| f.association == Association::Point) {
        f.values = kept.iter().map(|&i| f.values[i]).collect();
    }
    (kept.iter().map(|&i| points[i]).collect(), tets, kept)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::cell_type::{VTK_HEXAHEDRON, VTK_TETRA};
    use crate::mesh::raw_mesh::RawField;

    fn cube_points() -> Vec<[f64; 3]> {
        let mut p = Vec::new();
        for &(x, y, z) in &[(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)] {
            p.push([x as f64, y as f64, z as f64]);
        }
        p
    }

    #[test]
    fn offsets_stop_at_u32_max_and_such_a_mesh_is_refused_by_name() {
        use crate::mesh::raw_mesh::offset;
        assert_eq!((offset(7), offset(u32::MAX as usize - 1), offset(u32::MAX as usize), offset(usize::MAX)), (7, u32::MAX - 1, u32::MAX, u32::MAX));
        // What a reader leaves past the limit (without its 16 GB of connectivity): the last offset stopped.
        let mut raw = RawMesh { points: cube_points(), ..Default::default() };
        raw.push_cell(VTK_TETRA, 0..4);
        *raw.cell_offsets.last_mut().unwrap() = u32::MAX;
        let message = build(raw).unwrap_err().to_string();
        assert!(message.contains("more than tetvr's limit of 4294967294") && message.contains("pieces"), "{message}");
    }

    #[test]
    fn a_hex_splits_into_tets_filling_its_volume_and_carries_its_cell_field() {
        let mut raw = RawMesh { points: cube_points(), ..Default::default() };
        raw.push_cell(VTK_HEXAHEDRON, 0..8);
        raw.push_cell(5, [0, 1, 2]); // a boundary triangle: skipped
        raw.fields.push(RawField { name: "c".into(), association: Association::Cell, components: 1, values: vec![3.0, 9.0] });
        let mesh = build(raw).unwrap();
        let volume: f64 = (0..mesh.tet_count()).map(|t| super::super::tet_mesh::six_volume(mesh.positions(), mesh.tets()[t]) / 6.0).sum();
        assert!((volume - 1.0).abs() < 1e-12);
        assert_eq!(mesh.report().lower_dimensional_skipped, 1);
        assert!(mesh.field("c").unwrap().values.iter().all(|&v| v == 3.0));
    }

    #[test]
    fn unused_points_are_dropped_and_point_fields_follow() {
        let mut raw = RawMesh { points: cube_points(), ..Default::default() };
        raw.push_cell(VTK_TETRA, [7, 1, 3, 4]);
        let values: Vec<f32> = (0..8).map(|i| i as f32).collect();
        raw.fields.push(RawField { name: "id".into(), association: Association::Point, components: 1, values });
        let mesh = build(raw).unwrap();
        assert_eq!(mesh.point_count(), 4);
        assert_eq!(mesh.report().unused_points_dropped, 4);
        let ids = &mesh.field("id").unwrap().values;
        let mut used: Vec<f32> = mesh.tets()[0].iter().map(|&v| ids[v as usize]).collect();
        used.sort_by(f32::total_cmp);
        assert_eq!(used, vec![1.0, 3.0, 4.0, 7.0]);
    }

    #[test]
    fn a_polyhedron_face_listing_a_point_twice_leaves_no_collapsed_tet() {
        // A unit cube as a face stream whose top face names corner 7 twice.
        let faces: [&[u64]; 6] = [&[0, 3, 2, 1], &[4, 5, 6, 7, 7], &[0, 1, 5, 4], &[1, 2, 6, 5], &[2, 3, 7, 6], &[3, 0, 4, 7]];
        let mut stream = vec![faces.len() as u64];
        for f in faces {
            stream.push(f.len() as u64);
            stream.extend(f);
        }
        let mut raw = RawMesh { points: cube_points(), ..Default::default() };
        raw.push_cell(polyhedron::POLYHEDRON, stream);
        let mesh = build(raw).unwrap();
        assert!(mesh.tets().iter().all(|t| (0..4).all(|a| (a + 1..4).all(|b| t[a] != t[b]))), "{:?}", mesh.tets());
        assert!((mesh.report().volume - 1.0).abs() < 1e-12, "volume {}", mesh.report().volume);
        assert_eq!(mesh.report().collapsed_tets_dropped, 1);
    }

    #[test]
    fn malformed_cells_are_errors_naming_the_cell() {
        let cases: [(u8, Vec<u64>, &str); 5] = [
            (VTK_TETRA, vec![0, 1, 2, 99], "cell 0: point index 99"),
            (VTK_TETRA, vec![0, 1, 2, 1 << 40], "cell 0: a point index is negative or past 4294967294"),
            (VTK_TETRA, vec![0, 1, 2], "cell 0: VTK type 10 needs 4 nodes"),
            (200, vec![0, 1, 2, 3], "cell 0: unknown VTK cell type 200"),
            (42, vec![0, 1, 2, 3], "polyhedron"),
        ];
        for (code, nodes, message) in cases {
            let mut raw = RawMesh { points: cube_points(), ..Default::default() };
            raw.push_cell(code, nodes);
            let e = build(raw).unwrap_err().to_string();
            assert!(e.contains(message), "{e}");
        }
        let mut raw = RawMesh { points: cube_points(), ..Default::default() };
        raw.push_cell(5, [0, 1, 2]);
        let e = build(raw).unwrap_err().to_string();
        assert!(e.contains("no volume cells") && e.contains("1 are points, lines or surfaces"), "{e}");
    }
}
