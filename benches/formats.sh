#!/usr/bin/env bash
# Reading one mesh in every native format against the same mesh as zlib .vtu: an N x N x N grid of
# hexahedra (N = 171: 5,000,211 cells) with one scalar, each file written by its format's own library
# or tool:
#   Exodus II (netCDF-3 64-bit offset and netCDF-4), CGNS (HDF5): benches/formats/write_big.c over
#     libnetcdf and libcgns, point field p = x + 2y + 3z;
#   .vtu (zlib, appended raw) and EnSight Gold (C binary): VTK's writers in ParaView's pvpython, from
#     the Exodus file;
#   OpenFOAM (binary): blockMesh, and postProcess -func writeCellCentres for a cell field Cx
#     (interpolated to the points on reading, as ParaView does).
# Each is read by `cargo bench --bench read` (read, validate, build the tets; one field decoded) in its
# own process: the best of 3 load times and the process's peak resident memory (and a reader child's,
# CGNS's) against the mesh built.
# Needs: libnetcdf-dev libcgns-dev openfoam paraview xvfb. Prints a Markdown table.
#
#   benches/formats.sh            N=171 in /tmp/tetvr-formats
#   N=60 benches/formats.sh       a quick run
#   ONLY_WRITE=1 benches/formats.sh   write the files, read nothing (while other work runs)
set -euo pipefail
cd "$(dirname "$0")/.."
N=${N:-171}
DIR=${DIR:-/tmp/tetvr-formats}/n$N
mkdir -p "$DIR"
cc -O2 benches/formats/write_big.c -lnetcdf -lcgns -o "$DIR/write_big"
[ -f "$DIR/big.exo" ] || "$DIR/write_big" exodus "$N" "$DIR/big.exo"
[ -f "$DIR/big.nc4.exo" ] || "$DIR/write_big" netcdf4 "$N" "$DIR/big.nc4.exo"
[ -f "$DIR/big.cgns" ] || "$DIR/write_big" cgns "$N" "$DIR/big.cgns"
if [ ! -f "$DIR/big.vtu" ] || [ ! -f "$DIR/ensight/big.0.case" ]; then
    mkdir -p "$DIR/ensight"
    xvfb-run -a pvpython benches/formats/vtk_writers.py "$DIR/big.exo" "$DIR/big.vtu" "$DIR/ensight/big.case" > "$DIR/pvpython.log" 2>&1
fi
if [ ! -d "$DIR/foam/constant/polyMesh" ]; then
    export WM_PROJECT_DIR=/usr/share/openfoam
    mkdir -p "$DIR/foam/system"
    sed "s/(6 6 6)/($N $N $N)/; s/(1 0 0)/($N 0 0)/; s/(1 1 0)/($N $N 0)/; s/(0 1 0)/(0 $N 0)/; s/(0 0 1)/(0 0 $N)/; s/(1 0 1)/($N 0 $N)/; s/(1 1 1)/($N $N $N)/; s/(0 1 1)/(0 $N $N)/" \
        fixtures/openfoam/dual/system/blockMeshDict > "$DIR/foam/system/blockMeshDict"
    sed 's/writeFormat ascii/writeFormat binary/' fixtures/openfoam/dual/system/controlDict > "$DIR/foam/system/controlDict"
    cp fixtures/openfoam/dual/system/fvSchemes fixtures/openfoam/dual/system/fvSolution "$DIR/foam/system/"
    # writeCellCentres writes C, Cx, Cy and Cz into the time given: an empty 0 directory.
    mkdir -p "$DIR/foam/0"
    (cd "$DIR/foam" && blockMesh > log.blockMesh 2>&1 && postProcess -func writeCellCentres -time 0 > log.cc 2>&1)
    rm -f "$DIR/foam/0/C" "$DIR/foam/0/Cy" "$DIR/foam/0/Cz"
fi
[ -n "${ONLY_WRITE:-}" ] && exit 0
cargo bench --bench read --no-run 2> /dev/null
READ=$(ls -t target/release/deps/read-* | grep -v '\.d$' | head -1)
echo "| format | file | size (MB) | cells | tets | load (s) | vs .vtu | peak RSS (MB) | reader child peak (MB) | mesh (MB) | peak / mesh |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
base=""
row() {
    local name=$1 file=$2 field=$3
    local out
    out=$("$READ" "$file" "$field" 3) || { echo "| $name | $(basename "$file") | failed: $out |"; return; }
    python3 - "$name" "$file" "$out" "$base" <<'EOF'
import json, os, sys
name, file, out, base = sys.argv[1:5]
r = json.loads(out)
size = sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(file) for f in fs) if os.path.isdir(file) else os.path.getsize(file)
if os.path.basename(file).endswith(".case"):
    folder = os.path.dirname(file)
    size = sum(os.path.getsize(os.path.join(folder, f)) for f in os.listdir(folder))
ratio = "1.00" if not base else "%.2f" % (r["load_ms"] / float(base))
child = r.get("child_peak_rss_bytes", 0)
print("| %s | %s | %.0f | %d | %d | %.2f | %s | %.0f | %s | %.0f | %.2f |" % (name, os.path.basename(file), size / 1e6, r["cells"], r["tets"], r["load_ms"] / 1e3, ratio,
      r["peak_rss_bytes"] / 1e6, "%.0f" % (child / 1e6) if child else "-", r["mesh_bytes"] / 1e6, r["peak_rss_bytes"] / r["mesh_bytes"]))
EOF
}
base=$("$READ" "$DIR/big.vtu" p 3 | python3 -c 'import json,sys; print(json.load(sys.stdin)["load_ms"])')
row ".vtu (zlib)" "$DIR/big.vtu" p
row "Exodus II (netCDF-3)" "$DIR/big.exo" p
row "Exodus II (netCDF-4)" "$DIR/big.nc4.exo" p
row "CGNS (HDF5)" "$DIR/big.cgns" p
row "EnSight Gold (C binary)" "$DIR/ensight/big.0.case" p_n
row "OpenFOAM (binary)" "$DIR/foam" Cx
