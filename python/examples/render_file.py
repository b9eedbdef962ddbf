"""Load a mesh file and render its field, as `tetvr render FILE` would (default: kiefer's stress)."""

import pathlib
import sys

import tetvr

here = pathlib.Path(__file__).resolve().parent
path = sys.argv[1] if len(sys.argv) > 1 else here.parents[2] / "shared" / "data" / "kiefer" / "dataset.vtu"
mesh = tetvr.load(path)
print(mesh)
image = mesh.render(size=(400, 300), tf="cool-warm", range="p2:p98", context="outline")
image.save("render_file.png")
print("render_file.png:", image.summary)
