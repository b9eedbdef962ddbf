#!/usr/bin/env bash
# What light costs and how far its per-vertex shadows are from the truth, on the default scene,
# post.vtk and kiefer (../shared/data; kiefer's cell field through --cell-to-point):
#   - the frame unlit, shaded (--shade) and shaded with shadows (--shade --shadows, the light pass
#     built once and reused: `tetvr render --frames F` reports the median frame), on the CPU, and
#     the light pass's own milliseconds and shadow rays (`light_ms` in the stats);
#   - the shadowed picture's error against the brute-force truth (`--reference`: a shadow ray traced
#     from every quadrature node, independent of the per-vertex light), at a smaller size, as the
#     reference is slow.
# The light is 40 degrees right of the view and 35 above it. Then ambient occlusion
# (--ambient-occlusion R, R about an eighth of each mesh's diagonal, --ambient 0.5): the frame with
# and without it, the occlusion pass, and its error against the truth traced from every quadrature
# node (16 rays each: slower still, so at AO_ERROR_SIZE). Prints two Markdown tables.
#
#   benches/light.sh                   512 x 512 frames, 96 x 96 and 32 x 32 errors, 5 frames
#   SIZE=1024x1024 FRAMES=3 benches/light.sh
set -euo pipefail
cd "$(dirname "$0")/.."
SIZE=${SIZE:-512x512}
ERROR_SIZE=${ERROR_SIZE:-96x96}
AO_ERROR_SIZE=${AO_ERROR_SIZE:-32x32}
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
# A light pass's milliseconds and rays (`light` or `occlusion` in the stats).
light_pass() { python3 -c 'import json,sys; l=json.load(open(sys.argv[1]))[sys.argv[2]]; print("%.0f | %d" % (l["light_ms"], l["light_rays"]))' "$1" "${2:-light}"; }
# The error of the first picture against the second, "RMSE | max".
error_of() { "$TETVR" diff "$1" "$2" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); print("%.1e | %.1e" % (d["rmse"], d["max_abs"]))'; }
# The occlusion radius of each scene: about an eighth of its diagonal.
radius_of() { case "$1" in default) echo 0.4 ;; post.vtk) echo 1 ;; kiefer) echo 0.8 ;; esac; }
# The input flags of one scene ("name|file|field").
input_of() {
  IFS='|' read -r name file field <<<"$1"
  input=()
  if [ -n "$file" ]; then
    # The field's name may hold spaces; a trailing option rides along after it.
    input=("$file" --field "${field% --cell-to-point}")
    [[ "$field" == *"--cell-to-point" ]] && input+=(--cell-to-point)
  fi
  return 0
}

echo "tetvr $(git rev-parse --short HEAD), $(date -u +%F), $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)), CPU ray casting, frames $SIZE (median of $FRAMES), errors $ERROR_SIZE"
echo
echo "| scene | unlit ms | shaded ms | shadowed ms | shadowed / unlit | light pass ms | shadow rays | shadows vs truth RMSE | max |"
echo "|---|---|---|---|---|---|---|---|---|"
for scene in "${scenes[@]}"; do
  input_of "$scene"
  run() { "$TETVR" render "${input[@]}" --size "$SIZE" --frames "$FRAMES" "$@" >/dev/null 2>&1; }
  run -o "$OUT/unlit.png" --stats "$OUT/unlit.json"
  run --shade "${LIGHT[@]}" -o "$OUT/shaded.png" --stats "$OUT/shaded.json"
  run --shade --shadows "${LIGHT[@]}" -o "$OUT/shadowed.png" --stats "$OUT/shadowed.json"
  small() { "$TETVR" render "${input[@]}" --size "$ERROR_SIZE" --shade --shadows "${LIGHT[@]}" "$@" >/dev/null 2>&1; }
  small -o "$OUT/approx.exr"
  small --reference -o "$OUT/truth.exr"
  error=$(error_of "$OUT/approx.exr" "$OUT/truth.exr")
  u=$(frame_ms "$OUT/unlit.json"); s=$(frame_ms "$OUT/shaded.json"); l=$(frame_ms "$OUT/shadowed.json")
  ratio=$(python3 -c "print('%.2f' % ($l / $u))")
  echo "| $name | $u | $s | $l | $ratio | $(light_pass "$OUT/shadowed.json") | $error |"
done

echo
echo "| scene | R | shaded ms | occluded ms | occluded / shaded | occlusion pass ms | occlusion rays | occlusion vs truth RMSE | max |"
echo "|---|---|---|---|---|---|---|---|---|"
for scene in "${scenes[@]}"; do
  input_of "$scene"
  ao=(--shade --ambient 0.5 --ambient-occlusion "$(radius_of "$name")")
  run() { "$TETVR" render "${input[@]}" --size "$SIZE" --frames "$FRAMES" "$@" >/dev/null 2>&1; }
  run --shade --ambient 0.5 -o "$OUT/open.png" --stats "$OUT/open.json"
  run "${ao[@]}" -o "$OUT/occluded.png" --stats "$OUT/occluded.json"
  small() { "$TETVR" render "${input[@]}" --size "$AO_ERROR_SIZE" "${ao[@]}" "$@" >/dev/null 2>&1; }
  small -o "$OUT/approx.exr"
  small --reference -o "$OUT/truth.exr"
  s=$(frame_ms "$OUT/open.json"); o=$(frame_ms "$OUT/occluded.json")
  echo "| $name | $(radius_of "$name") | $s | $o | $(python3 -c "print('%.2f' % ($o / $s))") | $(light_pass "$OUT/occluded.json" occlusion) | $(error_of "$OUT/approx.exr" "$OUT/truth.exr") |"
done
