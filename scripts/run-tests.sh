#!/usr/bin/env bash
# The project's test command (.ci/run runs exactly this). Installs what is
# missing, then runs three phases, each whatever the others gave:
#   release     builds build/ (Release, scripts/build.sh), runs every ctest there;
#   sanitizers  the unit tests under ASan + UBSan in build-san/ (clang-14;
#               scripts/run-sanitizers.sh);
#   fuzz        each fuzz target's committed regressions, then FUZZ_SECONDS
#               (default here 30) of fuzzing from its seeds (scripts/run-fuzz.sh,
#               same build-san/).
# and prints each phase's wall and CPU time and test count. Exit status non-zero if any
# phase failed. AMM_TESTS=quick runs the release phase only (local use; CI
# runs all three). Extra arguments go to the release phase's ctest.
set -uo pipefail
cd "$(dirname "$0")/.."
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT
summary=()
failed=0

release() {
  scripts/install-deps.sh && scripts/build.sh && (cd build && ctest --output-on-failure -j"${AMM_JOBS:-$(nproc)}" "$@")
}

# cpu_now: sets CPU_NOW to the CPU seconds (user + system) used so far by this
# script's finished children (`times` must run in this shell, not in $(...)).
cpu_now() {
  times >"$logs/times"
  CPU_NOW=$(awk 'NR == 2 { n = 0; for (i = 1; i <= 2; i++) { split($i, a, "m"); sub("s", "", a[2]); n += a[1] * 60 + a[2] }
                           printf "%.0f\n", n }' "$logs/times")
}

# phase NAME COMMAND...: runs COMMAND, its output shown and kept for the summary.
phase() {
  local name=$1 start cpu rc counts
  shift
  echo "=== run-tests: $name"
  start=$(date +%s)
  cpu_now
  cpu=$CPU_NOW
  "$@" 2>&1 | tee "$logs/$name.log"
  rc=${PIPESTATUS[0]}
  cpu_now
  counts=$(grep -E '^[0-9]+% tests passed' "$logs/$name.log" | tail -n 1)
  summary+=("$(printf '%-10s %5d s wall %5d s CPU  %-6s %s' "$name" $(($(date +%s) - start)) \
    $((CPU_NOW - cpu)) "$([ "$rc" -eq 0 ] && echo ok || echo FAILED)" "${counts:-no ctest summary}")")
  [ "$rc" -eq 0 ] || failed=1
}

total_start=$(date +%s)
phase release release "$@"
case ${AMM_TESTS:-all} in
  all)
    phase sanitizers scripts/run-sanitizers.sh
    export FUZZ_SECONDS=${FUZZ_SECONDS:-30}
    phase fuzz scripts/run-fuzz.sh
    ;;
  quick) summary+=("sanitizers and fuzz skipped (AMM_TESTS=quick)") ;;
  *) echo "run-tests: AMM_TESTS must be all or quick, got '${AMM_TESTS}'" >&2; failed=1 ;;
esac
echo "=== run-tests: summary"
printf '%s\n' "${summary[@]}"
cpu_now
echo "total      $(($(date +%s) - total_start)) s wall $CPU_NOW s CPU (load average now: $(cut -d' ' -f1-3 /proc/loadavg))"
exit "$failed"
