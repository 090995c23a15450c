#!/usr/bin/env bash
# Shared set-up: installs every system dependency that is missing (Debian 12, apt-get), then
# configures and builds coseek (Release) into build/. Safe and quick to run again: when every
# package is installed, apt is not touched at all.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libpcl-dev liboctomap-dev libfcl-dev libcgal-dev libopencv-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  libtbb-dev libembree-dev libboost-dev
  python3-numpy python3-scikit-fmm python3-matplotlib
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${#missing[@]} missing packages: ${missing[*]}" >&2
  if [ "$(id -u)" -eq 0 ]; then
    sudo=()
  elif command -v sudo >/dev/null 2>&1; then
    sudo=(sudo)
  else
    echo "setup: missing packages and not root (and no sudo): ${missing[*]}" >&2
    exit 1
  fi
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends \
    "${missing[@]}"
fi

build_dir="${COSEEK_BUILD_DIR:-build}"
generator=()
if [ ! -f "$build_dir/CMakeCache.txt" ] && command -v ninja >/dev/null 2>&1; then
  generator=(-G Ninja)
fi
cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE="${COSEEK_BUILD_TYPE:-Release}" \
  ${COSEEK_CMAKE_ARGS:-} >/dev/null
cmake --build "$build_dir" -j "${COSEEK_JOBS:-$(nproc)}"
