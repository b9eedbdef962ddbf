"""Extract isosurfaces of the default scene's wavelet with Marching Tetrahedra and hand them to
PyVista (if installed) or write them as PLY."""

import tetvr

mesh = tetvr.default_scene()
values = [120.0, 200.0]
surface = mesh.isosurface("f", values)
print(surface, "closed:", surface.stats["closed"], "area:", round(surface.stats["area"], 3))
surface.save("isosurface.ply")
try:
    poly = surface.to_pyvista()
    print("pyvista:", poly.n_points, "points,", poly.n_cells, "triangles")
except ImportError:
    print("pyvista is not installed; wrote isosurface.ply")
