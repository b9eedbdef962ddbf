"""numpy in and out: the arrays a mesh is built from come back as they went in."""

import numpy as np
import pytest

import tetvr
from conftest import need


def two_tets():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], dtype=np.float64)
    tets = np.array([[0, 1, 2, 3], [1, 2, 3, 4]])
    return points, tets


@pytest.mark.parametrize("point_dtype", [np.float32, np.float64])
@pytest.mark.parametrize("index_dtype", [np.int32, np.int64, np.uint32])
def test_points_tets_and_fields_round_trip(point_dtype, index_dtype):
    points, tets = two_tets()
    points = points.astype(point_dtype) + 1000.0  # far from the origin: the mesh keeps f32 offsets
    mesh = tetvr.Mesh(points, tets.astype(index_dtype), point_data={"p": np.arange(5, dtype=point_dtype)}, cell_data={"c": np.array([7.0, 8.0])})
    assert mesh.n_points == 5 and mesh.n_tets == 2
    np.testing.assert_allclose(mesh.points, points.astype(np.float64), atol=1e-9)
    assert mesh.points.dtype == np.float64
    # tetvr orients every tet positively, so corners may come back swapped
    assert mesh.tets.dtype == np.uint32
    assert [sorted(t) for t in mesh.tets.tolist()] == [sorted(t) for t in tets.tolist()]
    np.testing.assert_array_equal(mesh.fields["p"], np.arange(5, dtype=np.float32))
    np.testing.assert_array_equal(mesh.fields["c"], [7.0, 8.0])
    assert mesh.point_fields == ("p",) and mesh.cell_fields == ("c",)


def test_tets_and_fields_are_read_only_views_and_points_a_copy():
    points, tets = two_tets()
    mesh = tetvr.Mesh(points, tets, point_data={"p": np.arange(5.0)})
    for array in (mesh.tets, mesh.fields["p"]):
        assert not array.flags.writeable and not array.flags.owndata
        with pytest.raises(ValueError):
            array[0] = 0
    assert mesh.points.flags.writeable
    mesh.points[0, 0] = 99.0  # a copy: the mesh is unchanged
    assert mesh.points[0, 0] == 0.0


def test_a_vector_field_is_kept_as_its_magnitude_as_the_readers_keep_it():
    points, tets = two_tets()
    mesh = tetvr.Mesh(points, tets, point_data={"v": np.tile([3.0, 4.0, 0.0], (5, 1))})
    np.testing.assert_allclose(mesh.fields["v"], 5.0)


def test_hexahedra_are_split_into_tets_as_a_file_reader_splits_them(tmp_path):
    pv = need("pyvista")
    grid = pv.ImageData(dimensions=(3, 3, 3)).cast_to_unstructured_grid()
    grid.point_data["x"] = grid.points[:, 0]
    path = tmp_path / "hexes.vtu"
    grid.save(path)
    from_file = tetvr.load(path)
    from_arrays = tetvr.Mesh(grid.points, np.asarray(grid.cells), np.asarray(grid.celltypes), point_data={"x": grid.points[:, 0]})
    np.testing.assert_array_equal(from_arrays.tets, from_file.tets)
    np.testing.assert_array_equal(from_arrays.points, from_file.points)


def test_an_m_by_k_array_with_one_cell_type():
    # one hexahedron as an (1, 8) array with its type
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=float)
    mesh = tetvr.Mesh(points, np.arange(8).reshape(1, 8), cell_types=[12])
    assert mesh.n_tets in (5, 6)
    assert np.isclose(mesh.quality()["volume"].sum(), 1.0)


def test_quality_has_every_metric_per_tet(post):
    mesh = tetvr.load(post)
    quality = mesh.quality()
    assert set(quality) == {"volume", "radius_ratio", "min_dihedral", "max_dihedral", "edge_ratio"}
    assert all(v.shape == (mesh.n_tets,) and v.dtype == np.float64 for v in quality.values())
    assert (quality["min_dihedral"] < 5).sum() == 1975  # the README's count of post.vtk's slivers
