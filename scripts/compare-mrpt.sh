#!/usr/bin/env bash
# Issue 5: compares our learned odometry noise (amm-calibrate with ini/mrpt_*.ini)
# with MRPT's own apps on the same rawlogs, with their shipped configs:
#   uwb      ro-localization (UWB_localization_demo.ini)
#   RO-SLAM  pf-localization (ro-localization-demo.ini, as shipped and with the
#            initial box around the true start)
#   kf-slam  kf-slam, EKF-SLAM (pf-localization cannot use range-bearing data)
# each on the dataset's rawlog and on amm-calibrate's calibrated.rawlog (the
# learned noise in every action), for seeds 1..S, and writes OUT/comparison.md,
# OUT/comparison.csv, OUT/runs.csv and every run under OUT/<dataset>/ (see
# scripts/compare_mrpt.py).
#
#   scripts/compare-mrpt.sh [--build DIR] [--out DIR] [--seeds S] [--datasets uwb,RO-SLAM,kf-slam]
#
# S defaults to 8. Builds nothing: DIR (default build/) must hold bin/amm-calibrate. Installs
# mrpt-apps / mrpt-common through scripts/install-deps.sh only if missing. OUT
# (default out/compare-mrpt) is replaced as a whole at the end; a failed run
# leaves the previous OUT untouched.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
build=build
out=out/compare-mrpt
seeds=8
datasets=uwb,RO-SLAM,kf-slam

die() { echo "compare-mrpt: error: $*" >&2; exit 1; }
usage() { sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; }

while [ $# -gt 0 ]; do
  case "$1" in
    --build) [ $# -ge 2 ] || die "--build needs a directory"; build=$2; shift 2 ;;
    --out) [ $# -ge 2 ] || die "--out needs a directory"; out=$2; shift 2 ;;
    --seeds) [ $# -ge 2 ] || die "--seeds needs a number"; seeds=$2; shift 2 ;;
    --datasets) [ $# -ge 2 ] || die "--datasets needs a list"; datasets=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ "$seeds" =~ ^[1-9][0-9]*$ ]] || die "--seeds must be a positive integer, got '$seeds'"
case "$build" in /*) ;; *) build="$root/$build" ;; esac
case "$out" in /*) ;; *) out="$root/$out" ;; esac

calib="$build/bin/amm-calibrate"
[ -x "$calib" ] || die "missing $calib; this script builds nothing: build it with
  cmake -S $root -B $build -DCMAKE_BUILD_TYPE=Release && cmake --build $build -j2 --target amm-calibrate
or pass --build DIR"
# An amm-calibrate too old for this comparison (no --calibrated-rawlog, no
# noise.mrpt_recorded in summary.json) is named by compare_mrpt.py after its
# first run: the strings live in libamm_app.so, not in the executable.

[ -x /usr/bin/python3 ] || die "missing /usr/bin/python3 (Debian python3)"
/usr/bin/python3 -c 'import numpy' 2>/dev/null ||
  die "/usr/bin/python3 cannot import numpy (Debian python3-numpy; scripts/install-deps.sh installs it)"

mrpt_missing() {
  local a
  for a in ro-localization pf-localization kf-slam; do
    command -v "$a" >/dev/null || { echo "MRPT app $a (mrpt-apps)"; return 0; }
  done
  for f in /usr/share/mrpt/datasets/uwb_ro-localization_demo.rawlog \
           /usr/share/mrpt/config_files/ro-localization/UWB_localization_demo.ini; do
    [ -f "$f" ] || { echo "$f (mrpt-common)"; return 0; }
  done
  return 1
}
if what=$(mrpt_missing); then
  echo "compare-mrpt: missing $what; running scripts/install-deps.sh"
  grep -qw mrpt-apps "$root/scripts/install-deps.sh" || die "scripts/install-deps.sh does not list mrpt-apps"
  "$root/scripts/install-deps.sh" || die "scripts/install-deps.sh failed; install mrpt-apps and mrpt-common"
  what=$(mrpt_missing) && die "still missing after scripts/install-deps.sh: $what"
fi

exec /usr/bin/python3 "$here/compare_mrpt.py" --root "$root" --build "$build" --out "$out" \
  --seeds "$seeds" --datasets "$datasets"
