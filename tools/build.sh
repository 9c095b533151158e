#!/usr/bin/env bash
# Configure and build taxidyn (Release) into build/; extra CMake arguments pass through.
# BUILD_DIR overrides the directory.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${BUILD_DIR:-build}
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$dir" -j"$jobs"
