#!/usr/bin/env python3
"""Write a copy of a tet mesh with its points and tets in a random order (seed 1), and every point
field along: the worst file order, for benches/mesh_order.sh. Needs meshio and numpy.

    python3 benches/shuffle_mesh.py IN.vtu OUT.vtu
"""
import sys

import meshio
import numpy as np

mesh = meshio.read(sys.argv[1])
rng = np.random.default_rng(1)
points = rng.permutation(len(mesh.points))
new_index = np.empty_like(points)
new_index[points] = np.arange(len(points))
tets = mesh.cells_dict["tetra"]
tets = new_index[tets[rng.permutation(len(tets))]]
fields = {name: values[points] for name, values in mesh.point_data.items()}
meshio.write(sys.argv[2], meshio.Mesh(mesh.points[points], [("tetra", tets)], point_data=fields), binary=True)
