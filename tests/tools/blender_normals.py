#!/usr/bin/env python3
"""Makes the fixture of `RenderNormals.MatchBlendersRenderOfItsOwnBake`: a normal map baked by
Blender's Cycles in MikkTSpace tangent space, the GLB Blender exports with it, and Blender's own
per-pixel world normals of that mesh and map seen through the GLB's camera.

    python3 tests/tools/blender_normals.py OUT_DIR

Writes, for each UV layout (`native`: a UV sphere's own UVs; `mirrored`: its right half's UVs
mirrored onto its left, so the two halves share texels with opposite handedness):
- LAYOUT.glb: the 24 x 12 UV sphere (smooth, no TANGENT: readers compute MikkTSpace), its baked
  128 x 128 normal map (8-bit PNG) and the camera;
- LAYOUT_normals.png: 256 x 256, 16 bits a channel: RGB = Blender's world normal in glTF's axes
  (+Y up) as n * 0.5 + 0.5, A = 65535 where the mesh covers the pixel's centre, else 0.

Blender renders the normal the map gives (its Normal Map node, tangent space) as an emission
colour with Cycles, one sample a pixel at its centre (a 0.01 px pixel filter), with the image
read by bilinear filtering at its finest level: 128 texels over a hemisphere drawn about 200 px
wide are magnified, so a trilinear reader reads that level too.

Needs Debian's `blender` (3.4) and `python3-numpy`. The test does not: the fixture is kept in
tests/reference/blender_normals/. Rerun this only to remake it.
"""

import os
import shutil
import subprocess
import sys
import tempfile

