#!/usr/bin/env python3
"""dot3 lint's glTF validation against the Khronos glTF-Validator (npm gltf-validator, run by
tests/tools/validate_corpus.js) on a corpus: the glTF 2.0 files of assimp-testmodels (real assets
and its broken sets), the repository's own .glb/.gltf files, and mutations of a valid file
(tests/tools/gltf_mutations.py). The two agree on a file when both report at least one error or
neither does. Prints one line per file and the totals; exit 1 listing every disagreement, 77 when
assimp-testmodels is not installed.
Usage: gltf_validation_compare.py DOT3_BIN SOURCE_DIR WORK_DIR"""
import glob
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def assimp_gltf2_dir():
    try:
        listing = subprocess.run(["dpkg", "-L", "assimp-testmodels"], capture_output=True,
                                 text=True, check=True).stdout.split("\n")
    except (OSError, subprocess.CalledProcessError):
        return None
    dirs = [p for p in listing if p.endswith("/models/glTF2")]
    return dirs[0] if dirs else None


def corpus(source_dir, work_dir):
    assimp = assimp_gltf2_dir()
    if assimp is None:
        print("assimp-testmodels is not installed (scripts/test installs it): skipped")
        sys.exit(77)
    files = sorted(glob.glob(f"{assimp}/**/*.gltf", recursive=True) +
                   glob.glob(f"{assimp}/**/*.glb", recursive=True))
    for pattern in ("examples/**/*.glb", "tests/fuzz/corpus/gltf/*.gl*", "tests/reference/**/*.glb"):
        files += sorted(glob.glob(os.path.join(source_dir, pattern), recursive=True))
    mutations = os.path.join(work_dir, "mutations")
    os.makedirs(mutations, exist_ok=True)
    for old in glob.glob(f"{mutations}/*.gltf"):
        os.remove(old)
    subprocess.run([sys.executable, os.path.join(HERE, "gltf_mutations.py"),
                    os.path.join(source_dir, "tests/fuzz/corpus/gltf/quad.gltf"), mutations],
                   check=True)
    files += sorted(glob.glob(f"{mutations}/*.gltf"))
    return files


def khronos(files):
    out = subprocess.run(["node", os.path.join(HERE, "validate_corpus.js")] + files,
                         capture_output=True, text=True, check=True).stdout
    reports = {}
    for line in out.splitlines():
        r = json.loads(line)
        reports[r["file"]] = r
    return reports


def dot3(dot3_bin, path):
    p = subprocess.run([dot3_bin, "lint", path, "--format", "json", "--fail-on", "never"],
                       capture_output=True, text=True, timeout=120)
    if p.returncode != 0:
        return None, [f"dot3 lint exited {p.returncode}: {p.stderr.strip()}"]
    report = json.loads(p.stdout)
    errors = [f"{i['code']} {i.get('pointer', '')}".strip()
              for i in report["issues"] if i["severity"] == "error"]
    return report, errors


def main():
    dot3_bin, source_dir, work_dir = sys.argv[1:4]
    files = corpus(source_dir, work_dir)
    reports = khronos(files)
    validator_errors = dot3_errors = 0
    disagreements = []
    for f in files:
        k = reports.get(f, {"numErrors": -1, "errors": ["no report"]})
        report, errors = dot3(dot3_bin, f)
        theirs = k["numErrors"] != 0
        ours = report is None or len(errors) > 0
        validator_errors += theirs
        dot3_errors += ours
        name = os.path.relpath(f, source_dir) if f.startswith(source_dir) else f
        verdict = "agree" if theirs == ours else "DISAGREE"
        print(f"{verdict:8} {name}: validator {k['numErrors']} errors {sorted(set(k['errors']))[:3]}; "
              f"dot3 {len(errors)} errors {sorted(set(errors))[:3]}")
        if theirs != ours:
            disagreements.append(name)
    print(f"\n{len(files)} files: the validator reports errors in {validator_errors}, dot3 in "
          f"{dot3_errors}; {len(disagreements)} disagreements")
    if disagreements:
        print("disagreements:\n  " + "\n  ".join(disagreements))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
