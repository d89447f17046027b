#!/usr/bin/env bash
# Issue 12: our laser localisation and odometry calibration side by side with
# MRPT's pf-localization (scripts/compare_laser.py says what is compared):
#   world  the simulated laser world (ini/laser_world.ini): pf-localization with
#          its default noise and with the noise amm-calibrate learned
#   demo   MRPT's localization_demo: amm-localize and pf-localization, same box
#
#   scripts/compare-laser.sh [--build DIR] [--out DIR] [--seeds K] [--first-seed S]
#                            [--demo-runs R] [--parts world,demo]
#
# Defaults: build/, out/compare-laser, 20 seeds from 1, 10 demo runs. Builds
# nothing. OUT is replaced as a whole at the end (a failed run leaves it as it was).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
build=build
out=out/compare-laser
args=()
die() { echo "compare-laser: error: $*" >&2; exit 1; }
while [ $# -gt 0 ]; do
  case "$1" in
    --build) [ $# -ge 2 ] || die "--build needs a directory"; build=$2; shift 2 ;;
    --out) [ $# -ge 2 ] || die "--out needs a directory"; out=$2; shift 2 ;;
    --seeds|--first-seed|--demo-runs|--parts|--particles|--demo-particles)
      [ $# -ge 2 ] || die "$1 needs a value"; args+=("$1" "$2"); shift 2 ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
case "$build" in /*) ;; *) build="$root/$build" ;; esac
case "$out" in /*) ;; *) out="$root/$out" ;; esac
for b in amm-simulate amm-calibrate amm-localize; do
  [ -x "$build/bin/$b" ] || die "missing $build/bin/$b (build it: cmake --build $build -j2 --target $b)"
done
command -v pf-localization >/dev/null || die "MRPT's pf-localization is not installed (Debian package mrpt-apps)"
[ -f /usr/share/mrpt/datasets/localization_demo.rawlog ] || die "MRPT's datasets are not installed (mrpt-common)"
exec /usr/bin/python3 "$here/compare_laser.py" --root "$root" --build "$build" --out "$out" "${args[@]}"
