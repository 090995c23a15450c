#!/usr/bin/env bash
# Set-up (scripts/setup.sh), then the main job with defaults: a recorded tour of the default scene
# (office) into out/office_tour. Extra arguments are passed to the job.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
build_dir="${COSEEK_BUILD_DIR:-build}"
exec "$build_dir/bin/coseek" record --scene office --tour --out out/office_tour "$@"
