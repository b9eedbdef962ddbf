#!/usr/bin/env python3
"""tetvr against VTK on the same scene, measured side by side in one run.

The same mesh file, field, transfer function, opacity unit, background and camera (position, focal
point, view-up, view angle) are rendered by VTK's vtkUnstructuredGridVolumeRayCastMapper,
vtkProjectedTetrahedraMapper and vtkUnstructuredGridVolumeZSweepMapper and by tetvr's ray caster and
projection, and contoured by vtkContour3DLinearGrid and `tetvr iso`. Runs are interleaved (tetvr, VTK,
tetvr, ...) so the machine's drift hits both. Every picture is scored against tetvr's f64 reference
rendered in VTK's conventions (`--opacity-model vtk --compositing display`: extinction = opacity /
unit, colours blended as given), twice: with a white colour map over black, where each pixel is its
opacity whatever the colour convention, and with a five-point cool-warm map.

Set-up on Debian 12, once (about 2 minutes):
    apt-get install -y libosmesa6
    python3 -m venv target/vtk-venv && target/vtk-venv/bin/pip install vtk numpy pillow
    cargo build --release
Run (offscreen Mesa, no X server; the script sets VTK_DEFAULT_OPENGL_WINDOW itself):
    target/vtk-venv/bin/python benches/vtk_compare.py [--quick] [--cells 27 58 100] [--size 512] [--runs 5]
The full run takes 98k, 976k and 5M tets, fastest of 5; --quick the first two, fastest of 3 (still
interleaved), for a check between changes. --cells and --runs override either.
Writes OUT/vtk_compare.md and OUT/vtk_compare.json (OUT: target/vtk-compare), every picture scored as a
PNG there, and prints the table.
Frame times are one frame each, the fastest of --runs, without what each program builds once per mesh:
tetvr's `ms` (its stats) leaves out loading, the adjacency, the BVH and the table; VTK's timed Render()
is the second on its window, after a first that builds the mapper's structures.
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")

import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402
import vtk  # noqa: E402
from vtk.util import numpy_support  # noqa: E402
from provenance import commit, machine  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
# Moreland's cool-warm at five points, as given (display space): both programs read the same values.
COOL_WARM = [[0.230, 0.299, 0.754], [0.552, 0.690, 0.996], [0.866, 0.866, 0.866], [0.958, 0.603, 0.482], [0.706, 0.016, 0.150]]
MAX_OPACITY = 0.6


def run(cmd):
    out = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))}\n{out.stderr}")
    return out.stdout


def colour_map(name, lo, hi, path):
    """A ParaView colour map JSON for tetvr; the same points feed VTK."""
    colours = [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]] if name == "white" else COOL_WARM
    xs = [lo + (hi - lo) * k / (len(colours) - 1) for k in range(len(colours))]
    rgb = [v for x, c in zip(xs, colours) for v in [x, *c]]
    path.write_text(json.dumps({"RGBPoints": rgb, "Points": [lo, 0.0, 0.5, 0.0, hi, MAX_OPACITY, 0.5, 0.0]}))
    return list(zip(xs, colours))


def read_png(path):
    """The red, green and blue of an 8-bit PNG in 0..1 (written over black: premultiplied colour)."""
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64) / 255.0


def score(image, truth):
    d = np.abs(image - truth)
    return float(np.sqrt((d ** 2).mean())), float(d.max())


class Tetvr:
    def __init__(self, binary, mesh, size, out):
        self.binary, self.mesh, self.size, self.out = binary, mesh, size, out

    def render(self, name, tf, camera, unit, extra):
        png, stats = self.out / f"{name}.png", self.out / f"{name}.json"
        cmd = [self.binary, "render", self.mesh, "--field", "f", "--tf", tf, "--size", f"{self.size}x{self.size}",
               "--background", "0,0,0", "--no-legend", "--context", "none", "--opacity-model", "vtk",
               "--compositing", "display", "--iso", "1e30", "-o", png, "--stats", stats]
        if unit is not None:
            cmd += ["--opacity-unit", repr(unit)]
        if camera is not None:
            cmd += ["--position", ",".join(map(repr, camera["position"])), "--focal-point", ",".join(map(repr, camera["focal_point"])),
                    "--view-up", ",".join(map(repr, camera["view_up"])), "--view-angle", repr(camera["view_angle"])]
        run(cmd + extra)
        return read_png(png), json.loads(stats.read_text())

    def iso(self, value, runs):
        best = None
        for _ in range(runs):
            s = json.loads(run([self.binary, "iso", self.mesh, "--field", "f", "--value", repr(value), "-o", self.out / "iso.ply", "--json"]))
            best = s if best is None or s["ms"] < best["ms"] else best
        return best


class Vtk:
    def __init__(self, mesh, size):
        reader = vtk.vtkXMLUnstructuredGridReader()
        reader.SetFileName(str(mesh))
        reader.Update()
        self.grid = reader.GetOutput()
        self.grid.GetPointData().SetActiveScalars("f")
        self.size = size

    def render(self, mapper_name, points, lo, hi, unit, camera):
        ctf = vtk.vtkColorTransferFunction()
        for x, (r, g, b) in points:
            ctf.AddRGBPoint(x, r, g, b)
        otf = vtk.vtkPiecewiseFunction()
        otf.AddPoint(lo, 0.0)
        otf.AddPoint(hi, MAX_OPACITY)
        prop = vtk.vtkVolumeProperty()
        prop.SetColor(ctf)
        prop.SetScalarOpacity(otf)
        prop.SetScalarOpacityUnitDistance(unit)
        prop.SetInterpolationTypeToLinear()
        prop.ShadeOff()
        if mapper_name == "raycast":
            mapper = vtk.vtkUnstructuredGridVolumeRayCastMapper()
            mapper.SetAutoAdjustSampleDistances(0)
            mapper.SetImageSampleDistance(1.0)
        elif mapper_name == "projected":
            mapper = vtk.vtkProjectedTetrahedraMapper()
        else:
            mapper = vtk.vtkUnstructuredGridVolumeZSweepMapper()
            mapper.SetAutoAdjustSampleDistances(0)
            mapper.SetImageSampleDistance(1.0)
        mapper.SetInputData(self.grid)
        volume = vtk.vtkVolume()
        volume.SetMapper(mapper)
        volume.SetProperty(prop)
        renderer = vtk.vtkRenderer()
        renderer.SetBackground(0.0, 0.0, 0.0)
        renderer.AddVolume(volume)
        window = vtk.vtkRenderWindow()
        window.SetOffScreenRendering(1)
        window.AddRenderer(renderer)
        window.SetSize(self.size, self.size)
        cam = renderer.GetActiveCamera()
        cam.SetPosition(*camera["position"])
        cam.SetFocalPoint(*camera["focal_point"])
        cam.SetViewUp(*camera["view_up"])
        cam.SetViewAngle(camera["view_angle"])
        renderer.ResetCameraClippingRange()
        window.Render()
        # A modified volume makes every mapper draw again rather than reuse its last image.
        volume.Modified()
        t0 = time.perf_counter()
        window.Render()
        ms = (time.perf_counter() - t0) * 1e3
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(window)
        grab.ReadFrontBufferOff()
        grab.Update()
        pixels = numpy_support.vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())
        image = pixels.reshape(self.size, self.size, -1)[::-1, :, :3].astype(np.float64) / 255.0
        window.Finalize()
        return image, ms

    def iso(self, value, runs):
        best = None
        for _ in range(runs):
            contour = vtk.vtkContour3DLinearGrid()
            contour.SetInputData(self.grid)
            contour.SetInputArrayToProcess(0, 0, 0, vtk.vtkDataObject.FIELD_ASSOCIATION_POINTS, "f")
            contour.SetValue(0, value)
            contour.SetComputeNormals(True)
            t0 = time.perf_counter()
            contour.Update()
            ms = (time.perf_counter() - t0) * 1e3
            triangles = contour.GetOutput().GetNumberOfCells()
            best = (ms, triangles) if best is None or ms < best[0] else best
        return best


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="98k and 976k tets, fastest of 3 (the full run adds 5M and takes the fastest of 5)")
    ap.add_argument("--cells", type=int, nargs="+", help="grid cubes per axis (5 tets each): 27 -> 98k tets, 58 -> 976k, 100 -> 5M")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--runs", type=int, help="timed frames per program and method, interleaved (the fastest counts)")
    ap.add_argument("--out", type=Path, default=ROOT / "target" / "vtk-compare")
    ap.add_argument("--tetvr", type=Path, default=ROOT / "target" / "release" / "tetvr")
    args = ap.parse_args()
    args.cells = args.cells or ([27, 58] if args.quick else [27, 58, 100])
    args.runs = args.runs or (3 if args.quick else 5)
    if not args.tetvr.exists():
        sys.exit(f"{args.tetvr} is not built: run `cargo build --release` first (or pass --tetvr)")
    args.out.mkdir(parents=True, exist_ok=True)
    vtk.vtkSMPTools.SetBackend("STDThread")
    provenance = f"{time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC, {machine()}, tetvr commit {commit()}, VTK {vtk.vtkVersion.GetVTKVersion()} (SMP {vtk.vtkSMPTools.GetBackend()})"
    rows = []
    for cells in args.cells:
        mesh = args.out / f"grid{cells}.vtu"
        if not mesh.exists():
            run([args.tetvr, "generate", "-o", mesh, "grid", "--cells", cells])
        t = Tetvr(args.tetvr, mesh, args.size, args.out)
        v = Vtk(mesh, args.size)
        lo, hi = v.grid.GetPointData().GetArray("f").GetRange()
        tets = v.grid.GetNumberOfCells()
        for tf_name in ["white", "cool-warm"]:
            tf = args.out / f"{tf_name}.json"
            points = colour_map(tf_name, lo, hi, tf)
            # tetvr frames the mesh and picks the opacity unit; VTK then gets that camera and unit.
            truth, ref = t.render(f"ref{cells}-{tf_name}", tf, None, None, ["--reference"])
            camera, unit = ref["camera"], ref["opacity_unit"]
            best = {}
            for _ in range(args.runs):
                for name, extra in [("tetvr raycast", []), ("tetvr project", ["--method", "project"])]:
                    image, stats = t.render(f"{name.split()[1]}{cells}-{tf_name}", tf, camera, unit, extra)
                    if name not in best or stats["ms"] < best[name][0]:
                        best[name] = (stats["ms"], image)
                for name in ["raycast", "projected", "zsweep"]:
                    image, ms = v.render(name, points, lo, hi, unit, camera)
                    key = f"VTK {name}"
                    if key not in best or ms < best[key][0]:
                        best[key] = (ms, image)
            base = {k: best[k][0] for k in ("tetvr raycast", "tetvr project")}
            for name, (ms, image) in best.items():
                Image.fromarray((image * 255.0 + 0.5).astype(np.uint8)).save(args.out / f"{name.replace(' ', '-')}-{tets}-{tf_name}.png")
                rmse, mx = score(image, truth)
                family = "tetvr raycast" if "ray" in name or "zsweep" in name else "tetvr project"
                rows.append({"tets": tets, "tf": tf_name, "method": name, "ms": ms, "vs_tetvr": ms / base[family], "rmse": rmse, "max": mx})
        value = lo + 0.6 * (hi - lo)
        ti = t.iso(value, args.runs)
        vms, vtri = v.iso(value, args.runs)
        rows.append({"tets": tets, "tf": "iso", "method": "tetvr iso", "ms": ti["ms"], "vs_tetvr": 1.0, "triangles": ti["triangles"]})
        rows.append({"tets": tets, "tf": "iso", "method": "VTK vtkContour3DLinearGrid", "ms": vms, "vs_tetvr": vms / ti["ms"], "triangles": vtri})
    lines = [f"# tetvr against VTK\n\n{provenance}; {args.size} x {args.size}, perspective; the wavelet on grids of 5 tets per cube;",
             "errors against tetvr's f64 reference in VTK's conventions, both as 8-bit PNGs (a difference of one level, 4e-3, is rounding);",
             "`ratio`: time over tetvr's (ray casters and ZSweep against tetvr's ray caster, projection against tetvr's projection).\n",
             "| tets | colour map | method | ms | ratio | RMSE | max | triangles |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        err = (f"{r['rmse']:.1e} | {r['max']:.1e}" if "rmse" in r else "- | -")
        lines.append(f"| {r['tets']:,} | {r['tf']} | {r['method']} | {r['ms']:.1f} | {r['vs_tetvr']:.2f} | {err} | {r.get('triangles', '-')} |")
    table = "\n".join(lines) + "\n"
    (args.out / "vtk_compare.md").write_text(table)
    (args.out / "vtk_compare.json").write_text(json.dumps({"provenance": provenance, "rows": rows}, indent=2))
    print(table)


if __name__ == "__main__":
    main()
