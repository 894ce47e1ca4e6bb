"""Every CTest test carries exactly one of the suite's labels (tests/CMakeLists.txt), so that
`ctest -L unit|render|service|e2e` and `scripts/test --quick` select every test somewhere.
   python3 labels_test.py CTEST BUILD_DIR LABEL..."""
import json
import subprocess
import sys

ctest, build_dir, labels = sys.argv[1], sys.argv[2], set(sys.argv[3:])
listing = subprocess.run([ctest, "--test-dir", build_dir, "--show-only=json-v1"], check=True,
                         capture_output=True, text=True).stdout
# gtest_discover_tests lists an executable that was not built (scripts/test --quick builds only
# what it runs) as one NAME_NOT_BUILT placeholder: it names no test.
tests = [t for t in json.loads(listing)["tests"] if not t["name"].endswith("_NOT_BUILT")]
counts = {label: 0 for label in sorted(labels)}
failures = []
for test in tests:
    own = []
    for prop in test.get("properties", []):
        if prop["name"] == "LABELS":
            own = prop["value"]
    suite = [label for label in own if label in labels]
    if len(suite) != 1:
        failures.append(f"{test['name']}: labels {own}, want exactly one of {sorted(labels)}")
    else:
        counts[suite[0]] += 1
print(f"{len(tests)} tests: " + ", ".join(f"{label} {n}" for label, n in counts.items()))
for failure in failures:
    print("FAIL " + failure)
if not tests:
    print("FAIL no tests listed")
sys.exit(1 if failures or not tests else 0)
