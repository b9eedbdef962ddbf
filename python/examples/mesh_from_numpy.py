"""A mesh built in numpy: a cube of 16 x 16 x 16 hexahedra with a Gaussian blob, split into tets by tetvr,
rendered from a VTK-style camera and measured against the f64 reference."""

import numpy as np

import tetvr

n = 17  # points per axis
axis = np.linspace(-1.0, 1.0, n)
x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
points = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
index = np.arange(n**3).reshape(n, n, n)
# each cube's 8 corners in VTK's hexahedron order
c = index[:-1, :-1, :-1].ravel()
dx, dy, dz = n * n, n, 1
hexes = np.column_stack([c, c + dx, c + dx + dy, c + dy, c + dz, c + dx + dz, c + dx + dy + dz, c + dy + dz])
blob = np.exp(-4.0 * (points**2).sum(axis=1))

mesh = tetvr.Mesh(points, hexes, cell_types=np.full(len(hexes), 12), point_data={"blob": blob})
print(mesh)
camera = tetvr.Camera(position=(3.0, -4.0, 2.5), focal_point=(0.0, 0.0, 0.0), view_up=(0.0, 0.0, 1.0), view_angle=30.0)
fast = mesh.render("blob", camera=camera, size=(256, 256), iso=[(0.5, "orange", 0.6)])
truth = mesh.render("blob", camera=camera, size=(256, 256), iso=[(0.5, "orange", 0.6)], reference=True)
print("against the f64 reference:", tetvr.diff(fast, truth))
fast.save("mesh_from_numpy.png")
print("mesh_from_numpy.png:", fast.summary)
