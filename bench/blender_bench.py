#!/usr/bin/env python3
"""A cold dot3 render against a cold Blender Workbench render of the same GLB, side by side.

    python3 bench/blender_bench.py [--runs N] [--size S] [--glb FILE] [BUILD/bin/dot3]

Each run starts a fresh process for each renderer, alternately, so both see the same machine
load: `dot3 render FILE --size S -o out.png` and `blender -b --factory-startup` importing the GLB
with Blender's own glTF importer and rendering it once with the Workbench engine (textured solid
shading, a camera on +Z) at S x S to a PNG. Prints the medians of wall-clock time and CPU time
(user + system, the process and its children), the ratios Blender / dot3 and the load average
before and after (the figures mean little without it on a shared machine).

"Cold" is a new process, not an empty machine: one untimed run of each comes first, so both start
with the files they read in the page cache and their own disk caches filled as they leave them
(Mesa's shader cache and dot3's prefiltered environments for dot3; Blender keeps none).

Needs Debian's `blender` (3.4) and `python3-numpy`, which Blender's glTF importer uses. Debian 12's
NumPy (1.24) no longer has `numpy.bool`, which the importer of Blender 3.4 still names, so the
script gives it the alias before importing. The default asset is Khronos' BoxTextured from
Debian's assimp-testmodels (24 triangles, a 256x256 PNG texture).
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

# Runs inside Blender: import the GLB, add a camera, render one Workbench frame.
BLENDER_SCRIPT = """
import sys
import numpy
if not hasattr(numpy, "bool"):
    numpy.bool = bool
import bpy
src, out, size = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=src)
scene = bpy.context.scene
camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
scene.collection.objects.link(camera)
scene.camera = camera
camera.location = (0.0, 0.0, 3.0)
scene.render.engine = "BLENDER_WORKBENCH"
scene.display.shading.color_type = "TEXTURE"
scene.render.resolution_x = int(size)
scene.render.resolution_y = int(size)
scene.render.resolution_percentage = 100
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
"""


def system_python_env():
    """This environment without a pyenv Python: Blender's embedded Python takes its prefix from
    the python3 on PATH, and a pyenv one has no NumPy for Blender's glTF importer."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYENV")}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if ".pyenv" not in p)
    return env


def timed(argv, env=None):
    """Runs argv; returns (wall seconds, CPU seconds). Fails loudly when the command fails."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"{argv[0]} failed ({done.returncode}):\n{done.stderr.decode(errors='replace')}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dot3", nargs="?", default="build/bin/dot3")
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--glb", default=BOX)
    parser.add_argument("--blender", default="blender")
    args = parser.parse_args()
    if not shutil.which(args.blender):
        sys.exit("blender is not installed (Debian: apt-get install blender python3-numpy)")

    scratch = tempfile.mkdtemp(prefix="dot3-blender-bench-")
    try:
        script = os.path.join(scratch, "workbench.py")
        with open(script, "w", encoding="utf-8") as f:
            f.write(BLENDER_SCRIPT)
        dot3_png = os.path.join(scratch, "dot3.png")
        blender_png = os.path.join(scratch, "blender.png")
        dot3 = [args.dot3, "render", args.glb, "--size", str(args.size), "-o", dot3_png]
        blender = [args.blender, "-b", "--factory-startup", "--python", script, "--",
                   args.glb, blender_png, str(args.size)]
        blender_env = system_python_env()
        results = {"dot3": [], "blender": []}
        load_before = os.getloadavg()
        timed(dot3)
        timed(blender, blender_env)
        for _ in range(args.runs):
            results["dot3"].append(timed(dot3))
            results["blender"].append(timed(blender, blender_env))
        load_after = os.getloadavg()
        for path in (dot3_png, blender_png):
            if not os.path.getsize(path):
                sys.exit(f"{path} is empty")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

    print(f"cold {args.size}x{args.size} render of {os.path.basename(args.glb)}, "
          f"median of {args.runs} alternating runs (wall / CPU):")
    medians = {}
    for name, runs in results.items():
        wall = statistics.median(w for w, _ in runs)
        cpu = statistics.median(c for _, c in runs)
        medians[name] = (wall, cpu)
        print(f"  {name:8s} {wall * 1000:8.1f} ms / {cpu * 1000:8.1f} ms")
    ratio = [b / d for b, d in zip(medians["blender"], medians["dot3"])]
    print(f"  Blender Workbench / dot3: {ratio[0]:.1f}x wall, {ratio[1]:.1f}x CPU")
    print("  load average (1, 5, 15 min) before: {:.2f} {:.2f} {:.2f}, after: {:.2f} {:.2f} {:.2f}"
          .format(*load_before, *load_after))


if __name__ == "__main__":
    main()
