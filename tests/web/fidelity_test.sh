#!/usr/bin/env bash
# Runs tests/tools/fidelity.mjs: each asset in <model-viewer> (Debian's Chromium) and in dot3 from
# the same camera, scored with RMS-YIQ; images and the table in ARTIFACTS. Usage:
# fidelity_test.sh DOT3 SOURCE_DIR ARTIFACTS [fidelity.mjs options]. Exit 77 (skipped) only when
# Chromium is not installed (scripts/test installs it).
set -uo pipefail
dot3=$(realpath "$1")
src=$(realpath "$2")
artifacts=$(realpath -m "$3")
shift 3
chromium=${DOT3_CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$chromium" ]; then
  echo "SKIPPED: $chromium is not installed (scripts/test installs Debian's chromium package)"
  exit 77
fi
for m in playwright-core @google/model-viewer; do
  if [ ! -d "$src/tests/tools/node_modules/$m" ]; then
    echo "$m is missing: run scripts/tools/npm-tools" >&2
    exit 1
  fi
done
rm -rf "$artifacts"
cd "$src/tests/tools"
timeout 900 node fidelity.mjs "$dot3" "$artifacts" "$@"
