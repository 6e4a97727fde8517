#!/usr/bin/env bash
# Installs the Debian packages swarmcap needs to build and test. Idempotent:
# only what is missing is installed. Run as root (or with sudo available).
set -euo pipefail
PACKAGES=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libcli11-dev nlohmann-json3-dev libfmt-dev libtbb-dev
  libtomlplusplus-dev libgtest-dev libbenchmark-dev
  libceres-dev
  python3-matplotlib
  pybind11-dev python3-dev python3-numpy python3-pytest
)
# Optional: OpenCV for the viz module and `swarmcap render` (-DSWARMCAP_WITH_OPENCV=ON).
if [ "${SWARMCAP_WITH_OPENCV:-0}" = "1" ]; then PACKAGES+=(libopencv-dev); fi
# Optional: pagmo2 for the outside optimizer peers pagmo-pso, pagmo-cmaes (-DSWARMCAP_WITH_PAGMO=ON).
if [ "${SWARMCAP_WITH_PAGMO:-0}" = "1" ]; then PACKAGES+=(libpagmo-dev); fi
# Optional: clang + libFuzzer (+ clang's OpenMP) for the fuzz harnesses (scripts/fuzz.sh).
if [ "${SWARMCAP_WITH_FUZZ:-0}" = "1" ]; then PACKAGES+=(clang libclang-rt-14-dev libomp-14-dev); fi
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all packages present"
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
