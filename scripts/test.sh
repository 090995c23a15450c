#!/usr/bin/env bash
# Set-up (scripts/setup.sh), then the whole test suite. Non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
build_dir="${COSEEK_BUILD_DIR:-build}"
ctest --test-dir "$build_dir" --output-on-failure -j "${COSEEK_JOBS:-$(nproc)}" "$@"
