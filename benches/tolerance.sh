#!/usr/bin/env bash
# The default render at tolerance 1/255 against the settings it replaced (a fixed 128x128x64 table
# and early termination at 0.99), interleaved in one run so the machine's drift hits both alike: the
# default scene, post.vtk and kiefer (../shared/data) at 512 x 512, ray casting and projection on
# the CPU. Each round renders both settings back to back (`tetvr render --frames F`, the median
# frame); the table reports the median over the rounds of each, their ratio, the table each used
# (shape, bytes, build ms) and the largest error against the f64 reference (`tetvr compare`).
# Prints a Markdown table.
#
#   benches/tolerance.sh              5 rounds of 5 frames
#   ROUNDS=3 FRAMES=3 benches/tolerance.sh
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${ROUNDS:-5}
FRAMES=${FRAMES:-5}
SIZE=${SIZE:-512x512}
cargo build --release --quiet
TETVR=target/release/tetvr
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
DATA=../shared/data
scenes=("default||")
[ -f "$DATA/post.vtk" ] && scenes+=("post.vtk|$DATA/post.vtk|Pressure")
[ -f "$DATA/kiefer/dataset.vtu" ] && scenes+=("kiefer|$DATA/kiefer/dataset.vtu|Equivalent (von-Mises) Stress (psi)")
settings=("after|" "before|--preint 128x128x64 --early-termination 0.99")

median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }

echo "tetvr $(git rev-parse --short HEAD), $(date -u +%F), $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)), $SIZE, $ROUNDS rounds x $FRAMES frames"
echo
echo "| scene | method | table before | table after | build ms before / after | frame ms before | frame ms after | after / before | max error before | max error after |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for scene in "${scenes[@]}"; do
    IFS='|' read -r name file field <<< "$scene"
    input=()
    [ -n "$file" ] && input=("$file" --field "$field")
    for method in raycast project; do
        for round in $(seq "$ROUNDS"); do
            for setting in "${settings[@]}"; do
                IFS='|' read -r label flags <<< "$setting"
                # shellcheck disable=SC2086
                "$TETVR" render "${input[@]}" --method "$method" --size "$SIZE" --frames "$FRAMES" $flags \
                    -o "$OUT/x.png" --stats "$OUT/$label-$round.json" > /dev/null 2>&1
            done
        done
        row=("$name" "$method")
        declare -A ms=() shape=() build=() error=()
        for setting in "${settings[@]}"; do
            IFS='|' read -r label flags <<< "$setting"
            ms[$label]=$(for r in $(seq "$ROUNDS"); do python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(d.get('median_ms', d['ms']))" "$OUT/$label-$r.json"; done | median)
            shape[$label]=$(python3 -c "import json,sys; t=json.load(open(sys.argv[1]))['table']; print('%dx%dx%d, %.2f MB' % (*t['shape'], t['bytes'] / 1e6))" "$OUT/$label-1.json")
            build[$label]=$(python3 -c "import json,sys; print('%.0f' % json.load(open(sys.argv[1]))['table_ms'])" "$OUT/$label-1.json")
            compare=(--methods "$method,reference")
            [ "$label" = before ] && compare+=(--preint 128x128x64 --early-termination 0.99)
            error[$label]=$("$TETVR" compare "${input[@]}" "${compare[@]}" --size "$SIZE" -o "$OUT/c.png" --json 2> /dev/null \
                | python3 -c "import json,sys; t=sys.stdin.read(); print('%.2e' % [r for r in json.loads(t[t.index('['):]) if r['method'] == sys.argv[1]][0]['max_abs'])" "$method")
        done
        ratio=$(python3 -c "print('%.2f' % (${ms[after]} / ${ms[before]}))")
        echo "| ${row[0]} | ${row[1]} | ${shape[before]} | ${shape[after]} | ${build[before]} / ${build[after]} | $(printf %.1f "${ms[before]}") | $(printf %.1f "${ms[after]}") | $ratio | ${error[before]} | ${error[after]} |"
        unset ms shape build error
    done
done
