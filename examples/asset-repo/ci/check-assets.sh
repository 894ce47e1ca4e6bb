#!/usr/bin/env bash
# Asset CI for a repository of glTF assets: lint every (changed) asset with JUnit output, render a
# thumbnail of each and compare it with its committed golden.
#
#   ci/check-assets.sh [--changed-from GIT_REF] [--update-goldens]
#
# Environment: DOT3 (the dot3 binary, default: dot3 on PATH), DOT3_SERVER (render on a dot3d
# instead of in-process), FAIL_ON (lint level that fails the job: error | warning | never;
# default error), METRIC (how a render is compared with its golden: ssim, the default, rmse or
# flip), MAX_SSIM_LOSS (1 - SSIM, default 0.01), MAX_RMSE (8-bit levels, default 2.0), MAX_FLIP
# (mean FLIP error, default 0.05), SIZE (thumbnail size, default 128). Writes reports/lint.xml (JUnit), out/NAME.png, out/NAME-diff.png.
# Exit 0 when everything passed, 1 when a check failed, 2 on bad usage.
set -uo pipefail
cd "$(dirname "$0")/.."
dot3=${DOT3:-dot3}
fail_on=${FAIL_ON:-error}
metric=${METRIC:-ssim}
case "$metric" in
  ssim) threshold=(--max-ssim-loss "${MAX_SSIM_LOSS:-0.01}") ;;
  rmse) threshold=(--max-rmse "${MAX_RMSE:-2.0}") ;;
  flip) threshold=(--max-flip "${MAX_FLIP:-0.05}") ;;
  *) echo "check-assets: METRIC must be ssim, rmse or flip" >&2; exit 2 ;;
esac
size=${SIZE:-128}
changed_from="" update=0
while [ $# -gt 0 ]; do
  case "$1" in
    --changed-from) changed_from=$2; shift 2 ;;
    --update-goldens) update=1; shift ;;
    *) echo "usage: ci/check-assets.sh [--changed-from GIT_REF] [--update-goldens]" >&2; exit 2 ;;
  esac
done

if [ -n "$changed_from" ]; then
  mapfile -t assets < <(git diff --name-only --diff-filter=AMR "$changed_from" -- 'assets/*.glb' 'assets/*.gltf' 'assets/*.json')
else
  mapfile -t assets < <(ls assets/*.glb assets/*.gltf assets/*.json 2>/dev/null)
fi
if [ ${#assets[@]} -eq 0 ]; then
  echo "check-assets: no assets to check"
  exit 0
fi
mkdir -p reports out goldens
status=0

echo "check-assets: linting ${#assets[@]} assets (fail on $fail_on)"
"$dot3" lint "${assets[@]}" --format junit -o reports/lint.xml --fail-on "$fail_on" || status=1
"$dot3" lint "${assets[@]}" --fail-on never

for asset in "${assets[@]}"; do
  name=$(basename "${asset%.*}")
  if ! "$dot3" render "$asset" -o "out/$name.png" --size "$size" --yaw 30 --pitch 20 --background 202020; then
    echo "check-assets: $asset: render failed"
    status=1
    continue
  fi
  if [ "$update" = 1 ] || [ ! -f "goldens/$name.png" ]; then
    cp "out/$name.png" "goldens/$name.png"
    echo "check-assets: $asset: golden written (commit goldens/$name.png)"
    [ "$update" = 1 ] || status=1   # a new asset needs its golden reviewed and committed
    continue
  fi
  if ! "$dot3" diff "goldens/$name.png" "out/$name.png" --metric "$metric" "${threshold[@]}" -o "out/$name-diff.png"; then
    echo "check-assets: $asset: differs from goldens/$name.png (see out/$name-diff.png)"
    status=1
  fi
done
[ $status = 0 ] && echo "check-assets: all checks passed" || echo "check-assets: some checks failed"
exit $status
