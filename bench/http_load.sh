#!/usr/bin/env bash
# bench/http_load.sh [REQUESTS_PER_POINT]: builds the release binaries and runs the HTTP load
# benchmark against a dot3d it starts on 127.0.0.1 (see bench/http_load.cpp).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build release >/dev/null
exec build/bin/http_load build/bin/dot3d "${1:-24}"
