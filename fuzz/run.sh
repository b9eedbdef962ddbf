#!/usr/bin/env bash
# Run every fuzz target for SECONDS each (default 1800), PARALLEL at a time (default: the cores),
# new inputs kept in fuzz/corpus-work/<target> (the committed corpus fuzz/corpus/<target> is read,
# not written), findings in fuzz/artifacts/<target>/; then one Markdown row per target: executions,
# seconds, coverage edges (libFuzzer's cov), features (ft), corpus size, peak RSS, findings.
#
#   fuzz/run.sh 1800          every target for 30 minutes
#   TARGETS="vtu ply" fuzz/run.sh 60
#   fuzz/run.sh table         the table of the last runs' logs, running nothing
set -uo pipefail
cd "$(dirname "$0")"
SECONDS_EACH=${1:-1800}
PARALLEL=${PARALLEL:-$(nproc)}
TARGETS=${TARGETS:-$(sed -n 's/^name = "\(.*\)"/\1/p' Cargo.toml | grep -v tetvr-fuzz)}
mkdir -p logs corpus-work
if [ "$SECONDS_EACH" != table ]; then
cargo +nightly fuzz build -O >&2 || exit 1
fi

run() {
    local t=$1
    mkdir -p "corpus-work/$t" "artifacts/$t"
    # The CGNS library keeps allocations past cg_close (its own, not ours): leaks are not findings there.
    local leaks=1
    [ "$t" = cgns ] && leaks=0
    cargo +nightly fuzz run -O "$t" "corpus-work/$t" "corpus/$t" -- \
        -max_total_time="$SECONDS_EACH" -max_len=16384 -timeout=10 -rss_limit_mb=4096 -print_final_stats=1 -detect_leaks=$leaks \
        > "logs/$t.log" 2>&1
    echo "$t finished (exit $?)" >&2
}

running=0
[ "$SECONDS_EACH" = table ] && TO_RUN="" || TO_RUN=$TARGETS
for t in $TO_RUN; do
    run "$t" &
    running=$((running + 1))
    if [ "$running" -ge "$PARALLEL" ]; then
        wait -n
        running=$((running - 1))
    fi
done
wait

echo "| target | executions | seconds | cov | ft | corpus | peak RSS MB | findings |"
echo "|---|---|---|---|---|---|---|---|"
for t in $TARGETS; do
    log="logs/$t.log"
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    secs=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1)
    last=$(grep -E '^#[0-9]+' "$log" | tail -1)
    cov=$(echo "$last" | sed -n 's/.*cov: \([0-9]*\).*/\1/p')
    ft=$(echo "$last" | sed -n 's/.*ft: \([0-9]*\).*/\1/p')
    corp=$(echo "$last" | sed -n 's/.*corp: \([0-9]*\).*/\1/p')
    rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -1)
    findings=$(find "artifacts/$t" -type f | wc -l)
    echo "| $t | ${execs:-?} | ${secs:-?} | ${cov:-?} | ${ft:-?} | ${corp:-?} | ${rss:-?} | $findings |"
done
