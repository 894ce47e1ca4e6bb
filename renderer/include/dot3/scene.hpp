#pragma once
// The scene model every input format loads into, and the loaders: glTF 2.0 / GLB and dot3's
// JSON scene document (docs/scene-document.md). Input is untrusted: every loader validates sizes,
// depths, ranges and URIs before anything reads them, and no URI ever reaches the filesystem.

#include "dot3/budget.hpp"
#include "dot3/image.hpp"
#include "dot3/result.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace dot3 {

using Vec3f = std::array<float, 3>;

/// A texture reference of a material, with KHR_texture_transform applied as uv' = T R S uv.
struct TextureRef {
    int texture = -1; ///< index into Scene::textures, -1 for none
    int texcoord = 0; ///< which UV set (TEXCOORD_n)
    std::array<float, 2> offset{0, 0};
    float rotation = 0; ///< radians, counter-clockwise in UV space as glTF defines it
    std::array<float, 2> scale{1, 1};
    /// The glTF sampler's wrap modes along u and v: 10497 REPEAT (the default), 33071
    /// CLAMP_TO_EDGE or 33648 MIRRORED_REPEAT (glTF's numbers, which are OpenGL's).
    int wrap_s = 10497, wrap_t = 10497;
    /// The glTF sampler's filters, OpenGL's numbers as glTF writes them: min one of 9728 NEAREST,
    /// 9729 LINEAR (neither reads the mip chain), 9984-9987 the mipmapped ones; mag 9728 or 9729.
    /// 0 where the sampler gives none. Shading pbr samples through them, as glTF viewers do (an
    /// absent min filter is trilinear); shading dot3 always filters trilinearly.
    int min_filter = 0, mag_filter = 0;
    bool has_transform() const {
        return offset[0] != 0 || offset[1] != 0 || rotation != 0 || scale[0] != 1 || scale[1] != 1;
    }
    /// (u, v) as this reference reads the texture: uv' = T R S uv.
    std::array<float, 2> transformed(float u, float v) const {
        const float su = u * scale[0], sv = v * scale[1];
        const float c = std::cos(rotation), s = std::sin(rotation);
        return {c * su + s * sv + offset[0], -s * su + c * sv + offset[1]};
    }
};

enum class AlphaMode { opaque, mask, blend };

/// Shading parameters (the "dot3" equation of docs/scene-document.md). Colours are linear.
struct Material {
    std::array<float, 4> base_color{1, 1, 1, 1};
    TextureRef base_color_texture; ///< sRGB-encoded decal
    TextureRef normal_texture;     ///< tangent-space normal map, linear
    float normal_scale = 1;        ///< scales the map's x and y, as glTF does
    bool normal_y_down = false;    ///< DirectX-style map: green flipped
    Vec3f specular{0.5f, 0.5f, 0.5f};
    float shininess = 32;
    TextureRef gloss_texture;          ///< gloss map, linear, read from red (or 1 - green of glTF's
                                       ///< metallicRoughness)
    bool gloss_from_roughness = false; ///< gloss_texture is glTF's metallicRoughness texture
    // glTF metallic-roughness (shading pbr): base_color above, metalness from gloss_texture's
    // blue and roughness from its green where gloss_from_roughness, each times its factor.
    float metallic = 0;  ///< glTF metallicFactor (a glTF material without one has 1, as glTF)
    float roughness = 1; ///< glTF roughnessFactor (perceptual: alpha = roughness^2)
    TextureRef occlusion_texture; ///< linear, red; darkens indirect (environment) light only
    float occlusion_strength = 1;
    Vec3f emissive{0, 0, 0};     ///< linear radiance, times KHR_materials_emissive_strength
    TextureRef emissive_texture; ///< sRGB-encoded
    // glTF material extensions that shading pbr reads (docs/shading.md); dot3 shading ignores
    // them.
    bool unlit = false; ///< KHR_materials_unlit: the base colour as it is, no light at all
    float ior = 1.5f;   ///< KHR_materials_ior (1 or more): a dielectric's F0 = ((ior-1)/(ior+1))^2
    float specular_factor = 1;            ///< KHR_materials_specular: scales a dielectric's F
    Vec3f specular_color_factor{1, 1, 1}; ///< KHR_materials_specular: tints a dielectric's F0
    TextureRef specular_texture;          ///< KHR_materials_specular: alpha x specular_factor
    TextureRef specular_color_texture; ///< KHR_materials_specular: sRGB RGB x specular_color_factor
    /// KHR_materials_clearcoat: a second GGX lobe (F0 0.04) over the base, which it attenuates by
    /// 1 - clearcoat x Fresnel. `has_clearcoat` is whether the material has the extension.
    bool has_clearcoat = false;
    float clearcoat = 0;                    ///< clearcoatFactor, times clearcoat_texture's red
    TextureRef clearcoat_texture;           ///< linear, red
    float clearcoat_roughness = 0;          ///< clearcoatRoughnessFactor (perceptual), times green
    TextureRef clearcoat_roughness_texture; ///< linear, green
    TextureRef clearcoat_normal_texture;    ///< the coat's own normal map (none: the geometry's)
    float clearcoat_normal_scale = 1;       ///< scales that map's x and y
    /// KHR_materials_transmission (approximated: the environment seen straight through the
    /// surface, which is still drawn opaque): the share of the dielectric's diffuse lobe replaced
    /// by transmitted light.
    float transmission = 0;
    TextureRef transmission_texture; ///< linear, red, times transmission
    bool double_sided = false;
    AlphaMode alpha_mode = AlphaMode::opaque;
    float alpha_cutoff = 0.5f;
};

