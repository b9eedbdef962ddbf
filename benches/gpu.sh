#!/usr/bin/env bash
# GPU benchmark, one call: builds tetvr (CPU + GPU, without TetGen so the binary needs no libtet),
# generates the wavelet grids of 1M, 5M and 35M tets, renders each at 1024x1024 on the GPU (a warm-up
# frame, then FRAMES frames: fastest and median) and on the CPU (for the picture and the speed-up),
# by ray casting and by cell projection in both visibility orders, extracts a mid-range and a sparse
# isosurface on both, and prints three Markdown tables:
# frame time, shader time (timestamp queries), rays or tets per second, lost and stuck rays, device
# bytes per tet, and the GPU picture's error against the CPU's.
#
#   benches/gpu.sh                                  the full table (about 5 minutes on 16 cores + one GPU)
#   CELLS="16 24" SIZE=128x128 FRAMES=2 benches/gpu.sh   a quick run (lavapipe, to try the script)
#
# Environment: CELLS (grid cubes per axis, 5 tets per cube), SIZE, FRAMES, OUT (work folder),
# CPU_FRAMES (CPU frames per mesh; 0 skips the CPU), ISO_RUNS (extractions per isovalue in one process:
# the fastest is kept), TETVR (a prebuilt binary instead of building).
set -euo pipefail
cd "$(dirname "$0")/.."
CELLS=${CELLS:-58 100 192}
SIZE=${SIZE:-1024x1024}
FRAMES=${FRAMES:-10}
CPU_FRAMES=${CPU_FRAMES:-1}
ISO_RUNS=${ISO_RUNS:-5}
OUT=${OUT:-target/gpu-bench}
export NODEVICE_SELECT=1
mkdir -p "$OUT"

if [ -z "${TETVR:-}" ]; then
    echo "building (release, features gpu) ..." >&2
    cargo build --release --quiet --no-default-features --features gpu
    TETVR=target/release/tetvr
fi
"$TETVR" devices >&2

rows=()
for c in $CELLS; do
    mesh="$OUT/grid$c.vtu"
    [ -f "$mesh" ] || { echo "generating $c^3 x 5 tets ..." >&2; "$TETVR" generate -o "$mesh" grid --cells "$c" >&2; }
    echo "GPU, $mesh ..." >&2
    "$TETVR" render "$mesh" --backend gpu --size "$SIZE" --frames "$FRAMES" -o "$OUT/gpu$c.exr" --stats "$OUT/gpu$c.json" >&2
    cpu_ms="-"
    error="-"
    if [ "$CPU_FRAMES" -gt 0 ]; then
        echo "CPU, $mesh ..." >&2
        "$TETVR" render "$mesh" --backend cpu --size "$SIZE" --frames "$CPU_FRAMES" -o "$OUT/cpu$c.exr" --stats "$OUT/cpu$c.json" >&2
        "$TETVR" diff "$OUT/gpu$c.exr" "$OUT/cpu$c.exr" --json > "$OUT/diff$c.json"
    fi
    for sort in mpvo centroid; do
        echo "GPU projection ($sort), $mesh ..." >&2
        "$TETVR" render "$mesh" --method project --sort "$sort" --backend gpu --size "$SIZE" --frames "$FRAMES" -o "$OUT/pgpu$sort$c.exr" --stats "$OUT/pgpu$sort$c.json" >&2
        if [ "$CPU_FRAMES" -gt 0 ]; then
            "$TETVR" render "$mesh" --method project --sort "$sort" --backend cpu --size "$SIZE" --frames "$CPU_FRAMES" -o "$OUT/pcpu$sort$c.exr" --stats "$OUT/pcpu$sort$c.json" >&2
            "$TETVR" diff "$OUT/pgpu$sort$c.exr" "$OUT/pcpu$sort$c.exr" --json > "$OUT/pdiff$sort$c.json"
        fi
    done
    # Isosurfaces: a mid-range value (the median vertex value) and a sparse one (the 98th
    # percentile: a small fraction of the cells), on the GPU and the CPU (a full scan on both).
    if command -v python3 >/dev/null; then
        read -r mid sparse < <("$TETVR" info "$mesh" --json | python3 -c 'import json,sys; p=json.load(sys.stdin)["fields"][0]["percentiles"]; print(p["p50"], p["p98"])')
        for which in mid sparse; do
            value=${!which}
            for backend in gpu cpu; do
                [ "$backend" = cpu ] && [ "$CPU_FRAMES" -eq 0 ] && continue
                echo "isosurface ($which, $value) on the $backend, $mesh ..." >&2
                "$TETVR" iso "$mesh" --field f --value "$value" --backend "$backend" --repeat "$ISO_RUNS" -o "$OUT/iso$backend$which$c.ply" --json > "$OUT/iso$backend$which$c.json"
            done
        done
    fi
    rows+=("$c")
done

