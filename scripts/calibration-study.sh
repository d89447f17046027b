#!/usr/bin/env bash
# Issue 13: are amm-calibrate's standard errors honest? Simulates K seeds of a
# world with constant true noise, calibrates each, and tabulates per
# coefficient the error against the truth, the reported standard errors, the
# coverage of the 90 % intervals and the Cramér–Rao bound from the pooled
# information (scripts/calibration_study.py says what each column is):
#
#   scripts/calibration-study.sh [--ini FILE] [--build DIR] [--out DIR]
#        [--seeds K] [--first-seed S] [--jobs J]
#        [--set-sim SECTION.KEY=VALUE]... [--set-cal SECTION.KEY=VALUE]...
#
# Defaults: ini/exciting_controls.ini, build/, out/calibration-study, 20 seeds
# from 1, 2 jobs. Builds nothing. OUT is replaced as a whole at the end (a
# failed run leaves it as it was).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
ini="$root/ini/exciting_controls.ini"
build=build
out=out/calibration-study
args=()
die() { echo "calibration-study: error: $*" >&2; exit 1; }
while [ $# -gt 0 ]; do
  case "$1" in
    --ini) [ $# -ge 2 ] || die "--ini needs a file"; ini=$2; shift 2 ;;
    --build) [ $# -ge 2 ] || die "--build needs a directory"; build=$2; shift 2 ;;
    --out) [ $# -ge 2 ] || die "--out needs a directory"; out=$2; shift 2 ;;
    --seeds|--first-seed|--jobs|--set-sim|--set-cal)
      [ $# -ge 2 ] || die "$1 needs a value"; args+=("$1" "$2"); shift 2 ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
case "$ini" in /*) ;; *) ini="$(pwd)/$ini" ;; esac
case "$build" in /*) ;; *) build="$root/$build" ;; esac
case "$out" in /*) ;; *) out="$root/$out" ;; esac
[ -f "$ini" ] || die "no such INI file: $ini"
for b in amm-simulate amm-calibrate; do
  [ -x "$build/bin/$b" ] || die "missing $build/bin/$b (build it: cmake --build $build -j2 --target $b)"
done
exec /usr/bin/python3 "$here/calibration_study.py" --ini "$ini" --build "$build" --out "$out" "${args[@]}"
