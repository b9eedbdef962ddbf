//! The malformed-input corpus in fixtures/malformed: each file gives a clear error naming the file and
//! the problem, through the library and through the CLI (one line on stderr, exit code 2, no panic).

mod common;
use common::fixture;
use std::process::Command;
use tetvr::{FaceAdjacency, FieldSelection};

const CASES: &[(&str, &str)] = &[
    ("index_out_of_range.vtk", "cell 1: point index 9 out of range (the file has 5 points)"),
    ("nan_coordinate.vtk", "point 1 has a non-finite coordinate"),
    ("wrong_counts.vtk", "CELL_TYPES has 1 entries but CELLS has 2 cells"),
    ("empty_mesh.vtk", "no volume cells"),
    ("unknown_cell_type.vtk", "cell 0: unknown VTK cell type 99"),
    ("unsupported_polyhedron.vtk", "cell 0: polyhedron cells (VTK type 42) are not supported"),
    ("duplicate_tets.vtk", "are duplicates (same four vertices)"),
    ("non_manifold_face.vtk", "is shared by 3 tets: 0, 1, 2"),
    ("truncated.vtk", "unexpected end of file, expected CELL_TYPES"),
    ("not_a_number.vtk", "line 6: POINTS: expected a number, found 'oops'"),
    ("polydata.vtk", "dataset type POLYDATA is not a tet mesh"),
    ("undefined_node.msh", "node 7 is not defined"),
    ("bad_index.ele", "cell 0: point index 8 out of range (the file has 4 points)"),
    ("truncated.vtu", "truncated"),
    ("bad_base64.vtu", "bad base64"),
    ("not_unstructured.vtu", "VTKFile type 'PolyData'"),
    // Found by fuzzing (fuzz/README.md): counts and sizes no file of this size can hold, refused before
    // anything is allocated, and text from the file that broke the message over lines.
    ("huge_node_count.msh", "the node count is 2321078066206547976, more than the 703 bytes left in the file can hold"),
    ("zlib_header_claims_gigabytes.vtu", "its header claims 3221258391 bytes from 31 compressed bytes, more than zlib can inflate"),
    ("compressor_name_with_newlines.vtu", "compressor 'vtkZLibDataCompressoAAAAAHAAAAAAAAAA=eJx...' is not supported"),
    ("nul_in_piece_name.pvtu", "holds a control character: not a file name"),
    ("huge_point_count.node", "the point count is 86666666655, more than the 13 bytes left in the file can hold"),
    ("string_tag_count_loops.msh", "the string tag count is 1000000000000000, more than the 241 bytes left in the file can hold"),
];

/// Surfaces (for `tetvr mesh`) found by fuzzing: an error on one line naming the file.
const SURFACE_CASES: &[(&str, &str)] = &[
    ("multiline_parser_error.ply", "not a readable PLY file: Line 4: Couldn't parse line. String: 'properTy float x '"),
    ("huge_face_count.ply", "element 'face' claims 12222222 entries, more than the 211 bytes after the header can hold"),
];

#[test]
fn each_malformed_surface_gives_one_line_naming_the_file_and_the_problem() {
    for (name, expected) in SURFACE_CASES {
        let e = tetvr::io::surface::read_surface(&fixture(&format!("malformed/{name}"))).expect_err("refused").to_string();
        assert!(e.contains(name) && e.contains(expected) && !e.contains('\n'), "{name}: {e}");
    }
}

/// Load and, like `tetvr info`, build the adjacency: some errors (duplicates, non-manifold) live there.
fn load_error(name: &str) -> String {
    let path = fixture(&format!("malformed/{name}"));
    match tetvr::load(&path, &FieldSelection::All) {
        Err(e) => e.to_string(),
        Ok(mesh) => FaceAdjacency::build(&mesh).map(|_| String::new()).unwrap_or_else(|e| e.in_file(&path).to_string()),
    }
}

#[test]
fn each_malformed_file_gives_an_error_naming_the_file_and_the_problem() {
    for (name, expected) in CASES {
        let e = load_error(name);
        assert!(e.contains(name), "{name}: error does not name the file: {e}");
        assert!(e.contains(expected), "{name}: expected '{expected}' in: {e}");
    }
}

#[test]
fn the_cli_prints_one_line_and_exits_2_on_every_malformed_file() {
    for (name, expected) in CASES {
        let out = Command::new(env!("CARGO_BIN_EXE_tetvr")).arg("info").arg(fixture(&format!("malformed/{name}"))).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{name}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("tetvr: error:")).collect();
        assert_eq!(errors.len(), 1, "{name}: {stderr}");
        assert!(errors[0].contains(expected), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    }
}

#[test]
fn a_missing_file_and_an_unknown_extension_are_clear_errors() {
    let e = tetvr::load(std::path::Path::new("/nonexistent/mesh.vtu"), &FieldSelection::All).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/mesh.vtu") && e.contains("No such file"), "{e}");
    let e = tetvr::load(&fixture("generate.py"), &FieldSelection::All).unwrap_err().to_string();
    assert!(e.contains("unknown file type '.py'") && e.contains(".vtu"), "{e}");
}
