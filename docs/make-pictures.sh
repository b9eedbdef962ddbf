#!/usr/bin/env bash
# Remake the README's pictures by the commands it shows under each, from the repository root:
#   cargo build --release && docs/make-pictures.sh
# TETVR: the binary [target/release/tetvr]; DATA: the shared meshes [../shared/data]; PYTHON: an
# interpreter with the tetvr package, to remake docs/python.png as well (skipped without it). The
# chart (docs/bench.svg, `tetvr bench`, minutes), the window's screenshot and ParaView's picture are
# made by their own tools and are not remade here.
set -euo pipefail
cd "$(dirname "$0")/.."
T=${TETVR:-target/release/tetvr}
D=${DATA:-../shared/data}
K=$D/kiefer/dataset.vtu
run() {
    echo "+ tetvr $*"
    "$T" "$@" > /dev/null
}
lit=(--shade --shadows --light 40,35)
run render -o docs/default.png
run render "${lit[@]}" -o docs/default-lit.png
run render "$K" --context outline -o docs/kiefer.png
run render "$K" --context outline --cell-to-point "${lit[@]}" -o docs/kiefer-lit.png
run render "$K" --context outline --cell-to-point "${lit[@]}" --ambient 0.4 -o docs/kiefer-lit-ambient.png
run render "$K" --context outline --cell-to-point "${lit[@]}" --ambient 0.4 --ambient-occlusion 1.5 -o docs/kiefer-ao.png
run quality "$D/post.vtk" --show 'min_dihedral<5' -o docs/post-slivers.png
run compare --methods raycast,raycast-gpu,project,reference --size 200x200 -o docs/compare.png
if [ -n "${PYTHON:-}" ]; then
    echo "+ python: the README's example"
    DATA="$D" "$PYTHON" - <<'PY'
import os
import tetvr
mesh = tetvr.load(os.path.join(os.environ["DATA"], "kiefer/dataset.vtu"))
image = mesh.render(cell_to_point=True, iso=[(9.0, "orange", 1.0)], context="outline", tf="cool-warm",
                    range="p2:p98", opacity=0.4, size=(640, 400), azimuth=50, elevation=25)
image.save("docs/python.png")
PY
fi
