#!/usr/bin/env python3
"""Start-up of the dot3 CLI as whole processes, side by side with another build.

    python3 bench/startup_bench.py [--runs N] [--baseline OLD/dot3] [BUILD/bin/dot3]

Times, each in a fresh process: `dot3 --help`, an argument error (`dot3 render --size 0`), and a
cold 256x256 `dot3 render` of Khronos' BoxTextured GLB (24 triangles, a 256x256 PNG texture, from
Debian's assimp-testmodels), once with Mesa's shader cache as it is and once with an empty one.
With --baseline the two binaries run alternately, so both see the same machine load, and the
ratio is printed. Also times what keeping OpenImageIO behind a dlopen'ed plugin would add to
every render (every render encodes a PNG): loading libOpenImageIO.so.2.4 and its dependencies.
Prints medians of wall-clock and CPU (user + system) time.
"""

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

BOX = "/usr/share/assimp/models/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb"


def timed(argv, env=None):
    """Runs argv; returns (wall seconds, CPU seconds, exit status)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    status = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=env).returncode
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, status


def cases(dot3, out_dir):
    png = os.path.join(out_dir, "box.png")
    render = [dot3, "render", BOX, "-o", png, "--size", "256"]
    return [
        ("dot3 --help", [dot3, "--help"], False),
        ("argument error (render --size 0)", [dot3, "render", BOX, "--size", "0"], False),
        ("cold render 256², shader cache as is", render, False),
        ("cold render 256², empty shader cache", render, True),
    ]


def run_case(argv, empty_cache, scratch):
    env = dict(os.environ)
    if empty_cache:
        cache = tempfile.mkdtemp(dir=scratch)
        env["MESA_SHADER_CACHE_DIR"] = cache
    result = timed(argv, env)
    if empty_cache:
        shutil.rmtree(cache, ignore_errors=True)
    return result


def fmt(seconds):
    ms = seconds * 1000
    return f"{ms:.0f} ms" if ms >= 100 else f"{ms:.1f} ms"


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dot3", nargs="?", default=os.path.join(here, "..", "build", "bin", "dot3"))
    parser.add_argument("--baseline", help="another dot3 binary to run side by side")
    parser.add_argument("--runs", type=int, default=11)
    args = parser.parse_args()
    if not os.path.exists(BOX):
        sys.exit(f"{BOX} is missing: install assimp-testmodels (scripts/deps.sh)")
    binaries = [("this", os.path.abspath(args.dot3))]
    if args.baseline:
        binaries.append(("baseline", os.path.abspath(args.baseline)))
    scratch = tempfile.mkdtemp(prefix="dot3-startup-")
    try:
        per_binary = {name: cases(path, scratch) for name, path in binaries}
        names = [c[0] for c in per_binary["this"]]
        times = {(b, n): [] for b, _ in binaries for n in names}
        statuses = {}
        for _ in range(args.runs):
            for i, n in enumerate(names):
                for b, _ in binaries:  # alternate, so both binaries see the same load
                    _, argv, empty = per_binary[b][i]
                    wall, cpu, status = run_case(argv, empty, scratch)
                    times[(b, n)].append((wall, cpu))
                    statuses[(b, n)] = status
        plugin = []
        load = ("import ctypes, os; "
                "ctypes.CDLL('libOpenImageIO.so.2.4', mode=os.RTLD_NOW)")
        for _ in range(args.runs):
            with_oiio = timed([sys.executable, "-c", load])
            without = timed([sys.executable, "-c", "import ctypes, os"])
            plugin.append((with_oiio[0] - without[0], with_oiio[1] - without[1]))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

    def med(samples, k):
        return statistics.median(s[k] for s in samples)

    print(f"medians of {args.runs} runs (wall / CPU user+system); exit status in brackets")
    header = f"{'':40} {'this build':>24}"
    if args.baseline:
        header += f" {'baseline':>24} {'wall ratio':>11}"
    print(header)
    for n in names:
        this = times[("this", n)]
        line = f"{n:40} {fmt(med(this, 0)) + ' / ' + fmt(med(this, 1)):>20} [{statuses[('this', n)]}]"
        if args.baseline:
            base = times[("baseline", n)]
            line += f" {fmt(med(base, 0)) + ' / ' + fmt(med(base, 1)):>20} [{statuses[('baseline', n)]}]"
            line += f" {med(base, 0) / med(this, 0):>10.1f}x"
        print(line)
    print(f"{'(a) dlopen OpenImageIO, per render':40} "
          f"{fmt(med(plugin, 0)) + ' / ' + fmt(med(plugin, 1)):>20}")


if __name__ == "__main__":
    main()