# One table from the JSON the commands wrote (python3 where there is one, else the raw JSON).
if command -v python3 >/dev/null; then
    python3 - "$OUT" "$SIZE" "${rows[@]}" <<'EOF'
import json, os, sys
out, size, cells = sys.argv[1], sys.argv[2], sys.argv[3:]
def load(name):
    path = os.path.join(out, name)
    return json.load(open(path)) if os.path.exists(path) else None
first = load(f"gpu{cells[0]}.json")
print(f"\nGPU ray casting, {size}, wavelet grids (5 tets per cube), viridis, perspective, early termination 0.99")
print(f"adapter: {first['adapter']}\n")
print("| tets | frame ms (median) | shader ms | fps (shader) | M rays/s (shader) | M tet steps | lost | stuck | device B/tet | upload ms | CPU ms | GPU vs CPU RMSE / max |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for c in cells:
    g, cpu, d = load(f"gpu{c}.json"), load(f"cpu{c}.json"), load(f"diff{c}.json")
    shader = g.get("gpu_ms")
    t = shader if shader else g["ms"]
    cpu_ms = f"{cpu['ms']:.1f}" if cpu else "-"
    err = f"{d['rmse']:.1e} / {d['max_abs']:.1e}" if d else "-"
    shader_s = f"{shader:.2f}" if shader else "-"
    print(f"| {g['tets']:,} | {g['ms']:.2f} ({g.get('median_ms', g['ms']):.2f}) | {shader_s} | {1e3 / t:.1f} | {g['rays'] / t / 1e3:.1f} | {g['tet_steps'] / 1e6:.1f} "
          f"| {g['lost_rays']} | {g['stuck_rays']} | {g['device_bytes_per_tet']:.1f} | {g['upload_ms']:.0f} | {cpu_ms} | {err} |")
print(f"\nGPU cell projection, {size}: screen vertices (and an MPVO order) on the CPU (prepare ms); a centroid order sorted, the bins, classification and drawing on the GPU\n")
print("| tets | order | sorted on | frame ms (median) | prepare ms | sort ms | bin ms (GPU) | shader ms | M tets/s (shader) | fragments | device B/tet | CPU ms | GPU vs CPU RMSE / max |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for c in cells:
    for sort in ["mpvo", "centroid"]:
        g, cpu, d = load(f"pgpu{sort}{c}.json"), load(f"pcpu{sort}{c}.json"), load(f"pdiff{sort}{c}.json")
        if not g:
            continue
        shader = g.get("gpu_ms")
        t = shader if shader else g["ms"]
        cpu_ms = f"{cpu['ms']:.1f}" if cpu else "-"
        err = f"{d['rmse']:.1e} / {d['max_abs']:.1e}" if d else "-"
        shader_s = f"{shader:.2f}" if shader else "-"
        bin_s = f"{g['bin_gpu_ms']:.2f}" if g.get("bin_gpu_ms") is not None else "-"
        print(f"| {g['tets']:,} | {sort} | {g['sorted_on']} | {g['ms']:.1f} ({g.get('median_ms', g['ms']):.1f}) | {g['prepare_ms']:.1f} | {g['sort_ms']:.2f} | {bin_s} | {shader_s} | {g['tets'] / t / 1e3:.1f} "
              f"| {g['fragments']:,} | {g['device_bytes_per_tet']:.1f} | {cpu_ms} | {err} |")
print(f"\nGPU isosurfaces (Marching Tetrahedra, every tet scanned): the median and the 98th-percentile vertex value; transfers apart\n")
print("| tets | isovalue | triangles | crossed cells (about) | wall ms | shader ms (count + emit and sort + number + vertices) | download ms | upload ms (once) | device B/tet | CPU ms | same counts |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for c in cells:
    for which in ["mid", "sparse"]:
        g, cpu = load(f"isogpu{which}{c}.json"), load(f"isocpu{which}{c}.json")
        if not g:
            continue
        tets = load(f"gpu{c}.json")["tets"]
        stages = " + ".join(f"{x:.2f}" for x in g["stage_gpu_ms"]) if g.get("stage_gpu_ms") else "-"
        shader = f"{g['gpu_ms']:.2f} ({stages})" if g.get("gpu_ms") else "-"
        same = ("yes" if (g["triangles"], g["vertices"]) == (cpu["triangles"], cpu["vertices"]) else "NO") if cpu else "-"
        cpu_ms = f"{cpu['ms']:.1f}" if cpu else "-"
        print(f"| {tets:,} | {which} {g['isovalues'][0]:.4g} | {g['triangles']:,} | {g['triangles'] / 1.3 / tets:.1%} | {g['ms']:.1f} | {shader} | {g['download_ms']:.1f} | {g['upload_ms']:.0f} "
              f"| {g['device_bytes_per_tet']:.1f} | {cpu_ms} | {same} |")
EOF
else
    for c in "${rows[@]}"; do cat "$OUT/gpu$c.json"; [ -f "$OUT/diff$c.json" ] && cat "$OUT/diff$c.json"; done
fi
