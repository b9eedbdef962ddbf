#!/usr/bin/env bash
# tetvr under MPI side by side with ParaView's pvbatch under MPI (IceT compositing), on the same
# 4-piece .pvtu (the 976k-tet wavelet grid benches/mpi.sh writes), at 1 and 2 ranks. Every picture is
# scored against tetvr's f64 reference rendered in VTK's conventions (extinction = opacity / unit,
# colours blended as given) with a white colour map over black, so each pixel is its opacity in both
# programs; each error is also drawn as a heat map (OUT/heat-*.png) to show seams.
#
#   apt-get install -y paraview python3-paraview xvfb openmpi-bin    # once, about 3 minutes
#   benches/paraview.sh                                              # about 4 minutes on 2 cores
#
# Environment: MESH (a .pvtu of point field f), SIZE, OUT, TETVR (a binary built with --features mpi).
# ParaView redistributes the pieces over a k-d tree before every translucent render by itself (since
# 5.9); 5.11's Python offers no switch to turn that off, so every ParaView row includes it.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-target/paraview-bench}
SIZE=${SIZE:-512x512}
MESH=${MESH:-target/mpi-bench/grid58.pvtu}
MPIEXEC=(mpiexec --oversubscribe --allow-run-as-root)
mkdir -p "$OUT"
if [ -z "${TETVR:-}" ]; then
    cargo build --release --quiet --features mpi
    TETVR=target/release/tetvr
fi
[ -f "$MESH" ] || "$TETVR" generate -o "$MESH" grid --cells 58 --parts 4 >&2

range=$("$TETVR" info "$MESH" --json | python3 -c "import json,sys; f=json.load(sys.stdin)['fields'][0]; print(f['min'], f['max'])")
read -r lo hi <<< "$range"
# tetvr's default opacity unit for this mesh (from its mean chord), as the length both programs use.
"$TETVR" render "$MESH" --field f --size 8x8 -o "$OUT/unit.png" --stats "$OUT/unit.json" >&2
unit=$(python3 -c "import json; print(json.load(open('$OUT/unit.json'))['opacity_unit'])")
python3 -c "import json; print(json.dumps({'RGBPoints': [$lo, 1, 1, 1, $hi, 1, 1, 1], 'Points': [$lo, 0, 0.5, 0, $hi, 0.6, 0.5, 0]}))" > "$OUT/white.json"
common=(--field f --tf "$OUT/white.json" --opacity-unit "$unit" --opacity-model vtk --compositing display --background 0,0,0 --no-legend --size "$SIZE")
echo "tetvr's f64 reference ..." >&2
"$TETVR" render "$MESH" "${common[@]}" --reference -o "$OUT/reference.png" --stats "$OUT/reference.json" >&2

rows=()
score() { "$TETVR" diff "$1" "$OUT/reference.png" --heatmap "$OUT/heat-$(basename "$1")" | awk '{printf "%.2f %.1f", $2 * 255, $5 * 255}'; }
for n in 1 2; do
    ms=$( { if [ "$n" = 1 ]; then "$TETVR" render "$MESH" "${common[@]}" -o "$OUT/tetvr-$n.png" --stats "$OUT/tetvr-$n.json"; \
          else "${MPIEXEC[@]}" -n "$n" "$TETVR" render "$MESH" "${common[@]}" -o "$OUT/tetvr-$n.png" --stats "$OUT/tetvr-$n.json"; fi; } >&2; \
          python3 -c "import json; print(round(json.load(open('$OUT/tetvr-$n.json'))['ms']))")
    rows+=("| tetvr ray casting (table) | $n | $ms | $(score "$OUT/tetvr-$n.png" | sed 's/ / | /') |")
    for mapper in "Projected tetra" "Z sweep" "Bunyk ray cast"; do
        tag=$(echo "$mapper" | tr ' ' '-' | tr 'A-Z' 'a-z')-$n
        echo "ParaView $mapper on $n ranks ..." >&2
        line=$(timeout 600 xvfb-run -a "${MPIEXEC[@]}" -n "$n" pvbatch benches/paraview_mpi.py "$MESH" f "$lo" "$hi" "$unit" "$OUT/reference.json" "$SIZE" "$mapper" "$OUT/$tag.png" 2>"$OUT/$tag.log" | grep '^{' || true)
        if [ -z "$line" ]; then
            rows+=("| ParaView $mapper | $n | failed (see $OUT/$tag.log) | - | - |")
            continue
        fi
        ms=$(python3 -c "import json; print(round(json.loads('''$line''')['ms']))")
        rows+=("| ParaView $mapper | $n | $ms | $(score "$OUT/$tag.png" | sed 's/ / | /') |")
    done
done
echo "| renderer | ranks | frame ms | RMSE vs f64 reference (of 255) | max error (of 255) |"
echo "|---|---:|---:|---:|---:|"
printf '%s\n' "${rows[@]}"
