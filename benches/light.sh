#!/usr/bin/env bash
# What light costs and how far its per-vertex shadows are from the truth, on the default scene,
# post.vtk and kiefer (../shared/data; kiefer's cell field through --cell-to-point):
#   - the frame unlit, shaded (--shade) and shaded with shadows (--shade --shadows, the light pass
#     built once and reused: `tetvr render --frames F` reports the median frame), on the CPU, and
#     the light pass's own milliseconds and shadow rays (`light_ms` in the stats);
#   - the shadowed picture's error against the brute-force truth (`--reference`: a shadow ray traced
#     from every quadrature node, independent of the per-vertex light), at a smaller size, as the
#     reference is slow.
# The light is 40 degrees right of the view and 35 above it. Prints a Markdown table.
#
#   benches/light.sh                   512 x 512 frames, 96 x 96 errors, 5 frames
#   SIZE=1024x1024 FRAMES=3 benches/light.sh
set -euo pipefail
cd "$(dirname "$0")/.."
SIZE=${SIZE:-512x512}
ERROR_SIZE=${ERROR_SIZE:-96x96}
FRAMES=${FRAMES:-5}
cargo build --release --quiet
TETVR=target/release/tetvr
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
DATA=../shared/data
scenes=("default||")
[ -f "$DATA/post.vtk" ] && scenes+=("post.vtk|$DATA/post.vtk|Pressure")
[ -f "$DATA/kiefer/dataset.vtu" ] && scenes+=("kiefer|$DATA/kiefer/dataset.vtu|Equivalent (von-Mises) Stress (psi) --cell-to-point")
LIGHT=(--light 40,35)

# The median frame's milliseconds of a render's stats.
frame_ms() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print("%.0f" % d.get("median_ms", d["ms"]))' "$1"; }
# The light pass's milliseconds and shadow rays.
light_pass() { python3 -c 'import json,sys; l=json.load(open(sys.argv[1]))["light"]; print("%.0f | %d" % (l["light_ms"], l["light_rays"]))' "$1"; }

echo "tetvr $(git rev-parse --short HEAD), $(date -u +%F), $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)), CPU ray casting, frames $SIZE (median of $FRAMES), errors $ERROR_SIZE"
echo
echo "| scene | unlit ms | shaded ms | shadowed ms | shadowed / unlit | light pass ms | shadow rays | shadows vs truth RMSE | max |"
echo "|---|---|---|---|---|---|---|---|---|"
for scene in "${scenes[@]}"; do
  IFS='|' read -r name file field <<<"$scene"
  input=()
  if [ -n "$file" ]; then
    # The field's name may hold spaces; a trailing option rides along after it.
    input=("$file" --field "${field% --cell-to-point}")
    [[ "$field" == *"--cell-to-point" ]] && input+=(--cell-to-point)
  fi
  run() { "$TETVR" render "${input[@]}" --size "$SIZE" --frames "$FRAMES" "$@" >/dev/null 2>&1; }
  run -o "$OUT/unlit.png" --stats "$OUT/unlit.json"
  run --shade "${LIGHT[@]}" -o "$OUT/shaded.png" --stats "$OUT/shaded.json"
  run --shade --shadows "${LIGHT[@]}" -o "$OUT/shadowed.png" --stats "$OUT/shadowed.json"
  small() { "$TETVR" render "${input[@]}" --size "$ERROR_SIZE" --shade --shadows "${LIGHT[@]}" "$@" >/dev/null 2>&1; }
  small -o "$OUT/approx.exr"
  small --reference -o "$OUT/truth.exr"
  error=$("$TETVR" diff "$OUT/approx.exr" "$OUT/truth.exr" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); print("%.1e | %.1e" % (d["rmse"], d["max_abs"]))')
  u=$(frame_ms "$OUT/unlit.json"); s=$(frame_ms "$OUT/shaded.json"); l=$(frame_ms "$OUT/shadowed.json")
  ratio=$(python3 -c "print('%.2f' % ($l / $u))")
  echo "| $name | $u | $s | $l | $ratio | $(light_pass "$OUT/shadowed.json") | $error |"
done
