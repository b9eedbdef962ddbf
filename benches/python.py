"""The Python layer's cost: its overhead on a render (conversions and the call) and the memory of
Mesh(points, tets) against the CLI's for the same mesh. Run from the repository root after
`pip install ./python` and `cargo build --release`:

    python benches/python.py [--renders 7]

Prints a Markdown table; figures depend on the machine (name it when quoting them)."""

import argparse
import pathlib
import resource
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time

import numpy as np

import tetvr

ROOT = pathlib.Path(__file__).resolve().parents[1]
KIEFER = ROOT.parent / "shared" / "data" / "kiefer" / "dataset.vtu"
CLI = ROOT / "target" / "release" / "tetvr"
STRESS = "Equivalent (von-Mises) Stress (psi)"


def overhead(renders: int):
    """Median wall time of mesh.render(512 x 512).array on kiefer from a numpy mesh, against the
    library's own wall time inside the call."""
    loaded = tetvr.load(KIEFER)
    points, tets, stress = loaded.points, np.array(loaded.tets), np.array(loaded.fields[STRESS])
    start = time.perf_counter()
    mesh = tetvr.Mesh(points, tets, cell_data={STRESS: stress})
    build_ms = (time.perf_counter() - start) * 1e3
    mesh.render(size=(512, 512))  # the first builds and keeps the face adjacency
    walls, library = [], []
    for _ in range(renders):
        start = time.perf_counter()
        image = mesh.render(size=(512, 512))
        array = image.array
        walls.append((time.perf_counter() - start) * 1e3)
        library.append(image.library_ms)
        assert array.shape == (512, 512, 4)
    wall, lib = statistics.median(walls), statistics.median(library)
    return build_ms, wall, lib


PEAK = textwrap.dedent(
    """
    import numpy as np, tetvr

    def status(key):
        return next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith(key + ":")) / 1024

    def peak_of(make):
        # the peak resident memory `make` adds to what is resident now (the peak is reset first)
        open("/proc/self/clear_refs", "w").write("5")
        before = status("VmRSS")
        kept = make()
        return status("VmHWM") - before, kept
    """
)


def python_peaks(grid: str, points: str, tets: str):
    """In a fresh Python: the peak memory `tetvr.load(grid)` adds (the CLI's reader, in-process), and
    the peak `tetvr.Mesh(points, tets)` adds with the arrays already in memory."""
    script = PEAK + textwrap.dedent(
        f"""
        loaded, _ = peak_of(lambda: tetvr.load({grid!r}, fields=[]))
        arrays = (np.load({points!r}), np.load({tets!r}))
        built, mesh = peak_of(lambda: tetvr.Mesh(*arrays))
        print(loaded, built, mesh.n_tets)
        """
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout.split()
    return float(out[0]), float(out[1]), int(out[2])


def cli_peak_mb(path: str) -> float:
    done = subprocess.run(["/usr/bin/time", "-f", "%M", str(CLI), "info", path], capture_output=True, text=True, check=True)
    return int(done.stderr.strip().split("\n")[-1]) / 1024


def memory(cells: int):
    """Mesh(points, tets) of a generated grid against reading the same grid from a .vtu as the CLI
    does, and `tetvr info`'s whole peak (reading, face adjacency, percentiles)."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        grid = tmp / "grid.vtu"
        subprocess.run([str(CLI), "generate", "grid", "--cells", str(cells), "-o", str(grid)], check=True, capture_output=True)
        mesh = tetvr.load(grid, fields=[])
        np.save(tmp / "p.npy", mesh.points)
        np.save(tmp / "t.npy", np.array(mesh.tets, dtype=np.int64))
        loaded, built, tets = python_peaks(str(grid), str(tmp / "p.npy"), str(tmp / "t.npy"))
        return tets, built, loaded, cli_peak_mb(str(grid))


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--renders", type=int, default=7)
    parser.add_argument("--cells", type=int, default=58, help="grid cubes per axis for the memory figure (58: 975,560 tets)")
    args = parser.parse_args()
    build_ms, wall, lib = overhead(args.renders)
    tets, built_mb, loaded_mb, info_mb = memory(args.cells)
    print("| measure | value |\n|---|---|")
    print(f"| kiefer (56,786 tets) Mesh(points, tets, cell_data) from numpy | {build_ms:.1f} ms |")
    print(f"| kiefer 512 x 512 render from Python: wall, median of {args.renders} | {wall:.1f} ms |")
    print(f"| the same inside the library (scene, renderer, frame) | {lib:.1f} ms |")
    print(f"| Python overhead (conversions, the call, the array view) | {wall - lib:.2f} ms = {100 * (wall - lib) / lib:.2f}% |")
    print(f"| grid {args.cells}^3 x 5 ({tets:,} tets, int64 tets): peak memory Mesh(points, tets) adds | {built_mb:.0f} MB |")
    print(f"| the same grid read from its .vtu as the CLI reads it (tetvr.load): peak it adds | {loaded_mb:.0f} MB |")
    print(f"| ratio | {built_mb / loaded_mb:.2f}x |")
    print(f"| `tetvr info grid.vtu`, the whole process (reading, face adjacency, percentiles) | {info_mb:.0f} MB |")


if __name__ == "__main__":
    main()
