#!/usr/bin/env bash
# What empty-space skipping (`--empty-space`) gives: CPU ray casting (METHOD=project: projection, its
# fragments counted for tet steps) at SIZE of the default scene (without its outline),
# post.vtk and kiefer (../shared/data) under viridis made transparent over the lower HIDE of the
# range (a ParaView colormap written here: opacity 0 up to HIDE, then a ramp to 0.8), every tet
# walked against the visible part only, each frame the fastest of FRAMES after a warm-up, the two
# alternating ROUNDS times. Prints a Markdown table: tet steps and frame time each way, the speed-up,
# the picture's difference, the hidden tets, the visible part's boundary faces (and of them those
# between a visible and a hidden tet, which decide `auto`), what building the
# skip costs (once per transfer function) and its bytes per tet.
#
#   benches/empty_space.sh                 512 x 512, the lower 90% hidden, fastest of 3, 2 rounds
#   HIDE=0.5 SIZE=1024x1024 benches/empty_space.sh
#   METHOD=project benches/empty_space.sh
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=benches/common.sh
source benches/common.sh
SIZE=${SIZE:-512x512}
FRAMES=${FRAMES:-3}
ROUNDS=${ROUNDS:-2}
HIDE=${HIDE:-0.9}
METHOD=${METHOD:-raycast}
count=tet_steps
[ "$METHOD" = project ] && count=fragments
cargo build --release --quiet
TETVR=target/release/tetvr
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
DATA=../shared/data
cat >"$OUT/hide.json" <<EOF
[{"Name": "viridis, transparent below $HIDE", "ColorSpace": "RGB",
  "RGBPoints": [0.0, 0.267, 0.005, 0.329, 0.5, 0.128, 0.567, 0.551, 1.0, 0.993, 0.906, 0.144],
  "Points": [0.0, 0.0, 0.5, 0.0, $HIDE, 0.0, 0.5, 0.0, 1.0, 0.8, 0.5, 0.0]}]
EOF
# The default scene without its outline (a context layer turns skipping off), with its isosurfaces.
scenes=("default, no outline||--context none")
[ -f "$DATA/post.vtk" ] && scenes+=("post.vtk|$DATA/post.vtk|")
[ -f "$DATA/kiefer/dataset.vtu" ] && scenes+=("kiefer|$DATA/kiefer/dataset.vtu|--cell-to-point")

echo "$(machine), CPU $METHOD, $SIZE, transparent below $HIDE of the range, fastest of $FRAMES frames, $ROUNDS rounds alternating"
echo
echo "| scene | tets | $count, every tet | $count, skipping | ms, every tet | ms, skipping | speed-up | picture RMSE | hidden tets | boundary faces (between visible and hidden) | build ms | bytes per tet |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for scene in "${scenes[@]}"; do
  scene_input "$scene"
  declare -A best=()
  for _ in $(seq "$ROUNDS"); do
    for mode in off on; do
      "$TETVR" render "${input[@]}" --tf "$OUT/hide.json" --size "$SIZE" --frames "$FRAMES" --method "$METHOD" --empty-space "$mode" -o "$OUT/$mode.exr" --stats "$OUT/$mode.json" >/dev/null 2>&1
      ms=$(stat "$OUT/$mode.json" ms 1)
      if faster "$ms" "${best[$mode]:-}"; then
        best[$mode]=$ms
      fi
    done
  done
  rmse=$("$TETVR" diff "$OUT/on.exr" "$OUT/off.exr" --json | python3 -c 'import json,sys; print("%.1e" % json.load(sys.stdin)["rmse"])')
  tets=$(stat "$OUT/on.json" tets)
  per_tet=$(python3 -c "import sys; print('%.2f' % (float(sys.argv[1]) / float(sys.argv[2])))" "$(stat "$OUT/on.json" empty_space.bytes)" "$tets")
  speedup=$(python3 -c "import sys; print('%.1fx' % (float(sys.argv[1]) / float(sys.argv[2])))" "${best[off]}" "${best[on]}")
  echo "| $name | $tets | $(stat "$OUT/off.json" $count) | $(stat "$OUT/on.json" $count) | ${best[off]} | ${best[on]} | $speedup | $rmse | $(stat "$OUT/on.json" empty_space.hidden_tets) | $(stat "$OUT/on.json" empty_space.faces) ($(stat "$OUT/on.json" empty_space.interface_faces)) | $(stat "$OUT/on.json" empty_space.build_ms 1) | $per_tet |"
  unset best
done
