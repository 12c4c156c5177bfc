#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (unit and process-level).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
BUILD_DIR=${LPZ_BUILD_DIR:-build}
cd "$BUILD_DIR"
# Two cores: two tests at a time. Each DDS test uses its own domain id.
ctest --output-on-failure -j2 --timeout 600 "$@"
