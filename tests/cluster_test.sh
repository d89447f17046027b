#!/bin/bash
# ctest cluster_sweep_matches_local (label cluster): a single-node Slurm on
# this machine (scripts/slurm/local-cluster.sh: Debian's slurm-wlm and munge,
# own key, config, ports, state and logs in a temporary folder), the shipped
# scripts/slurm/sweep.sbatch submitted as a 4-task array of tests/sweep_small.ini,
# the shards merged with amm-sweep --merge and compared byte for byte with the
# same sweep run locally with --jobs 2. Fails (never skips) if the daemons do
# not start, printing their own errors. Stops the daemons in every case.
#
#   tests/cluster_test.sh SOURCE_DIR BUILD_BIN_DIR
set -euo pipefail
src=$(cd "$1" && pwd)
bin=$(cd "$2" && pwd)
work=$(mktemp -d /tmp/amm-cluster-test-XXXXXX)
t0=$(date +%s.%N)
cleanup() {
    "$src/scripts/slurm/local-cluster.sh" stop "$work/slurm" || true
    rm -rf "$work"
}
trap cleanup EXIT

"$src/scripts/slurm/local-cluster.sh" start "$work/slurm"
export SLURM_CONF=$work/slurm/slurm.conf
t1=$(date +%s.%N)

cd "$work"
# One CPU per task: the node's 2 CPUs run two shards at once.
if ! AMM_BIN=$bin sbatch --wait --quiet --array=0-3 --cpus-per-task=1 --output="$work/shard-%a.log" \
        "$src/scripts/slurm/sweep.sbatch" "$src/tests/sweep_small.ini" "$work/cluster"; then
    echo "cluster_test: the array job failed" >&2
    for f in "$work"/shard-*.log; do echo "---- $f ----" >&2; cat "$f" >&2; done
    exit 1
fi
t2=$(date +%s.%N)
for k in 0 1 2 3; do
    [ -f "$work/cluster/shard_$k/plan.json" ] || { echo "cluster_test: shard $k wrote nothing" >&2; cat "$work/shard-$k.log" >&2; exit 1; }
    grep -q "shard $k/4: 2 of 8 tasks" "$work/shard-$k.log" || { echo "cluster_test: shard $k did not run its 2 tasks" >&2; cat "$work/shard-$k.log" >&2; exit 1; }
done
"$bin/amm-sweep" --merge "$work"/cluster/shard_0 "$work"/cluster/shard_1 "$work"/cluster/shard_2 "$work"/cluster/shard_3 \
    --out "$work/merged" 2>"$work/merge.log" || { cat "$work/merge.log" >&2; exit 1; }
"$bin/amm-sweep" "$src/tests/sweep_small.ini" --out "$work/local" --jobs 2 2>"$work/local.log" || { cat "$work/local.log" >&2; exit 1; }
t3=$(date +%s.%N)

status=0
for f in sweep.csv sweep.json sweep_filter.particles.png sweep_em.window.png; do
    if [ ! -s "$work/local/$f" ] || [ ! -s "$work/merged/$f" ]; then
        echo "cluster_test: $f missing (local: $(ls "$work/local"), merged: $(ls "$work/merged"))" >&2
        status=1
    elif ! cmp "$work/local/$f" "$work/merged/$f"; then
        echo "cluster_test: $f of the cluster's shards differs from the local --jobs 2 run" >&2
        status=1
    fi
done
rows=$(($(wc -l < "$work/merged/sweep.csv") - 1))
[ "$rows" -eq 4 ] || { echo "cluster_test: sweep.csv has $rows grid points, expected 4" >&2; status=1; }
awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" -v n="$rows" 'BEGIN {
    printf "cluster_test: daemons up in %.1f s, array job %.1f s, merge + local run %.1f s, %d grid points\n", b - a, c - b, d - c, n }'
exit $status