/// What a glTF primitive without a material is drawn with: glTF's default material (white, fully
/// metallic, fully rough; the dot3 fields as Material's defaults).
inline Material gltf_default_material() {
    Material m;
    m.metallic = 1;
    return m;
}

/// A decoded texture: 8-bit RGBA, top row first.
struct Texture {
    Image image;
    std::string name;
};

/// A morph target's deltas, in the same space as its primitive's attributes (3 floats a vertex
/// each, or empty where the target does not move that attribute).
struct MorphTarget {
    std::vector<float> positions, normals, tangents;
};

using Mat4d = std::array<double, 16>; ///< column-major, as glTF

/// A node of the glTF node forest: its rest transform (TRS, or a matrix that animation cannot
/// target) and its parent.
struct Node {
    std::array<double, 3> translation{0, 0, 0};
    std::array<double, 4> rotation{0, 0, 0, 1}; ///< unit quaternion x, y, z, w
    std::array<double, 3> scale{1, 1, 1};
    std::optional<Mat4d> matrix;
    int parent = -1;
    std::string name;
};

struct Skin {
    std::vector<int> joints;                  ///< node indices
    std::vector<Mat4d> inverse_bind_matrices; ///< one a joint (identity where the asset has none)
};

/// A glTF animation sampler: keyframe times and values (for CUBICSPLINE, in-tangent, value,
/// out-tangent per key), `width` floats a value (3 translation/scale, 4 rotation, targets weights).
struct AnimationSampler {
    enum class Interpolation { linear, step, cubic_spline };
    Interpolation interpolation = Interpolation::linear;
    std::vector<float> times;
    std::vector<float> values;
    int width = 1;
};

struct AnimationChannel {
    enum class Path { translation, rotation, scale, weights };
    int sampler = 0;
    int node = 0;
    Path path = Path::translation;
};

struct Animation {
    std::string name;
    std::vector<AnimationSampler> samplers;
    std::vector<AnimationChannel> channels;
    float start = 0, end = 0; ///< seconds: the first and last keyframe over all samplers
};

/// What moves: the node forest, skins and animations of a glTF that has skins, morph targets or
/// animations (a scene without any has no Rig and renders exactly as before).
struct Rig {
    std::vector<Node> nodes;
    std::vector<Skin> skins;
    std::vector<Animation> animations;
};

