"""PyVista and meshio: grids converted both ways give the picture of the same grid loaded from a file."""

import numpy as np
import pytest

import tetvr
from conftest import need

pv = need("pyvista")


def mixed_grid():
    """A hexahedron, a wedge, a pyramid and a tet sharing faces, with a point and a cell field."""
    points = np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1],  # hexahedron
         [2, 0, 0], [2, 1, 0], [2, 0, 1], [2, 1, 1],  # wedge to the right
         [0.5, 0.5, 2.0],  # pyramid apex on top
         [0.5, -1.0, 0.5]],  # tet in front
        dtype=float,
    )
    cells = np.array([8, 0, 1, 2, 3, 4, 5, 6, 7, 6, 1, 8, 10, 2, 9, 11, 5, 4, 5, 6, 7, 12, 4, 0, 1, 5, 13])
    types = np.array([pv.CellType.HEXAHEDRON, pv.CellType.WEDGE, pv.CellType.PYRAMID, pv.CellType.TETRA], dtype=np.uint8)
    grid = pv.UnstructuredGrid(cells, types, points)
    grid.point_data["height"] = points[:, 2] + 0.3 * points[:, 0]
    grid.cell_data["block"] = np.arange(4, dtype=float)
    return grid


def hex_grid():
    grid = pv.ImageData(dimensions=(6, 5, 4), spacing=(0.5, 0.4, 0.3)).cast_to_unstructured_grid()
    grid.point_data["wave"] = np.sin(3 * grid.points[:, 0]) * np.cos(2 * grid.points[:, 1]) + grid.points[:, 2]
    return grid


@pytest.mark.parametrize("make", [hex_grid, mixed_grid], ids=["hexahedra", "mixed"])
def test_from_pyvista_is_the_picture_of_the_file(tmp_path, make):
    grid = make()
    path = tmp_path / "grid.vtu"
    grid.save(path)
    field = grid.point_data.keys()[0]
    from_file = tetvr.load(path).render(field, size=(64, 48), context="outline")
    converted = tetvr.Mesh.from_pyvista(grid)
    assert set(converted.fields) == set(grid.point_data.keys()) | set(grid.cell_data.keys())
    image = converted.render(field, size=(64, 48), context="outline")
    assert tetvr.diff(image, from_file)["max_abs"] == 0.0
    assert image.stats["lost_rays"] == 0


@pytest.mark.parametrize("make", [hex_grid, mixed_grid], ids=["hexahedra", "mixed"])
def test_to_pyvista_and_back_keeps_the_tets_points_and_fields(make):
    mesh = tetvr.Mesh.from_pyvista(make())
    grid = mesh.to_pyvista()
    assert grid.n_cells == mesh.n_tets and set(grid.celltypes) == {pv.CellType.TETRA}
    back = tetvr.Mesh.from_pyvista(grid)
    np.testing.assert_array_equal(back.tets, mesh.tets)
    np.testing.assert_allclose(back.points, mesh.points)
    for name, values in mesh.fields.items():
        np.testing.assert_array_equal(back.fields[name], values)
    field = mesh.point_fields[0]
    assert tetvr.diff(back.render(field, size=(32, 32)), mesh.render(field, size=(32, 32)))["max_abs"] == 0.0


def test_an_isosurface_to_pyvista():
    surface = tetvr.Mesh.from_pyvista(hex_grid()).isosurface("wave", 0.4)
    poly = surface.to_pyvista()
    assert poly.n_points == len(surface.vertices) and poly.n_cells == len(surface.triangles)
    np.testing.assert_allclose(poly.point_data["Normals"], surface.normals)


def test_from_meshio_is_the_picture_of_the_file(tmp_path):
    meshio = need("meshio")
    grid = mixed_grid()
    m = meshio.Mesh(
        grid.points,
        [("hexahedron", [[0, 1, 2, 3, 4, 5, 6, 7]]), ("wedge", [[1, 8, 10, 2, 9, 11]]), ("pyramid", [[4, 5, 6, 7, 12]]), ("tetra", [[4, 0, 1, 5]]), ("triangle", [[0, 1, 2]])],
        point_data={"height": np.asarray(grid.point_data["height"])},
        cell_data={"block": [[0.0], [1.0], [2.0], [3.0], [9.0]]},
    )
    path = tmp_path / "m.vtu"
    m.write(path)
    from_file = tetvr.load(path)
    converted = tetvr.Mesh.from_meshio(m)
    np.testing.assert_array_equal(converted.fields["block"], from_file.fields["block"])
    assert tetvr.diff(converted.render("height", size=(48, 48)), from_file.render("height", size=(48, 48)))["max_abs"] == 0.0
