#!/usr/bin/env python3
"""Writes deliberately broken (and a few deliberately clean) variants of a valid glTF with
embedded buffers, one .gltf per mutation, for the glTF validation comparison
(tests/tools/gltf_validation_compare.py). Each mutation is a small change a real exporter or a
hand edit makes. Usage: gltf_mutations.py BASE.gltf OUTDIR"""
import base64
import copy
import json
import math
import struct
import sys


def buffer_bytes(g):
    uri = g["buffers"][0]["uri"]
    return bytearray(base64.b64decode(uri.split(",", 1)[1]))


def set_buffer(g, data):
    g["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(
        bytes(data)).decode()


def with_texture(g, info_key="baseColorTexture", info=None):
    g["textures"] = [{}]
    g.setdefault("materials", [{}])
    if info_key == "normalTexture":
        g["materials"][0]["normalTexture"] = info if info is not None else {"index": 0}
    else:
        g["materials"][0]["pbrMetallicRoughness"] = {info_key: info if info is not None else {"index": 0}}
    g["meshes"][0]["primitives"][0]["material"] = 0


def nan_position(g):
    data = buffer_bytes(g)
    view = g["bufferViews"][g["accessors"][0]["bufferView"]]
    struct.pack_into("<f", data, view.get("byteOffset", 0), math.nan)
    set_buffer(g, data)


def three_vertices(g):
    for a in (0, 1, 2):
        g["accessors"][a]["count"] = 3


def node_loop(g):
    g["nodes"] = [{"mesh": 0, "children": [1]}, {"children": [0]}]


def two_parents(g):
    g["nodes"] = [{"mesh": 0}, {"children": [0]}, {"children": [0]}]
    g["scenes"][0]["nodes"] = [1, 2]


def non_root(g):
    g["nodes"] = [{"mesh": 0}, {"children": [0]}]
    g["scenes"][0]["nodes"] = [0, 1]


def rename(obj, old, new):
    obj[new] = obj.pop(old)


