#!/usr/bin/env bash
# Frame rates of `tetvr view` while the view moves and once it stops, under Xvfb: a scripted drag (15
# turns of 4 degrees, 60 ms apart), then the full-resolution frame and a measurement against the f64
# reference; for each mesh and backend, the window's summary line (previews and full frames, median ms
# in the render thread) and the measured error.
#
#   benches/view.sh                       post.vtk, kiefer and a 975,560-tet grid, CPU and GPU, 512 x 512
#   MESHES="../shared/data/post.vtk" BACKENDS=cpu SIZE=256x256 benches/view.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
T=target/release/tetvr
WORK=${WORK:-$(mktemp -d)}
GRID=$WORK/grid58.vtu
[ -e "$GRID" ] || $T generate grid --cells 58 -o "$GRID" >/dev/null
MESHES=${MESHES:-"../shared/data/post.vtk ../shared/data/kiefer/dataset.vtu $GRID"}
BACKENDS=${BACKENDS:-"cpu gpu"}
SIZE=${SIZE:-512x512}
{
    echo "wait"
    for _ in $(seq 15); do echo "orbit 4 0"; echo "sleep 60"; done
    echo "wait"
    echo "measure"
    echo "quit"
} > "$WORK/drag.txt"
for mesh in $MESHES; do
    for backend in $BACKENDS; do
        echo "## $(basename "$mesh") on the $backend backend, $SIZE"
        if out=$(NODEVICE_SELECT=1 xvfb-run -a -s "-screen 0 1400x1000x24" $T view "$mesh" --size "$SIZE" --backend "$backend" --script "$WORK/drag.txt" 2>&1); then
            echo "$out" | grep -E "frames shown|against the f64" | sed 's/; the view:.*//'
        else
            echo "failed:"; echo "$out" | tail -3
        fi
    done
done
