#!/usr/bin/env bash
# tetvr under MPI side by side with ParaView's pvbatch under MPI (IceT compositing), on the same mesh
# (the 976k-tet wavelet grid) at 1 and 2 ranks. Every picture is scored against tetvr's f64 reference
# rendered in VTK's conventions (extinction = opacity / unit, colours blended as given) with a white
# colour map over black, so each pixel is its opacity in both programs; each error is also drawn as a
# heat map (OUT/heat-*.png) to show seams.
#
#   apt-get install -y paraview python3-paraview xvfb openmpi-bin    # once, about 3 minutes
#   benches/paraview.sh                                              # about 10 minutes on 2 cores
#
# Environment: CELLS (the grid's cubes per axis), SIZE, OUT, MAPPERS (';'-separated ParaView mappers),
# TETVR (a binary built with --features mpi). ParaView redistributes the data over a k-d tree before
# every translucent render by itself (since 5.9); 5.11's Python offers no switch to turn that off, so
# every ParaView row includes it. ParaView reads the 4-piece .pvtu tetvr reads and, because its
# redistribution of those pieces can crash (a row says so), the same mesh as one .vtu too.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-target/paraview-bench}
SIZE=${SIZE:-512x512}
CELLS=${CELLS:-58}
MAPPERS=${MAPPERS:-Projected tetra;Bunyk ray cast}
MPIEXEC=(mpiexec --oversubscribe --allow-run-as-root)
mkdir -p "$OUT"
if [ -z "${TETVR:-}" ]; then
    cargo build --release --quiet --features mpi
    TETVR=target/release/tetvr
fi
MESH=$OUT/grid$CELLS.pvtu
WHOLE=$OUT/grid$CELLS.vtu
[ -f "$MESH" ] || "$TETVR" generate -o "$MESH" grid --cells "$CELLS" --parts 4 >&2
[ -f "$WHOLE" ] || "$TETVR" generate -o "$WHOLE" grid --cells "$CELLS" >&2

read -r lo hi < <("$TETVR" info "$MESH" --json | python3 -c "import json,sys; f=json.load(sys.stdin)['fields'][0]; print(f['min'], f['max'])")
# tetvr's default opacity unit for this mesh (from its mean chord): the length both programs use.
"$TETVR" render "$MESH" --field f --size 8x8 -o "$OUT/unit.png" --stats "$OUT/unit.json" >&2
unit=$(python3 -c "import json; print(json.load(open('$OUT/unit.json'))['opacity_unit'])")
python3 -c "import json; print(json.dumps({'RGBPoints': [$lo, 1, 1, 1, $hi, 1, 1, 1], 'Points': [$lo, 0, 0.5, 0, $hi, 0.6, 0.5, 0]}))" > "$OUT/white.json"
common=(--field f --tf "$OUT/white.json" --opacity-unit "$unit" --opacity-model vtk --compositing display --background 0,0,0 --no-legend --size "$SIZE")
echo "tetvr's f64 reference ..." >&2
"$TETVR" render "$MESH" "${common[@]}" --reference -o "$OUT/reference.png" --stats "$OUT/reference.json" >&2

# "RMSE | max" of a picture against the reference, in 8-bit levels, and its heat map.
score() { "$TETVR" diff "$1" "$OUT/reference.png" --heatmap "$OUT/heat-$(basename "$1")" | awk '{printf "%.2f | %.1f", $2 * 255, $5 * 255}'; }
ms_of() { python3 -c "import json,sys; print(round(json.loads(sys.argv[1])['ms']))" "$1"; }

rows=()
for n in 1 2; do
    if [ "$n" = 1 ]; then run=("$TETVR"); else run=("${MPIEXEC[@]}" -n "$n" "$TETVR"); fi
    "${run[@]}" render "$MESH" "${common[@]}" -o "$OUT/tetvr-$n.png" --stats "$OUT/tetvr-$n.json" >&2
    rows+=("| tetvr ray casting, .pvtu | $n | $(ms_of "$(cat "$OUT/tetvr-$n.json")") | $(score "$OUT/tetvr-$n.png") |")
    IFS=';' read -ra mappers <<< "$MAPPERS"
    for mapper in "${mappers[@]}"; do
        for input in "$MESH" "$WHOLE"; do
            kind=${input##*.}
            tag=$(echo "$mapper" | tr ' ' '-' | tr 'A-Z' 'a-z')-$n-$kind
            echo "ParaView $mapper on $n ranks, $input ..." >&2
            # A few percent of X connections to a fresh Xvfb fail on these machines: try again then.
            for attempt in 1 2 3; do
                line=$(timeout 900 xvfb-run -a "${MPIEXEC[@]}" -n "$n" pvbatch benches/paraview_mpi.py "$input" f "$lo" "$hi" "$unit" "$OUT/reference.json" "$SIZE" "$mapper" "$OUT/$tag.png" 2>"$OUT/$tag.log" | grep '^{' || true)
                grep -q "bad X server connection" "$OUT/$tag.log" || break
            done
            if [ -z "$line" ]; then
                why=$(grep -o -m1 'SIGSEGV\|Traceback' "$OUT/$tag.log" || echo "no frame")
                rows+=("| ParaView $mapper, .$kind | $n | failed: $why ($tag.log) | - | - |")
                continue
            fi
            rows+=("| ParaView $mapper, .$kind | $n | $(ms_of "$line") | $(score "$OUT/$tag.png") |")
        done
    done
done
echo "| renderer | ranks | frame ms | RMSE vs f64 reference (of 255) | max error (of 255) |"
echo "|---|---:|---:|---:|---:|"
printf '%s\n' "${rows[@]}"