/// One triangle list, already in world space (node transforms applied; a mirroring transform
/// reverses the winding so front faces stay counter-clockwise).
struct Primitive {
    std::vector<float> positions; ///< 3 a vertex
    std::vector<float> normals;   ///< 3 a vertex, or empty
    /// The vertices whose NORMAL was of zero length or not finite, ascending: the loader gave
    /// each the area-weighted normal of its triangles (lint's normal_invalid).
    std::vector<std::uint32_t> invalid_normals;
    std::vector<float> tangents;         ///< 4 a vertex, or empty (glTF TANGENT)
    std::vector<std::vector<float>> uvs; ///< UV sets, 2 floats a vertex each
    /// COLOR_0 as linear RGBA, 4 floats a vertex (RGB accessors get alpha 1), or empty; shading
    /// pbr multiplies the base colour by it (glTF 2.0 3.9.2).
    std::vector<float> colors;
    std::vector<std::uint32_t> indices; ///< 3 a triangle
    int material = -1;                  ///< index into Scene::materials, -1: default
    /// KHR_materials_variants: (variant index, material) for each variant that changes it.
    std::vector<std::pair<int, int>> variant_materials;
    int mesh = 0;      ///< glTF mesh index (0 for a scene document mesh)
    int primitive = 0; ///< index within the mesh
    std::string name;
    // Animation (set only when the scene has a Rig). A skinned primitive keeps its attributes in
    // the mesh's own space (glTF ignores a skinned mesh node's transform); any other primitive is
    // baked with its node's rest world matrix, and moves by world(t) * inverse(rest world).
    int node = -1;              ///< index into Rig::nodes
    int skin = -1;              ///< index into Rig::skins, -1: not skinned
    std::vector<float> joints;  ///< 4 a vertex (JOINTS_0, indices into the skin's joints)
    std::vector<float> weights; ///< 4 a vertex (WEIGHTS_0, summing to 1)
    std::vector<MorphTarget> targets;
    std::vector<float> morph_weights; ///< the default weights (node's, else mesh's), one a target
    std::size_t vertex_count() const { return positions.size() / 3; }
};

struct Light {
    enum class Type { directional, point };
    Type type = Type::directional;
    Vec3f direction{0, 0, -1}; ///< the way the light travels (world space)
    Vec3f position{0, 0, 0};
    Vec3f color{1, 1, 1};
    float intensity = 1;
    Vec3f attenuation{1, 0, 0}; ///< constant, linear, quadratic (point lights)
};

/// A camera from the asset (glTF) or the request.
struct Camera {
    bool orthographic = false;
    float yfov_degrees = 45;
    float xmag = 1, ymag = 1; ///< orthographic half-extents
    std::optional<Vec3f> position, target;
    Vec3f up{0, 1, 0};
    float yaw = 0, pitch = 15; ///< degrees, orbiting the model (about +Y; up from +Z)
};

struct Scene {
    std::vector<Primitive> primitives;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<Light> lights; ///< from KHR_lights_punctual
    /// The glTF scene's camera nodes in the node walk's order (depth first, children in order),
    /// each placed by its node's world matrix; `camera=asset:N` renders through the N-th.
    std::vector<Camera> cameras;
    std::vector<std::string>
        notes;              ///< things skipped, e.g. "meshes[2].primitives[0]: points skipped"
    std::optional<Rig> rig; ///< skins, morph targets, animations (glTF only)
    std::vector<std::string> variants; ///< KHR_materials_variants' names, in the file's order
};

/// Gives each primitive its material in the KHR_materials_variants variant called `name` (or
/// given by its index), keeping the default material where the variant maps none. An unknown
/// name is unusable, listing the scene's variants.
Status select_variant(Scene &scene, std::string_view name);

/// Limits applied before allocation (defaults from the scene-input contract).
struct LoadLimits {
    std::size_t max_bytes = 64u << 20;    ///< a whole model or document
    int max_json_depth = 64;              ///< nesting of objects and arrays
    std::size_t max_string = 64u << 20;   ///< one JSON string
    std::size_t max_array = 30u << 20;    ///< elements of one JSON array
    std::size_t max_vertices = 10u << 20; ///< per primitive
    std::size_t max_indices = 30u << 20;  ///< per primitive
    std::size_t max_total_vertices = 20u << 20;
    ImageLimits image;                                ///< per image
    std::size_t max_decoded_image_bytes = 512u << 20; ///< all images of a request
    /// The request's memory and time budget: a model whose estimated expansion (buffers as
    /// parsed, geometry per node instance with its prepared and GPU copies, decoded images with
    /// their mips and GPU copies) is over budget.max_bytes is too_large before any of it exists.
    Budget budget;
};

/// Files that arrive with a model (multipart parts, or the files beside a .gltf), by URI.
using FileMap = std::map<std::string, std::vector<std::uint8_t>, std::less<>>;

/// Loads a GLB or a glTF JSON (told apart by the GLB magic). External URIs are looked up in
/// `files` (after percent-decoding); a URI that is absolute, has a scheme other than data:, or
/// climbs out with "..", is forbidden_uri naming it. Errors name the object, e.g. "accessors[3]".
Result<Scene> load_gltf(std::span<const std::uint8_t> bytes, const FileMap &files = {},
                        const LoadLimits &limits = {});

/// Checks a JSON text's nesting depth and string and array sizes with a SAX pass, before any
/// parser builds a tree of it. malformed on a syntax error, too_large past a limit.
Status check_json_shape(std::string_view json, const LoadLimits &limits);

} // namespace dot3