# name -> (mutation, broken?)
MUTATIONS = {
    "accessor_count_past_view": (lambda g: g["accessors"][1].update(count=5), True),
    "accessor_min_mismatch": (lambda g: g["accessors"][0].update(min=[-2.0, -1.0, 0.0]), True),
    "accessor_max_mismatch": (lambda g: g["accessors"][0].update(max=[1.0, 0.5, 0.0]), True),
    "accessor_min_wrong_length": (lambda g: g["accessors"][0].update(min=[-1.0, -1.0]), True),
    "accessor_component_type_unknown": (lambda g: g["accessors"][1].update(componentType=5124), True),
    "accessor_type_unknown": (lambda g: g["accessors"][1].update(type="VEC5"), True),
    "accessor_count_missing": (lambda g: g["accessors"][1].pop("count"), True),
    "accessor_offset_misaligned": (lambda g: g["accessors"][1].update(byteOffset=2), True),
    "accessor_nan": (nan_position, True),
    "position_without_bounds": (lambda g: (g["accessors"][0].pop("min"), g["accessors"][0].pop("max")), True),
    "index_out_of_range": (three_vertices, True),
    "index_accessor_float": (lambda g: g["accessors"][3].update(componentType=5126), True),
    "buffer_view_past_buffer": (lambda g: g["bufferViews"][3].update(byteLength=100), True),
    "buffer_view_stride_odd": (lambda g: g["bufferViews"][0].update(byteStride=13), True),
    "buffer_view_buffer_unresolved": (lambda g: g["bufferViews"][0].update(buffer=1), True),
    "buffer_longer_than_data": (lambda g: g["buffers"][0].update(byteLength=400), True),
    "buffer_file_missing": (lambda g: g["buffers"][0].update(uri="missing.bin"), True),
    "asset_missing": (lambda g: g.pop("asset"), True),
    "asset_version_missing": (lambda g: g["asset"].pop("version"), True),
    "asset_version_number": (lambda g: g["asset"].update(version=2.0), True),
    "scene_unresolved": (lambda g: g.update(scene=3), True),
    "scene_name_number": (lambda g: g["scenes"][0].update(name=42), True),
    "scenes_not_array": (lambda g: g.update(scenes={"nodes": [0]}), True),
    "node_mesh_unresolved": (lambda g: g["nodes"][0].update(mesh=5), True),
    "node_mesh_negative": (lambda g: g["nodes"][0].update(mesh=-1), True),
    "node_mesh_fraction": (lambda g: g["nodes"][0].update(mesh=0.5), True),
    "node_loop": (node_loop, True),
    "node_two_parents": (two_parents, True),
    "scene_node_not_root": (non_root, True),
    "node_matrix_and_translation": (lambda g: g["nodes"][0].update(
        matrix=[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1], translation=[0, 0, 1]), True),
    "node_matrix_short": (lambda g: g["nodes"][0].update(matrix=[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0]), True),
    "node_scale_string": (lambda g: g["nodes"][0].update(scale="big"), True),
    "mesh_primitives_object": (lambda g: g["meshes"][0].update(primitives={"attributes": {"POSITION": 0}}), True),
    "mesh_primitives_empty": (lambda g: g["meshes"][0].update(primitives=[]), True),
    "primitive_attributes_missing": (lambda g: g["meshes"][0]["primitives"][0].pop("attributes"), True),
    "primitive_mode_unknown": (lambda g: g["meshes"][0]["primitives"][0].update(mode=7), True),
    "primitive_attribute_unresolved": (lambda g: g["meshes"][0]["primitives"][0]["attributes"].update(COLOR_0=9), True),
    "primitive_material_unresolved": (lambda g: g["meshes"][0]["primitives"][0].update(material=0), True),
    "texcoord_not_from_zero": (lambda g: rename(g["meshes"][0]["primitives"][0]["attributes"], "TEXCOORD_0", "TEXCOORD_1"), True),
    "material_texcoord_missing": (lambda g: with_texture(g, info={"index": 0, "texCoord": 1}), True),
    "material_texture_unresolved": (lambda g: with_texture(g, info={"index": 2}), True),
    "material_texture_index_minus_one": (lambda g: with_texture(g, info={"index": -1}), True),
    "material_texture_index_missing": (lambda g: with_texture(g, info={"texCoord": 0}), True),
    "material_normal_scale_string": (lambda g: with_texture(g, "normalTexture", {"index": 0, "scale": "not a number"}), True),
    "material_pbr_array": (lambda g: (g.update(materials=[{"pbrMetallicRoughness": ["not an object"]}]),
                                      g["meshes"][0]["primitives"][0].update(material=0)), True),
    "material_metallic_over_one": (lambda g: (g.update(materials=[{"pbrMetallicRoughness": {"metallicFactor": 2.0}}]),
                                              g["meshes"][0]["primitives"][0].update(material=0)), True),
    "material_base_color_three": (lambda g: (g.update(materials=[{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1]}}]),
                                             g["meshes"][0]["primitives"][0].update(material=0)), True),
    "texture_source_unresolved": (lambda g: (with_texture(g), g["textures"][0].update(source=0)), True),
    "camera_perspective_missing": (lambda g: (g.update(cameras=[{"type": "perspective"}]), g["nodes"][0].update(camera=0)), True),
    "skin_joints_missing": (lambda g: g.update(skins=[{}]), True),
    "extensions_used_twice": (lambda g: g.update(extensionsUsed=["KHR_texture_transform", "KHR_texture_transform"]), True),
    # Clean: the validator passes these, so must dot3.
    "clean_names_and_extras": (lambda g: (g["nodes"][0].update(name="quad", extras={"a": [1]}),
                                          g["scenes"][0].update(name="scene")), False),
    "clean_material": (lambda g: with_texture(g, info={"index": 0, "texCoord": 0}), False),
    "clean_normal_texture": (lambda g: with_texture(g, "normalTexture", {"index": 0, "scale": 0.5}), False),
    "clean_camera": (lambda g: (g.update(cameras=[{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}]),
                                g["nodes"][0].update(camera=0)), False),
    "clean_trs": (lambda g: g["nodes"][0].update(translation=[0, 0, 1], rotation=[0, 0, 0, 1], scale=[2, 2, 2]), False),
    "clean_sampler": (lambda g: (g.update(samplers=[{"wrapS": 33648, "magFilter": 9729}]), with_texture(g),
                                 g["textures"][0].update(sampler=0)), False),
    "extension_not_object": (lambda g: (g.update(extensionsUsed=["EXT_unknown_thing"]),
                                        g["nodes"][0].update(extensions={"EXT_unknown_thing": 5})), True),
    "extension_undeclared": (lambda g: g["nodes"][0].update(extensions={"EXT_unknown_thing": {}}), True),
    "extension_required_unused": (lambda g: g.update(extensionsRequired=["EXT_unknown_thing"]), True),
    "clean_unknown_extension": (lambda g: (g.update(extensionsUsed=["EXT_unknown_thing"]),
                                           g["nodes"][0].update(extensions={"EXT_unknown_thing": {"x": 5}})), False),
    "clean_alpha_mode_unknown": (lambda g: (g.update(materials=[{"alphaMode": "SOMETIMES"}]),
                                            g["meshes"][0]["primitives"][0].update(material=0)), False),
    "clean_camera_type_unknown": (lambda g: (g.update(cameras=[{"type": "fisheye"}]), g["nodes"][0].update(camera=0)), False),
    "clean_sampler_wrap_unknown": (lambda g: (g.update(samplers=[{"wrapS": 1}]), with_texture(g), g["textures"][0].update(sampler=0)), False),
}


def main():
    base_path, out = sys.argv[1], sys.argv[2]
    base = json.load(open(base_path))
    for name, (mutate, _broken) in MUTATIONS.items():
        g = copy.deepcopy(base)
        mutate(g)
        with open(f"{out}/{name}.gltf", "w") as f:
            json.dump(g, f, allow_nan=True)


if __name__ == "__main__":
    main()