# Runs inside Blender: OUT_DIR LAYOUT.
BLENDER_SCRIPT = r'''
import math
import struct
import sys
import zlib

import numpy
if not hasattr(numpy, "bool"):
    numpy.bool = bool  # Blender 3.4's glTF exporter names it; Debian 12's NumPy dropped it
import bpy
from mathutils import Vector

out_dir, layout = sys.argv[sys.argv.index("--") + 1:]
SIZE = 256
MAP = 128

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"

bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12, radius=1.0)
sphere = bpy.context.active_object
bpy.ops.object.shade_smooth()
if layout == "mirrored":
    for loop_uv in sphere.data.uv_layers.active.data:
        if loop_uv.uv.x > 0.5:
            loop_uv.uv.x = 1.0 - loop_uv.uv.x


# The detail to bake: a copy of the sphere, subdivided and displaced by a clouds texture, then
# mirrored across x = 0 so that both halves of the mirrored layout bake the same texels.
bpy.ops.object.duplicate()
detail = bpy.context.active_object
subdivide = detail.modifiers.new("subdivide", "SUBSURF")
subdivide.levels = subdivide.render_levels = 5
clouds = bpy.data.textures.new("clouds", "CLOUDS")
clouds.noise_scale = 0.35
displace = detail.modifiers.new("displace", "DISPLACE")
displace.texture = clouds
displace.texture_coords = "LOCAL"
displace.strength = 0.12
mirror = detail.modifiers.new("mirror", "MIRROR")
mirror.use_bisect_axis[0] = True
target = bpy.data.images.new("normal", MAP, MAP, alpha=False)
target.colorspace_settings.name = "Non-Color"
bake = bpy.data.materials.new("bake")
bake.use_nodes = True
texture = bake.node_tree.nodes.new("ShaderNodeTexImage")
texture.image = target
bake.node_tree.nodes.active = texture
sphere.data.materials.append(bake)
bpy.ops.object.select_all(action="DESELECT")
detail.select_set(True)
sphere.select_set(True)
bpy.context.view_layer.objects.active = sphere
# Denoising is on by default and, with no denoiser built into Debian's Blender, bakes zeros.
scene.cycles.use_denoising = False
scene.cycles.use_adaptive_sampling = False
scene.cycles.samples = 4
bpy.ops.object.bake(type="NORMAL", normal_space="TANGENT", margin=8, use_clear=True,
                    use_selected_to_active=True, cage_extrusion=0.2)
bpy.data.objects.remove(detail)
map_path = f"{out_dir}/{layout}_map.png"
target.filepath_raw = map_path
target.file_format = "PNG"
target.save()

# The material both renderers draw: the saved 8-bit map, read back, through a Normal Map node.
image = bpy.data.images.load(map_path)
image.colorspace_settings.name = "Non-Color"
look = bpy.data.materials.new("look")
look.use_nodes = True
tree = look.node_tree
bsdf = tree.nodes["Principled BSDF"]
texture = tree.nodes.new("ShaderNodeTexImage")
texture.image = image
texture.interpolation = "Linear"
normal_map = tree.nodes.new("ShaderNodeNormalMap")
normal_map.space = "TANGENT"
tree.links.new(texture.outputs["Color"], normal_map.inputs["Color"])
tree.links.new(normal_map.outputs["Normal"], bsdf.inputs["Normal"])
sphere.data.materials[0] = look

scene.render.resolution_x = SIZE
scene.render.resolution_y = SIZE
scene.render.resolution_percentage = 100
camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
scene.collection.objects.link(camera)
scene.camera = camera
camera.location = Vector((2.2, -3.4, 1.3))
camera.rotation_euler = (-camera.location).to_track_quat("-Z", "Y").to_euler()
camera.data.sensor_fit = "VERTICAL"
camera.data.angle = math.radians(36.0)
bpy.ops.export_scene.gltf(filepath=f"{out_dir}/{layout}.glb", export_format="GLB",
                          export_cameras=True, export_tangents=False, export_yup=True,
                          export_materials="EXPORT", export_lights=False)

# Blender's own normals: the Normal Map node's output as an emission colour, 0.5 n + 0.5.
emit = tree.nodes.new("ShaderNodeEmission")
half = tree.nodes.new("ShaderNodeVectorMath")
half.operation = "MULTIPLY_ADD"
half.inputs[1].default_value = (0.5, 0.5, 0.5)
half.inputs[2].default_value = (0.5, 0.5, 0.5)
tree.links.new(normal_map.outputs["Normal"], half.inputs[0])
tree.links.new(half.outputs[0], emit.inputs["Color"])
tree.links.new(emit.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
scene.render.film_transparent = True
scene.cycles.samples = 1
scene.cycles.filter_width = 0.01
scene.cycles.max_bounces = 0
scene.view_settings.view_transform = "Standard"
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_mode = "RGBA"
scene.render.image_settings.color_depth = "32"
scene.render.filepath = f"{out_dir}/{layout}_normals.exr"
bpy.ops.render.render(write_still=True)
pixels = numpy.array(bpy.data.images.load(scene.render.filepath).pixels[:], dtype=numpy.float64)
pixels = pixels.reshape(SIZE, SIZE, 4)[::-1]  # Blender's rows run bottom-up
n = pixels[..., :3] * 2.0 - 1.0
gltf = numpy.stack([n[..., 0], n[..., 2], -n[..., 1]], axis=-1)  # Blender +Z up -> glTF +Y up
gltf /= numpy.maximum(numpy.linalg.norm(gltf, axis=-1, keepdims=True), 1e-12)
covered = pixels[..., 3] > 0.5
rgba = numpy.zeros((SIZE, SIZE, 4), dtype=numpy.float64)
rgba[..., :3] = numpy.where(covered[..., None], gltf * 0.5 + 0.5, 0.0)
rgba[..., 3] = covered
samples = numpy.round(numpy.clip(rgba, 0.0, 1.0) * 65535.0).astype(">u2")
raw = b"".join(b"\0" + row.tobytes() for row in samples)


def chunk(kind, data):
    return (struct.pack(">I", len(data)) + kind + data +
            struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))


with open(f"{out_dir}/{layout}_normals.png", "wb") as f:
    f.write(b"\x89PNG\r\n\x1a\n")
    f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", SIZE, SIZE, 16, 6, 0, 0, 0)))
    f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
    f.write(chunk(b"IEND", b""))
'''


def system_python_env():
    """This environment without a pyenv Python: Blender's embedded Python takes its prefix from
    the python3 on PATH, and a pyenv one has no NumPy."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYENV")}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if ".pyenv" not in p)
    return env


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out_dir = os.path.abspath(sys.argv[1])
    os.makedirs(out_dir, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        script = os.path.join(tmp, "bake.py")
        with open(script, "w", encoding="utf-8") as f:
            f.write(BLENDER_SCRIPT)
        for layout in ("native", "mirrored"):
            subprocess.run(["blender", "-b", "--factory-startup", "--python-exit-code", "1",
                            "--python", script, "--", tmp, layout],
                           check=True, env=system_python_env(), stdout=subprocess.DEVNULL)
            for name in (f"{layout}.glb", f"{layout}_normals.png"):
                shutil.copy(os.path.join(tmp, name), os.path.join(out_dir, name))
            print(f"{layout}: {out_dir}/{layout}.glb, {out_dir}/{layout}_normals.png")


if __name__ == "__main__":
    main()
