#!/usr/bin/env bash
# Main job: installs what is missing, builds, and runs the thesis experiment on
# its built-in default (ini/thesis_4_2_case1.ini) into out/thesis_4_2_case1.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
out=out/thesis_4_2_case1
if [ -x build/bin/amm-experiment ] && [ -f ini/thesis_4_2_case1.ini ]; then
  build/bin/amm-experiment ini/thesis_4_2_case1.ini --out "$out" "$@"
else
  # Until the EM experiment lands: simulate the thesis world, then localise.
  build/bin/amm-simulate ini/thesis.ini --out "$out/sim" "$@"
  build/bin/amm-localize ini/thesis.ini --rawlog "$out/sim/simulation.rawlog" \
    --ground-truth "$out/sim/ground_truth.tum" --out "$out/static"
fi
echo "run-main: outputs in $out"
