#!/usr/bin/env bash
# End to end: the example asset repository's CI script (examples/asset-repo/ci/check-assets.sh)
# with the real dot3 CLI. Usage: asset_ci_test.sh PATH/TO/dot3 SOURCE_DIR
set -uo pipefail
dot3=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp -r "$src/examples/asset-repo" "$work/repo"
cd "$work/repo"
export DOT3="$dot3"
failures=0
check() { # check NAME EXPECTED_EXIT COMMAND...
  local name=$1 want=$2; shift 2
  "$@" >"$work/out.txt" 2>&1
  local got=$?
  if [ "$got" != "$want" ]; then
    echo "FAIL $name: exit $got, expected $want"; cat "$work/out.txt"; failures=$((failures + 1))
  else
    echo "ok   $name"
  fi
}
check "clean run passes" 0 ci/check-assets.sh
grep -q '<testsuites name="dot3 lint"' reports/lint.xml || { echo "FAIL no JUnit report"; failures=$((failures + 1)); }
[ -f out/orb.png ] || { echo "FAIL no thumbnail"; failures=$((failures + 1)); }
check "mirroring fails at warning level" 1 env FAIL_ON=warning ci/check-assets.sh
grep -q '<failure type="uv_mirrored"' reports/lint.xml || { echo "FAIL uv_mirrored not in the JUnit failures"; failures=$((failures + 1)); }
cp goldens/mirrored_panel.png goldens/orb.png
check "a changed render fails the golden" 1 ci/check-assets.sh
[ -f out/orb-diff.png ] || { echo "FAIL no heat map"; failures=$((failures + 1)); }
git checkout -q -- . 2>/dev/null || cp "$src/examples/asset-repo/goldens/orb.png" goldens/orb.png
git init -q . && git add -A && git -c user.email=ci@example -c user.name=ci commit -qm assets
check "nothing changed, nothing checked" 0 ci/check-assets.sh --changed-from HEAD
grep -q "no assets to check" "$work/out.txt" || { echo "FAIL expected 'no assets to check'"; failures=$((failures + 1)); }
check "bad usage" 2 ci/check-assets.sh --frobnicate
echo "$((5 - failures)) passed, $failures failed"
[ "$failures" = 0 ]
