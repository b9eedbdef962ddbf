#!/usr/bin/env bash
# Instructions per tet step (ray casting) and per fragment (projection), counted by Valgrind's
# cachegrind on one thread, with its simulated cache misses: what a frame costs in work rather than
# in time, so that a change to the walk can be judged on any machine. The frame's own count is the
# difference between a run of three frames (a warm-up and two) and a run of one, so the load, the
# adjacency, the BVH and the table are left out. Both mesh orders (`--mesh-order`).
#
#   benches/instructions.sh               the 976k-tet wavelet grid at 128 x 128
#   CELLS=27 SIZE=256x256 benches/instructions.sh
#
# Needs valgrind (apt-get install valgrind). Slow: about a minute a row.
set -euo pipefail
cd "$(dirname "$0")/.."
CELLS=${CELLS:-58}
SIZE=${SIZE:-128x128}
command -v valgrind >/dev/null || { echo "benches/instructions.sh needs valgrind: apt-get install valgrind" >&2; exit 2; }
cargo build --release --quiet
TETVR=target/release/tetvr
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
"$TETVR" generate -o "$OUT/grid.vtu" grid --cells "$CELLS" >/dev/null

# Cachegrind's totals of one render: "instructions D1-misses LL-misses", and its stats in $OUT/$1.json.
counted() {
  local name=$1
  shift
  RAYON_NUM_THREADS=1 valgrind --tool=cachegrind --cache-sim=yes --cachegrind-out-file="$OUT/$name.cg" \
    "$TETVR" render "$OUT/grid.vtu" --size "$SIZE" -o "$OUT/$name.png" --stats "$OUT/$name.json" "$@" >/dev/null 2>"$OUT/$name.log"
  python3 - "$OUT/$name.cg" <<'EOF'
import sys
events, summary = None, None
for line in open(sys.argv[1]):
    if line.startswith("events:"):
        events = line.split()[1:]
    elif line.startswith("summary:"):
        summary = dict(zip(events, map(int, line.split()[1:])))
d1 = summary["D1mr"] + summary["D1mw"]
ll = summary["DLmr"] + summary["DLmw"]
print(summary["Ir"], d1, ll)
EOF
}

echo "tetvr $(git rev-parse --short HEAD), $(date -u +%F), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), one thread under cachegrind, $CELLS^3 x 5 tets, $SIZE"
echo
echo "| method | mesh order | per frame: instructions | unit | instructions per unit | D1 misses per unit | LL misses per unit |"
echo "|---|---|---:|---|---:|---:|---:|"
for method in raycast project; do
  unit=tet_steps
  [ "$method" = project ] && unit=fragments
  for order in file morton; do
    read -r ir1 d11 ll1 < <(counted one --method "$method" --mesh-order "$order")
    read -r ir3 d13 ll3 < <(counted three --method "$method" --mesh-order "$order" --frames 2)
    python3 - "$OUT/one.json" "$unit" "$method" "$order" "$ir1" "$ir3" "$d11" "$d13" "$ll1" "$ll3" <<'EOF'
import json, sys
stats, unit, method, order = json.load(open(sys.argv[1])), sys.argv[2], sys.argv[3], sys.argv[4]
ir1, ir3, d11, d13, ll1, ll3 = map(int, sys.argv[5:])
n = stats[unit]
frame = (ir3 - ir1) / 2
print(f"| {method} | {order} | {frame / 1e6:.0f} M | {n} {unit.replace('_', ' ')} | {frame / n:.0f} | {(d13 - d11) / 2 / n:.2f} | {(ll3 - ll1) / 2 / n:.3f} |")
EOF
  done
done
