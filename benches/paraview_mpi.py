"""One ParaView frame of a .pvtu's volume, for benches/paraview.sh: run by `pvbatch` (under
`mpiexec -n N` for N ranks: IceT composites them), with the transfer function, opacity unit, background
and camera tetvr rendered its reference with, so the two pictures compare pixel for pixel.

    pvbatch benches/paraview_mpi.py MESH.pvtu FIELD LO HI UNIT CAMERA.json WIDTHxHEIGHT MAPPER OUT.png

MAPPER: 'Projected tetra', 'Z sweep' or 'Bunyk ray cast'. Prints one JSON line on rank 0: the
mapper, the ranks, the fastest of three timed renders after a first (which builds the mapper's
structures and redistributes the data), in ms.
"""
import json
import sys
import time

from paraview import servermanager
from paraview.simple import ColorBy, CreateView, GetColorTransferFunction, GetOpacityTransferFunction, Render, SaveScreenshot, Show, XMLPartitionedUnstructuredGridReader, XMLUnstructuredGridReader

MAX_OPACITY = 0.6

mesh, field, lo, hi, unit, camera, size, mapper, out = sys.argv[1:10]
lo, hi, unit = float(lo), float(hi), float(unit)
width, height = (int(v) for v in size.split("x"))
cam = json.load(open(camera))["camera"]

reader = (XMLPartitionedUnstructuredGridReader if mesh.endswith(".pvtu") else XMLUnstructuredGridReader)(FileName=[mesh])
reader.PointArrayStatus = [field]
view = CreateView("RenderView")
view.ViewSize = [width, height]
view.OrientationAxesVisibility = 0
view.UseColorPaletteForBackground = 0
view.Background = [0.0, 0.0, 0.0]
display = Show(reader, view)
display.SetRepresentationType("Volume")
ColorBy(display, ("POINTS", field))
display.SelectMapper = mapper
display.ScalarOpacityUnitDistance = unit
lut = GetColorTransferFunction(field)
lut.RGBPoints = [lo, 1.0, 1.0, 1.0, hi, 1.0, 1.0, 1.0]
pwf = GetOpacityTransferFunction(field)
pwf.Points = [lo, 0.0, 0.5, 0.0, hi, MAX_OPACITY, 0.5, 0.0]
view.CameraPosition = cam["position"]
view.CameraFocalPoint = cam["focal_point"]
view.CameraViewUp = cam["view_up"]
view.CameraViewAngle = cam["view_angle"]
view.CameraParallelProjection = 0

Render(view)
times = []
for _ in range(3):
    start = time.perf_counter()
    Render(view)
    times.append((time.perf_counter() - start) * 1e3)
SaveScreenshot(out, view, ImageResolution=[width, height], TransparentBackground=0)
ranks = servermanager.vtkProcessModule.GetProcessModule().GetNumberOfLocalPartitions()
print(json.dumps({"mapper": mapper, "ranks": ranks, "ms": min(times)}))
