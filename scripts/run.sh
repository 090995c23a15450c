#!/usr/bin/env bash
# Set-up (scripts/setup.sh), then the main job with its defaults: one full simulated search of the
# default scene (office, bidirectional communication, seed 1) into out/run. Extra arguments are
# passed to `coseek run` (for example --condition none --seed 4 --out out/none4).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
build_dir="${COSEEK_BUILD_DIR:-build}"
exec "$build_dir/bin/coseek" run "$@"
