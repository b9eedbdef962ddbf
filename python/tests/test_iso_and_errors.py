"""Isosurfaces equal to `tetvr iso`'s, and every bad array refused with tetvr.Error."""

import json

import numpy as np
import pytest

import tetvr
from conftest import gpu_or_skip


@pytest.mark.parametrize("values", [[150.0], [120.0, 180.0, 240.0]])
def test_isosurface_counts_are_the_clis(cli, tmp_path, values):
    flags = [a for v in values for a in ("--value", str(v))]
    done = cli("iso", "--field", "f", *flags, "-o", tmp_path / "cli.ply", "--json")
    theirs = json.loads(done.stdout)
    surface = tetvr.default_scene().isosurface("f", values)
    ours = surface.stats
    assert (len(surface.triangles), len(surface.vertices)) == (theirs["triangles"], theirs["vertices"])
    assert ours["closed"] == theirs["closed"] and ours["area"] == pytest.approx(theirs["area"], rel=1e-12)
    assert sorted(set(surface.surface_of.tolist())) == list(range(len(values)))
    surface.save(tmp_path / "py.ply")
    assert (tmp_path / "py.ply").read_bytes() == (tmp_path / "cli.ply").read_bytes()


def test_isosurface_of_a_file_and_with_the_interval_tree(cli, tmp_path, post):
    done = cli("iso", post, "--field", "Pressure", "--value", "0.3", "--index", "-o", tmp_path / "cli.ply", "--json")
    theirs = json.loads(done.stdout)
    surface = tetvr.load(post).isosurface("Pressure", 0.3, index=True)
    assert len(surface.triangles) == theirs["triangles"] and surface.stats["indexed"]
    assert np.allclose(np.linalg.norm(surface.normals, axis=1), 1.0, atol=1e-5)


def test_the_gpu_extracts_the_cpus_surface(post):
    gpu_or_skip()
    mesh = tetvr.load(post)
    cpu, gpu = mesh.isosurface("Pressure", [0.2, 0.4]), mesh.isosurface("Pressure", [0.2, 0.4], backend="gpu")
    # the bound tests/gpu_iso.rs states: the same triangles, vertices within 4 f32 ulps of the extent
    np.testing.assert_array_equal(cpu.triangles, gpu.triangles)
    extent = np.abs(mesh.points - mesh.points.mean(axis=0)).max()
    np.testing.assert_allclose(gpu.vertices, cpu.vertices, rtol=0, atol=4 * np.finfo(np.float32).eps * extent * 2)


def test_isosurface_errors_name_the_problem(kiefer):
    mesh = tetvr.load(kiefer)
    with pytest.raises(tetvr.Error, match="cell field"):
        mesh.isosurface("Equivalent (von-Mises) Stress (psi)", 10.0)
    with pytest.raises(tetvr.Error, match="no field"):
        mesh.isosurface("nope", 1.0)
    with pytest.raises(tetvr.Error, match="at least one"):
        tetvr.default_scene().isosurface("f", [])
    with pytest.raises(tetvr.Error, match="finite"):
        tetvr.default_scene().isosurface("f", [float("nan")])


POINTS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TET = np.array([[0, 1, 2, 3]])


@pytest.mark.parametrize(
    "arguments,message",
    [
        (dict(points=np.zeros((4, 2)), cells=TET), r"points: expected shape \(N, 3\)"),
        (dict(points=np.zeros(12), cells=TET), r"points: expected shape \(N, 3\)"),
        (dict(points=np.array([["a", "b", "c"]] * 4), cells=TET), "points: expected numbers"),
        (dict(points=POINTS, cells=TET.astype(float)), "cells: expected integer indices"),
        (dict(points=POINTS, cells=np.array([[0, 1, 2]])), r"tets of shape \(M, 4\)"),
        (dict(points=POINTS, cells=np.array([[0, 1, 2, 4]])), "point index 4 out of range"),
        (dict(points=POINTS, cells=np.array([[0, 1, -2, 3]])), "negative"),
        (dict(points=np.vstack([POINTS[:3], [np.nan, 0, 1]]), cells=TET), "NaN|not finite"),
        (dict(points=np.vstack([POINTS[:3], [np.inf, 0, 1]]), cells=TET), "inf|not finite"),
        (dict(points=POINTS, cells=TET, point_data={"p": [1.0, 2.0]}), "point field 'p': 2 values for 4 points"),
        (dict(points=POINTS, cells=TET, cell_data={"c": [1.0, 2.0]}), "cell field 'c': 2 values for 1 cells"),
        (dict(points=POINTS, cells=TET, point_data={"p": [1.0, np.nan, 0, 0]}), "not finite"),
        (dict(points=POINTS, cells=TET, point_data={"p": ["x"] * 4}), "expected numbers"),
        (dict(points=POINTS, cells=TET, cell_types=[10, 10]), "1 cells for 2 cell types"),
        (dict(points=POINTS, cells=np.array([4, 0, 1, 2]), cell_types=[10]), "claims 4 nodes"),
        (dict(points=POINTS, cells=np.array([4, 0, 1, 2, 3, 9]), cell_types=[10]), "after the last"),
        (dict(points=POINTS, cells=np.array([4, 0, 1, 2, 3]), cell_types=[42]), "42"),
        (dict(points=POINTS, cells=np.array([3, 0, 1, 2]), cell_types=[10]), "cell 0"),
        (dict(points=POINTS, cells=TET, cell_types=[300]), "not a VTK cell type"),
        (dict(points=POINTS, cells=np.zeros((0, 4), dtype=int)), "no volume cells"),
    ],
)
def test_bad_arrays_raise_tetvr_error(arguments, message):
    with pytest.raises(tetvr.Error, match=message):
        tetvr.Mesh(**arguments)


def test_load_errors_are_the_readers_one_line_messages(tmp_path):
    bad = tmp_path / "bad.vtu"
    bad.write_text("<VTKFile type='UnstructuredGrid'><UnstructuredGrid><Piece NumberOfPoints='x'")
    for path, message in [(tmp_path / "missing.vtu", "missing.vtu"), (bad, "bad.vtu"), (tmp_path / "mesh.xyz", "xyz")]:
        with pytest.raises(tetvr.Error, match=message) as caught:
            tetvr.load(path)
        assert "\n" not in str(caught.value)
    with pytest.raises(tetvr.Error, match="time or step"):
        tetvr.load(tmp_path / "x.pvd", time=1.0, step=2)
