#!/usr/bin/env bash
# Main job: installs what is missing, builds, and runs the thesis experiment on
# its built-in default (ini/thesis_4_2_case1.ini) into out/thesis_4_2_case1.
# Extra arguments go to amm-experiment (e.g. --seeds 20).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
out=out/thesis_4_2_case1
build/bin/amm-experiment ini/thesis_4_2_case1.ini --out "$out" "$@"
echo "run-main: outputs in $out"
