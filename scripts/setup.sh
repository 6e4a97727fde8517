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
  parallel
)
# Optional: OpenCV for the viz module and `swarmcap render` (-DSWARMCAP_WITH_OPENCV=ON).
if [ "${SWARMCAP_WITH_OPENCV:-0}" = "1" ]; then PACKAGES+=(libopencv-dev); fi
# Optional: pagmo2 for the outside optimizer peers pagmo-pso, pagmo-cmaes (-DSWARMCAP_WITH_PAGMO=ON).
if [ "${SWARMCAP_WITH_PAGMO:-0}" = "1" ]; then PACKAGES+=(libpagmo-dev); fi
# Optional: clang + libFuzzer (+ clang's OpenMP) for the fuzz harnesses (scripts/fuzz.sh).
if [ "${SWARMCAP_WITH_FUZZ:-0}" = "1" ]; then PACKAGES+=(clang libclang-rt-14-dev libomp-14-dev); fi
# Optional: a one-node Slurm for `swarmcap batch --engine slurm`'s test (scripts/slurm_local.sh);
# GNU parallel (--engine parallel) is in the default set.
if [ "${SWARMCAP_WITH_BATCH:-0}" = "1" ]; then PACKAGES+=(slurm-wlm munge); fi
# Optional: headless Blender 3.4 (412 MB installed) for scripts/blender_bvh_check.py and its test.
if [ "${SWARMCAP_WITH_BLENDER:-0}" = "1" ]; then PACKAGES+=(blender); fi
# Optional: `swarmcap view` (-DSWARMCAP_WITH_VIEWER=ON): three.js from the npm registry (npm ci in
# viewer/, below; node and npm from Debian when the machine has none) and, for its test, Chromium
# (headless, software WebGL) and Python's PIL.
if [ "${SWARMCAP_WITH_VIEWER:-0}" = "1" ]; then
  PACKAGES+=(chromium python3-pil)
  if ! command -v npm >/dev/null 2>&1; then PACKAGES+=(nodejs npm); fi
fi
# The viewer's three.js: `npm ci` in viewer/ (exact versions of package-lock.json), also without
# SWARMCAP_WITH_VIEWER when npm is there; the build then embeds it.
viewer_npm() {
  local dir
  dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/viewer"
  if ! command -v npm >/dev/null 2>&1; then
    if [ "${SWARMCAP_WITH_VIEWER:-0}" = "1" ]; then echo "setup: npm is missing" >&2; exit 1; fi
    echo "setup: no npm: swarmcap view is left out (SWARMCAP_WITH_VIEWER=1 installs it)"
    return 0
  fi
  node_major=$(node -p 'process.versions.node.split(".")[0]' 2>/dev/null || echo 0)
  if [ "$node_major" -lt 18 ]; then
    echo "setup: node $(node --version 2>/dev/null) is older than 18; the viewer needs 18 or newer" >&2
    if [ "${SWARMCAP_WITH_VIEWER:-0}" = "1" ]; then exit 1; fi
    return 0
  fi
  # Up to date when every package of the lock file is installed at its version.
  if (cd "$dir" && node -e '
      const lock = require("./package-lock.json");
      for (const [p, v] of Object.entries(lock.packages)) {
        if (!p) continue;
        try { if (require("./" + p + "/package.json").version !== v.version) process.exit(1); }
        catch (e) { process.exit(1); }
      }' 2>/dev/null); then
    echo "setup: viewer/node_modules up to date"
    return 0
  fi
  echo "setup: npm ci in viewer/"
  if ! (cd "$dir" && npm ci --no-audit --no-fund); then
    if [ "${SWARMCAP_WITH_VIEWER:-0}" = "1" ]; then exit 1; fi
    echo "setup: npm ci failed: swarmcap view is left out"
  fi
}
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all packages present"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
viewer_npm
