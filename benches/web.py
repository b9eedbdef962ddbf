#!/usr/bin/env python3
"""The web page's speed against the command line's, on this machine (a benchmark, not a test).

For post.vtk and a 976k-tet grid (`tetvr generate grid --cells 58`), in headless Chromium with the
page's defaults (the CPU walk in WebAssembly; SwiftShader's WebGPU is slower): the time from opening
the page to its first picture, and the preparation (read, face adjacency, scene and table, renderer
with its BVH) against `tetvr render` of a tiny image, whose wall time is all preparation. Fastest of
`--runs`, page and CLI interleaved; the CLI both on every core and on one (the page has one).

    python3 benches/web.py [--runs 3] [--size 512x512] [TETVR_BINARY]   (after web/build.sh)
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "web"))
import check  # noqa: E402
from provenance import commit, machine  # noqa: E402

ROOT = check.ROOT


def cli_prepare_ms(tetvr, mesh, threads):
    """`tetvr render` of an 8 x 8 image: all but a sliver of it is reading and preparing."""
    env = dict(os.environ, **({"RAYON_NUM_THREADS": str(threads)} if threads else {}))
    start = time.perf_counter()
    subprocess.run([tetvr, "render", mesh, "--size", "8x8", "-o", "/tmp/tetvr-web-bench.png"], check=True, capture_output=True, env=env)
    return (time.perf_counter() - start) * 1e3


def page_run(browser, address, name, size):
    w, h = size
    browser.call("Page.navigate", session=True, url=f"{address}?url=meshes/{name}&width={w}&height={h}")
    state = check.wait(browser, 0, 0, timeout=600)
    if state["errors"]:
        sys.exit(f"{name}: the page said {state['errors']}")
    first = browser.evaluate("window.tetvrPage.firstFrameMs")
    return first, state["stats"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tetvr", nargs="?", default=os.path.join(ROOT, "target/release/tetvr"))
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--size", default="512x512")
    args = ap.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    work = os.path.join(ROOT, "target/web-bench")
    meshes = os.path.join(work, "meshes")
    os.makedirs(meshes, exist_ok=True)
    shutil.copy(os.path.join(os.environ.get("TETVR_DATA", os.path.join(ROOT, "../shared/data")), "post.vtk"), meshes)
    grid = os.path.join(meshes, "grid58.vtu")
    if not os.path.exists(grid):
        subprocess.run([args.tetvr, "generate", "-o", grid, "grid", "--cells", "58"], check=True, capture_output=True)
    server, address = check.serve(args.tetvr, os.path.join(ROOT, "web/dist"), meshes)
    browser = check.Browser(os.path.join(work, "chromium.log"), webgpu=False)
    rows = []
    try:
        for name in ["post.vtk", "grid58.vtu"]:
            best = {"first": 1e30, "prepare": 1e30, "frame": 1e30, "cli": 1e30, "cli1": 1e30}
            for _ in range(args.runs):
                first, stats = page_run(browser, address, name, size)
                p = stats["preparation"]
                best["first"] = min(best["first"], first)
                best["prepare"] = min(best["prepare"], p["read_ms"] + p["adjacency_ms"] + p["scene_ms"] + p["renderer_ms"])
                best["frame"] = min(best["frame"], stats["ms"])
                best["cli"] = min(best["cli"], cli_prepare_ms(args.tetvr, os.path.join(meshes, name), None))
                best["cli1"] = min(best["cli1"], cli_prepare_ms(args.tetvr, os.path.join(meshes, name), 1))
            rows.append((name, stats["stats"]["tets"], best, p))
    finally:
        browser.close()
        server.kill()
    version = subprocess.run([os.environ.get("CHROMIUM") or shutil.which("chromium"), "--version"], capture_output=True, text=True).stdout.strip()
    print(f"{time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC, {machine()}, {version}, commit {commit()}, {size[0]}x{size[1]}, fastest of {args.runs}\n")
    print("| mesh | tets | page: first picture | page: prepare (read, adjacency, scene, renderer) | CLI prepare, all cores / 1 core | page / CLI | page frame |")
    print("|---|---|---|---|---|---|---|")
    for name, tets, b, p in rows:
        print(f"| {name} | {tets:,} | {b['first']:.0f} ms | {b['prepare']:.0f} ms ({p['read_ms']:.0f} + {p['adjacency_ms']:.0f} + {p['scene_ms']:.0f} + {p['renderer_ms']:.0f}) | "
              f"{b['cli']:.0f} / {b['cli1']:.0f} ms | {b['prepare'] / b['cli']:.2f}x / {b['prepare'] / b['cli1']:.2f}x | {b['frame']:.0f} ms |")
    print(json.dumps({"rows": [{"mesh": n, "tets": t, **b} for n, t, b, _ in rows]}))


if __name__ == "__main__":
    main()
