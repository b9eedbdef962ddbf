#!/usr/bin/env bash
# Remake the pictures of the README and the user guide by the commands shown under each, from the
# repository root:
#   cargo build --release && docs/make-pictures.sh
# ffmpeg puts two pictures side by side. TETVR: the binary [target/release/tetvr]; DATA: the shared
# meshes [../shared/data]; PYTHON: an interpreter with the tetvr package, to remake the Python page's
# picture as well (skipped without it). The chart (pictures/bench.svg: `tetvr bench --scenes all --size 160x160`, minutes), the
# window's screenshot and ParaView's picture are made by their own tools and are not remade here.
set -euo pipefail
cd "$(dirname "$0")/.."
T=$(realpath "${TETVR:-target/release/tetvr}")
D=$(realpath "${DATA:-../shared/data}")
K=$D/kiefer/dataset.vtu
P=docs/guide/src/pictures
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
run() {
    echo "+ tetvr $*"
    "$T" "$@" > /dev/null
}
lit=(--shade --shadows --light 40,35)
run render -o $P/default.png
run render "${lit[@]}" -o $P/default-lit.png
run render --iso 150:orange --iso 100:#3366ff:0.3 -o $P/isosurfaces.png
# The isosurfaces page's pair: flat-shaded (left) and the default smooth shading (right).
run render --flat-shading -o "$WORK/isosurfaces-flat.png"
ffmpeg -loglevel error -y -i "$WORK/isosurfaces-flat.png" -i $P/default.png -filter_complex hstack $P/isosurfaces-flat-smooth.png
run animate --orbit 360 --frames 24 --size 256x192 -o $P/orbit.png
run render --method project --backend gpu -o $P/gpu-project.png
run render "$K" --context outline -o $P/kiefer.png
run render "$K" --context outline --tf cool-warm --range p2:p98 --scale log -o $P/kiefer-log.png
run render "$K" --context outline --cell-to-point "${lit[@]}" -o $P/kiefer-lit.png
run render "$K" --context outline --cell-to-point "${lit[@]}" --ambient 0.4 -o $P/kiefer-lit-ambient.png
run render "$K" --context outline --cell-to-point "${lit[@]}" --ambient 0.4 --ambient-occlusion 1.5 -o $P/kiefer-ao.png
run render "$D/post.vtk" --context surface -o $P/post.png
run quality "$D/post.vtk" --show 'min_dihedral<5' -o $P/post-slivers.png
run compare --methods raycast,raycast-gpu,project,reference --size 200x200 -o $P/compare.png
# The TetGen page's cube: a unit cube's surface as ASCII STL, meshed, rendered.
cube="$WORK/cube.stl"
python3 - "$cube" <<'PY'
import sys
quads = [((0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)), ((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)),
         ((0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)), ((0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)),
         ((0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)), ((1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1))]
with open(sys.argv[1], "w") as f:
    f.write("solid cube\n")
    for a, b, c, d in quads:
        for tri in ((a, b, c), (a, c, d)):
            f.write(" facet normal 0 0 0\n  outer loop\n")
            f.writelines(f"   vertex {x} {y} {z}\n" for x, y, z in tri)
            f.write("  endloop\n endfacet\n")
    f.write("endsolid cube\n")
PY
(cd "$WORK" && run mesh cube.stl -o cube.vtu --quality 1.414 --max-volume 1e-3 --field 'p=sin(3*x)*y' && run render cube.vtu --field p --context outline --iso 0.5:orange -o cube.png)
cp "$WORK/cube.png" $P/cube.png
if [ -n "${PYTHON:-}" ]; then
    echo "+ python: the Python page's example"
    (cd $P && DATA="$D" "$PYTHON" - <<'PY'
import os
import tetvr
mesh = tetvr.load(os.path.join(os.environ["DATA"], "kiefer/dataset.vtu"))
image = mesh.render(cell_to_point=True, iso=[(9.0, "orange", 1.0)], context="outline", tf="cool-warm",
                    range="p2:p98", opacity=0.4, size=(640, 400), azimuth=50, elevation=25)
image.save("python.png")
PY
    )
fi
