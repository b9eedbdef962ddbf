#!/usr/bin/env bash
# What the Morton renumbering (`--mesh-order morton`) gives against the file's order: on the
# default scene, post.vtk, kiefer (../shared/data), generated grids of 976k and 5M tets, and the
# 976k grid shuffled (benches/shuffle_mesh.py, where PYTHON has meshio: the worst file order),
# CPU ray casting and projection at SIZE, each frame the fastest of FRAMES after a warm-up, the two
# orders alternating ROUNDS times so that both see the same machine. Prints a Markdown table: the
# frame in each order, the speed-up, whether the tet steps (ray casting) or fragments (projection)
# are the same, the picture's difference, what the renumbering costs once per scene, and what
# `--mesh-order auto` (the default) chose.
#
#   benches/mesh_order.sh                 512 x 512, fastest of 3 frames, 2 rounds
#   SIZE=1024x1024 ROUNDS=3 benches/mesh_order.sh
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=benches/common.sh
source benches/common.sh
SIZE=${SIZE:-512x512}
FRAMES=${FRAMES:-3}
ROUNDS=${ROUNDS:-2}
PYTHON=${PYTHON:-python3}
cargo build --release --quiet
TETVR=target/release/tetvr
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
DATA=../shared/data
"$TETVR" generate -o "$OUT/grid58.vtu" grid --cells 58 >/dev/null
"$TETVR" generate -o "$OUT/grid100.vtu" grid --cells 100 >/dev/null
scenes=("default||")
[ -f "$DATA/post.vtk" ] && scenes+=("post.vtk|$DATA/post.vtk|")
[ -f "$DATA/kiefer/dataset.vtu" ] && scenes+=("kiefer|$DATA/kiefer/dataset.vtu|--cell-to-point")
scenes+=("grid 976k|$OUT/grid58.vtu|" "grid 5M|$OUT/grid100.vtu|")
if "$PYTHON" benches/shuffle_mesh.py "$OUT/grid58.vtu" "$OUT/shuffled58.vtu" 2>/dev/null; then
  scenes+=("grid 976k shuffled|$OUT/shuffled58.vtu|")
fi

echo "$(machine), CPU, $SIZE, fastest of $FRAMES frames, $ROUNDS rounds alternating"
echo
echo "| scene | tets | method | file order ms | Morton ms | speed-up | same steps | picture RMSE | renumbering ms | bytes per tet kept | auto chose |"
echo "|---|---:|---|---:|---:|---:|---|---:|---:|---:|---|"
for scene in "${scenes[@]}"; do
  scene_input "$scene"
  for method in raycast project; do
    declare -A best=()
    for _ in $(seq "$ROUNDS"); do
      for order in file morton; do
        "$TETVR" render "${input[@]}" --method "$method" --size "$SIZE" --frames "$FRAMES" --mesh-order "$order" -o "$OUT/$order.exr" --stats "$OUT/$order.json" >/dev/null 2>&1
        ms=$(stat "$OUT/$order.json" ms 1)
        if faster "$ms" "${best[$order]:-}"; then
          best[$order]=$ms
        fi
      done
    done
    count=tet_steps
    [ "$method" = project ] && count=fragments
    same=no
    [ "$(stat "$OUT/file.json" $count)" = "$(stat "$OUT/morton.json" $count)" ] && same=yes
    rmse=$("$TETVR" diff "$OUT/file.exr" "$OUT/morton.exr" --json | python3 -c 'import json,sys; print("%.1e" % json.load(sys.stdin)["rmse"])')
    tets=$(stat "$OUT/morton.json" tets)
    per_tet=$(python3 -c "import sys; print('%.1f' % (float(sys.argv[1]) / float(sys.argv[2])))" "$(stat "$OUT/morton.json" mesh_order.bytes)" "$tets")
    speedup=$(python3 -c "import sys; print('%.2fx' % (float(sys.argv[1]) / float(sys.argv[2])))" "${best[file]}" "${best[morton]}")
    "$TETVR" render "${input[@]}" --method "$method" --size 8x8 -o "$OUT/auto.png" --stats "$OUT/auto.json" >/dev/null 2>&1
    echo "| $name | $tets | $method | ${best[file]} | ${best[morton]} | $speedup | $same | $rmse | $(stat "$OUT/morton.json" mesh_order.ms 0) | $per_tet | $(stat "$OUT/auto.json" mesh_order.order) |"
    unset best
  done
done
