#!/usr/bin/env python3
"""Distributed rendering on paper: frame time and memory per rank for meshes and rank counts past
this machine, from a model fitted to `benches/mpi.sh`'s measurements and a stated network.

    python3 benches/mpi_model.py [--bench target/mpi-bench] [--cores 32] [--gbps 100] [--latency-us 2]

The model (one rank per node, `--cores` cores each, every rank running the same walk as measured):
- a ray through the whole mesh takes S(M) = S0 (M / M0)^(1/3) tet steps (fitted: the 1M- and 5M-tet
  grids give 58.7 and 101.2 steps per ray at 1024^2, the cube root within 1%);
- a rank walks its share of the steps at the measured per-core rate, plus a cost per ray that meets
  its piece (the piece's screen footprint: P / N^(2/3) rays for bisection pieces) and a box test for
  every other ray;
- a ray crosses about N^(1/3) bisection pieces: so many runs per pixel, N^(1/3) / N of them per rank;
- each rank sends every owner 4 bytes per pixel of the owner's tiles (the run counts, dense) and 48
  bytes per run; the all-to-all takes bytes / bandwidth + N latencies; compositing costs the measured
  time per owned pixel and per run; rank 0 gathers 16 bytes per pixel through its one link;
- memory per rank: the measured peak bytes per tet of a 2-rank run, times its tets, plus the deep image
  (8 + 4 bytes per pixel for the offsets and counts, 48 per run) and the messages both ways.
"""
import argparse
import json
from pathlib import Path

# Fitted on this project's VM (2 cores), `benches/mpi.sh` at 1024^2, commit in benches/RESULTS.md.
FIT = {
    "m0": 975_560,  # tets of the grid the steps per ray are measured on
    "steps_per_ray_m0": 58.7,
    "steps_per_core_s": 8.6e6,  # a 2-rank run's walk, each rank on one core
    "hit_ray_s": 1.0e-6,  # per ray that meets the rank's piece (entry search, runs kept), per core
    "miss_ray_s": 2.0e-8,  # per ray that misses it (bounding box), per core
    "composite_pixel_s": 9e-9,
    "composite_run_s": 9e-9,
    "peak_bytes_per_tet": 154.0,  # 5M tets on 2 ranks: 385 MB per rank for 2.5M tets
}


def fit_from(bench: Path):
    """Refit the rates from benches/mpi.sh's JSON where they are there."""
    fit = dict(FIT)
    single, two = bench / "single58.json", bench / "n2-58.json"
    if single.exists() and two.exists():
        s, d = json.loads(single.read_text()), json.loads(two.read_text())
        fit["steps_per_ray_m0"] = s["tet_steps"] / s["rays"]
        fit["m0"] = s["tets"]
        fit["steps_per_core_s"] = sum(r["tet_steps"] for r in d["ranks"]) / sum(r["render_ms"] / 1e3 for r in d["ranks"])
    big = bench / "n2-100.json"
    if big.exists():
        d = json.loads(big.read_text())
        fit["peak_bytes_per_tet"] = max(r["peak_memory_bytes"] / r["tets"] for r in d["ranks"])
    return fit


def frame(tets, ranks, side, fit, cores, gbps, latency):
    pixels = side * side
    bandwidth = gbps / 8 * 1e9
    steps = pixels * fit["steps_per_ray_m0"] * (tets / fit["m0"]) ** (1 / 3)
    hit_rays = pixels / ranks ** (2 / 3)
    walk = (steps / ranks / fit["steps_per_core_s"] + hit_rays * fit["hit_ray_s"] + (pixels - hit_rays) * fit["miss_ray_s"]) / cores
    runs = pixels * ranks ** (1 / 3) / ranks  # per rank, sent and received alike
    sent = 4 * pixels + 48 * runs
    exchange = sent / bandwidth + ranks * latency
    composite = (pixels / ranks * fit["composite_pixel_s"] + runs * fit["composite_run_s"]) / cores
    gather = 16 * pixels / bandwidth + ranks * latency
    memory = fit["peak_bytes_per_tet"] * tets / ranks + 12 * pixels + 48 * runs + 2 * sent
    total = walk + exchange + composite + gather
    return walk, exchange, composite, gather, total, sent, memory


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bench", type=Path, default=Path("target/mpi-bench"))
    p.add_argument("--cores", type=int, default=32, help="cores per rank (one rank per node)")
    p.add_argument("--gbps", type=float, default=100.0, help="link bandwidth, Gb/s")
    p.add_argument("--latency-us", type=float, default=2.0)
    a = p.parse_args()
    fit = fit_from(a.bench)
    print(f"Fitted: {fit['steps_per_ray_m0']:.1f} steps per ray at {fit['m0']:,} tets, {fit['steps_per_core_s'] / 1e6:.1f} M steps/s per core, "
          f"{fit['peak_bytes_per_tet']:.0f} peak bytes per tet; network {a.gbps:g} Gb/s, {a.latency_us:g} us; {a.cores} cores per rank.\n")
    print("| tets | ranks | image | walk ms | exchange ms | composite ms | gather ms | frame ms | exchange + composite + gather | MB sent / rank | GB / rank |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for tets in (1e9, 1e10):
        for ranks in (64, 256, 1024):
            for side in (1024, 4096):
                walk, ex, comp, gather, total, sent, memory = frame(tets, ranks, side, fit, a.cores, a.gbps, a.latency_us * 1e-6)
                print(f"| {tets:.0e} | {ranks} | {side}^2 | {walk * 1e3:.0f} | {ex * 1e3:.1f} | {comp * 1e3:.1f} | {gather * 1e3:.1f} | {total * 1e3:.0f} | "
                      f"{100 * (ex + comp + gather) / total:.0f}% | {sent / 1e6:.0f} | {memory / 1e9:.1f} |")


if __name__ == "__main__":
    main()
