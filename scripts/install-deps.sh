#!/usr/bin/env bash
# Installs the Debian 12 packages the project needs, only those missing, plus
# any packages given as arguments (scripts/build-san.sh: clang-14 ...).
# Runs apt-get as root, or through sudo otherwise. Idempotent.
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libmrpt-dev mrpt-apps mrpt-common
  libopencv-dev libeigen3-dev nlohmann-json3-dev
  googletest libgtest-dev libbenchmark-dev
  python3-matplotlib python3-numpy
  slurm-wlm munge
  "$@"
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
