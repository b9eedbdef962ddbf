#!/usr/bin/env bash
# Distributed rendering benchmark: the wavelet grids of 1M and 5M tets as 4-piece .pvtu files,
# rendered at 1024x1024 by one process and by 2 MPI ranks (4, oversubscribed, for correctness only
# where the machine has fewer cores), and a Markdown table of frame time, each rank's walk, wait,
# exchange, compositing and gather, bytes sent and peak memory per rank against the single process,
# and the picture's error against the single process's.
#
#   benches/mpi.sh                         the full table (about 3 minutes on this project's 2-core VM)
#   CELLS=24 SIZE=256x256 benches/mpi.sh   a quick run
#
# Environment: CELLS (cubes per axis, 5 tets per cube), SIZE, RANKS (timed), CHECK_RANKS (checked for
# correctness only), BACKEND (cpu, or gpu: every process walks on the GPU, ranks sharing it), OUT
# (work folder), TETVR (a binary built with --features mpi).
set -euo pipefail
cd "$(dirname "$0")/.."
CELLS=${CELLS:-58 100}
SIZE=${SIZE:-1024x1024}
RANKS=${RANKS:-2}
CHECK_RANKS=${CHECK_RANKS:-4}
BACKEND=${BACKEND:-cpu}
OUT=${OUT:-target/mpi-bench}
mkdir -p "$OUT"
if [ -z "${TETVR:-}" ]; then
    echo "building (release, features mpi) ..." >&2
    cargo build --release --quiet --features mpi
    TETVR=target/release/tetvr
fi
MPIEXEC=(mpiexec --oversubscribe --allow-run-as-root)

# Peak resident memory (MB) of a command, from GNU time; the command's own output to stderr.
peak_mb() { /usr/bin/time -f "%M" -o "$OUT/time.txt" "$@" >&2; echo $(( $(tail -1 "$OUT/time.txt") / 1024 )); }

rows=()
for c in $CELLS; do
    mesh="$OUT/grid$c.pvtu"
    [ -f "$mesh" ] || "$TETVR" generate -o "$mesh" grid --cells "$c" --parts 4 >&2
    echo "one process, $mesh ..." >&2
    single_mb=$(peak_mb "$TETVR" render "$mesh" --backend "$BACKEND" --size "$SIZE" --early-termination 1 -o "$OUT/single$c.exr" --stats "$OUT/single$c.json")
    "$TETVR" render "$mesh" --backend "$BACKEND" --size "$SIZE" -o "$OUT/single-et$c.exr" --stats "$OUT/single-et$c.json" >&2
    rows+=("$c 1 $single_mb - $OUT/single$c.json $OUT/single-et$c.json")
    for n in $RANKS $CHECK_RANKS; do
        echo "$n ranks, $mesh ..." >&2
        "${MPIEXEC[@]}" -n "$n" "$TETVR" render "$mesh" --backend "$BACKEND" --size "$SIZE" -o "$OUT/n$n-$c.exr" --stats "$OUT/n$n-$c.json" >&2
        rmse=$("$TETVR" diff "$OUT/n$n-$c.exr" "$OUT/single$c.exr" | awk '{print $2}')
        timed=yes
        [[ " $CHECK_RANKS " == *" $n "* ]] && timed=no
        rows+=("$c $n $single_mb $rmse $OUT/n$n-$c.json $timed")
    done
done

python3 - "${rows[@]}" <<'EOF'
import json, sys
print("| tets | ranks | frame ms | walk ms (max rank) | wait ms | exchange ms | composite ms | gather ms | exchange + composite + gather | MB sent / rank | peak MB / rank | of one process's | runs / pixel (max) | RMSE vs 1 process | lost rays |")
print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for row in sys.argv[1:]:
    c, n, single_mb, rmse, stats, extra = row.split()
    s = json.load(open(stats))
    if n == "1":
        et = json.load(open(extra))
        print(f"| {s['tets']:,} | 1 | {s['ms']:.0f} ({et['ms']:.0f} with early termination) | {s['ms']:.0f} | - | - | - | - | - | - | {single_mb} | 100% | - | - | {s['lost_rays']} |")
        continue
    r = s["ranks"]
    peak = max(x["peak_memory_bytes"] for x in r) / 2**20
    comp = max(x["composite_ms"] for x in r) + max(x["gather_ms"] for x in r) + max(x["exchange_ms"] for x in r)
    note = "" if extra == "yes" else " (oversubscribed: correctness only)"
    print(f"| {s['tets']:,} | {n}{note} | {s['ms']:.0f} | {max(x['render_ms'] for x in r):.0f} | {max(x['wait_ms'] for x in r):.0f} | {max(x['exchange_ms'] for x in r):.0f} | "
          f"{max(x['composite_ms'] for x in r):.0f} | {max(x['gather_ms'] for x in r):.0f} | {100 * comp / s['ms']:.0f}% | {max(x['bytes_sent'] for x in r) / 1e6:.1f} | {peak:.0f} | "
          f"{100 * peak / int(single_mb):.0f}% | {max(x['max_runs_per_pixel'] for x in r)} | {float(rmse):.1e} | {sum(x['lost_rays'] for x in r)} |")
EOF
