#pragma once
// Shading "pbr" (GLSL 3.30 core): glTF 2.0's metallic-roughness BRDF (the specification's
// Appendix B: Trowbridge-Reitz/GGX D, Smith height-correlated V, Schlick F), lit by the punctual
// lights the deck's way and by the prefiltered environment, then tone mapped.
//
// Punctual lights: the vertex stage (shaders.hpp's kSceneVertex with PBR defined) moves L, H and
// V into the texture-space basis per vertex; here they are renormalized and dotted with the
// normal map's vector, as the DOT3 equation does. Image-based light needs world directions, so
// the perturbed normal is also rebuilt in world space per pixel as MikkTSpace does: bitangent =
// w * cross(N, T) from the unnormalized interpolated N and T, the map's vector combined, then
// normalized. Environment: specular from the GGX-prefiltered equirectangular chain (level =
// roughness * (levels - 1)) times the split-sum DFG table, diffuse from spherical harmonics,
// with Fdez-Aguera's multiple-scattering compensation ("A Multiple-Scattering Microfacet Model
// for Real-Time Image-based Lighting", 2019) so a white furnace comes back white.
//
// Material extensions: KHR_materials_ior and KHR_materials_specular set the dielectric's F0
// (min(((ior - 1) / (ior + 1))^2 * specularColorFactor, 1), computed on the CPU) and its
// specular weight (specularFactor: the Fresnel term scaled, the diffuse keeping what it leaves),
// as the extensions' specifications write dielectric_brdf, its textures (specularTexture's
// alpha, specularColorTexture's sRGB colour) per pixel; KHR_materials_unlit (UNLIT) writes
// the base colour and emission without light.
//
// KHR_materials_clearcoat (CLEARCOAT), as its specification layers it: a second GGX lobe with
// F0 0.04 and its own roughness over the whole base material, which is attenuated by
// 1 - clearcoat * Fc, Fc = Schlick(0.04, N_c.V) with the coat's normal N_c (its own normal map,
// read in the same texture-space basis as the base map, or the geometry's normal). Punctual
// lights reach the coat through the same texture-space L, V and H as the base lobe; the
// environment through its own reflection about N_c, rebuilt in world space as the base normal
// is, times the same DFG table at the coat's roughness.
//
// KHR_materials_transmission (TRANSMISSION), approximated: the dielectric's diffuse lobe is
// replaced by transmission times the environment seen straight through the surface (along the
// view ray, prefiltered at the surface's roughness, tinted by the base colour), as the
// extension's mix(diffuse, specular_btdf, transmission) writes it; no refraction, no other
// objects, punctual lights only lose that share of the diffuse, and the surface stays opaque.
//
// Cost on llvmpipe, which shades every 4 x 4 block a triangle touches, 8 pixels at a time, and
// twice at 4x MSAA along every edge, so a per-pixel term costs far more than its pixels
// (docs/shading.md measures each): where no normal map perturbs the normal, the diffuse
// environment light (order-2 spherical harmonics, as smooth as light gets) is evaluated at the
// vertices and interpolated (VERTEX_IRRADIANCE, kPbrVertex), exactly so on flat faces; where the
// roughness is one value over a draw, the base lobe reads its reflection from a specular slice
// (SPECULAR_SLICE, kSpecularSliceFragment) in place of the chain and its DFG pair from uniforms
// (DFG_ROW) in place of the table; a draw of one metalness, 0 or 1, has it as a constant
// (METALLIC).
//
// Variants: LIGHTS, POINT_LIGHTS (some light has a position: its attenuation is computed),
// HAS_COLOR (COLOR_0 is not all white), METALLIC (0 or 1: the draw's one metalness),
// HAS_NORMAL_MAP, HAS_BASE_MAP, HAS_METALLIC_ROUGHNESS_MAP, HAS_OCCLUSION_MAP, HAS_EMISSIVE_MAP,
// HAS_SPECULAR_MAP, HAS_SPECULAR_COLOR_MAP, CLEARCOAT, HAS_CLEARCOAT_MAP,
// HAS_CLEARCOAT_ROUGHNESS_MAP, HAS_CLEARCOAT_NORMAL_MAP, TRANSMISSION, HAS_TRANSMISSION_MAP,
// ALPHA_MASK, ENVIRONMENT, VERTEX_IRRADIANCE, SPECULAR_SLICE, DFG_ROW (the row's size, see
// base_dfg), TONE_MAPPING, UNLIT, FOOTPRINT_GUARD (see kMaterialTexture).

namespace dot3::gl {

/// material_texture(): a material texture's filtered read. Under FOOTPRINT_GUARD (defined where
/// the draw's textures are filtered anisotropically) a pixel whose footprint is wider than the
/// whole texture reads the coarsest level directly. llvmpipe's anisotropic filter is an
/// elliptical average that visits every texel of the footprint's bounding box at the level it
/// picks, and past the coarsest level that box has no bound: a sliver triangle seen edge on
/// (common under MSAA) made one pixel cost millions of reads and a 16-frame sheet 20x slower.
/// There the coarsest level (the texture's mean) is what any filter returns, and the filtered
/// read gets a constant coordinate so its own footprint is empty. That texel is fetched by its
/// level's number (GL_ARB_texture_query_levels, which program_for enables with the guard), not
/// by a filtered textureLod: llvmpipe runs both sides of the branch for every pixel, and a
/// filtered read per texture cost ~4 ms a textured 256^2 thumbnail (docs/shading.md). Where the
/// coarsest level is 1 x 1 (dot3's chains are, unless the deadline stopped them early) the two
/// reads are the same texel. Prepended to both fragment programs; without FOOTPRINT_GUARD it is
/// texture().
inline constexpr const char *kMaterialTexture = R"(
vec4 material_texture(sampler2D s, vec2 uv) {
#ifdef FOOTPRINT_GUARD
    vec2 w = fwidth(uv);
    bool wide = !(max(w.x, w.y) <= 2.0); // a derivative over one whole texture: the last level
    vec4 c = texture(s, wide ? vec2(0.5) : uv);
    if (wide) {
        c = texelFetch(s, ivec2(0), textureQueryLevels(s) - 1);
    }
    return c;
#else
    return texture(s, uv);
#endif
}
)";

/// tone_map(): TONE_MAPPING 1 is Khronos PBR Neutral (the reference GLSL of the Khronos 3D
/// Commerce "PBR Neutral" specification), 2 is ACES as Stephen Hill's fit (BakingLab's
/// ACES.hlsl: sRGB to ACES input matrix, RRT + ODT rational fit, output matrix), 0 clamps.
/// Prepended to both fragment programs; nothing of it is compiled without TONE_MAPPING.
inline constexpr const char *kToneMapping = R"(
#ifdef TONE_MAPPING
vec3 tone_map(vec3 c) {
#if TONE_MAPPING == 1
    const float start_compression = 0.8 - 0.04;
    const float desaturation = 0.15;
    float x = min(c.r, min(c.g, c.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    c -= offset;
    float peak = max(c.r, max(c.g, c.b));
    if (peak < start_compression) return c;
    const float d = 1.0 - start_compression;
    float new_peak = 1.0 - d * d / (peak + d - start_compression);
    c *= new_peak / peak;
    float g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return mix(c, vec3(new_peak), g);
#elif TONE_MAPPING == 2
    const mat3 to_aces = mat3(0.59719, 0.07600, 0.02840,
                              0.35458, 0.90834, 0.13383,
                              0.04823, 0.01566, 0.83777);
    const mat3 from_aces = mat3(1.60475, -0.10208, -0.00327,
                                -0.53108, 1.10813, -0.07276,
                                -0.07367, -0.00605, 1.07602);
    c = to_aces * c;
    c = (c * (c + 0.0245786) - 0.000090537) / (c * (0.983729 * c + 0.4329510) + 0.238081);
    return clamp(from_aces * c, 0.0, 1.0);
#else
    return clamp(c, 0.0, 1.0);
#endif
}
#endif
)";

/// The environment's rotation and its diffuse light as spherical harmonics, split by parity so a
/// back face (the normal reversed) flips only the odd band: E(n) = even(n) + odd(n), E(-n) =
/// even(n) - odd(n). u_sh holds irradiance / pi, Ramamoorthi and Hanrahan's order-2 terms.
/// Prepended to shading pbr's vertex and fragment programs.
inline constexpr const char *kEnvironmentLight = R"(
uniform vec3 u_sh[9];            // irradiance / pi
uniform vec2 u_environment_turn; // cos, sin of the environment's rotation about +Y

// The environment turned by its rotation: the world direction d reads the image at R_y(-r) d.
vec3 environment_direction(vec3 d) {
    vec2 t = u_environment_turn;
    return vec3(t.x * d.x - t.y * d.z, d.y, t.y * d.x + t.x * d.z);
}

// The equirectangular image's coordinates of the (turned) direction d: u from atan(z, x), v = 0
// at +Y.
vec2 equirectangular_uv(vec3 d) {
    return vec2(0.5 + atan(d.z, d.x) / (2.0 * 3.14159265358979),
                acos(clamp(d.y, -1.0, 1.0)) / 3.14159265358979);
}

vec2 sign_not_zero(vec2 v) {
    return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

vec3 irradiance_even(vec3 d) {
    return u_sh[0] * 0.282095
         + u_sh[4] * 1.092548 * d.x * d.y + u_sh[5] * 1.092548 * d.y * d.z
         + u_sh[6] * 0.315392 * (3.0 * d.z * d.z - 1.0) + u_sh[7] * 1.092548 * d.x * d.z
         + u_sh[8] * 0.546274 * (d.x * d.x - d.y * d.y);
}

vec3 irradiance_odd(vec3 d) {
    return u_sh[1] * 0.488603 * d.y + u_sh[2] * 0.488603 * d.z + u_sh[3] * 0.488603 * d.x;
}
)";

/// pbr_vertex(N): shading pbr's per-vertex terms (VERTEX_IRRADIANCE above) from the vertex's
/// world-space unit normal. Prepended to the vertex program (kSceneVertex) under PBR, after
/// kEnvironmentLight.
inline constexpr const char *kPbrVertex = R"(
#ifdef VERTEX_IRRADIANCE
out vec3 v_irradiance_even;
out vec3 v_irradiance_odd;
#endif

void pbr_vertex(vec3 N) {
#ifdef VERTEX_IRRADIANCE
    vec3 d = environment_direction(N);
    v_irradiance_even = irradiance_even(d);
    v_irradiance_odd = irradiance_odd(d);
#endif
}
)";

/// How far a base lobe's roughness is widened by the geometry (kPbrFragment's WIDENING_FULL and
/// WIDENING_NONE, defined from these): in full, as three.js (model-viewer) widens it, up to
/// `full`; fading linearly to none at `none`. A draw of one roughness at or above `none` is
/// shaded at exactly that roughness, so it may read a specular slice; below it the widening
/// varies the roughness per pixel and the draw reads the chain. The widening matters near a
/// mirror: on a curved face at 256 px it adds a few hundredths, the whole lobe of a roughness of
/// 0.1 (docs/shading.md, "Roughness widening", has what it does to fidelity).
struct GeometryWidening {
    float full = 0.1f;
    float none = 0.2f;
};
inline constexpr GeometryWidening kGeometryWidening;

/// The specular slice (SPECULAR_SLICE): where a draw's roughness is one value, the chain's
/// trilinear read at that roughness's level, resampled once into an octahedral map (Engelhardt and
/// Dachsbacher, "Octahedron Environment Maps", 2008; +Y at the centre, -Y at the corners) of
/// (N + 2)^2 texels with a one-texel border that continues the map across its folded edges, so
/// that a bilinear read anywhere inside needs no wrap. The pbr program then reads it with one
/// bilinear fetch and a few adds in place of atan, acos and a trilinear fetch of the chain: the
/// costliest part of its environment block on llvmpipe. A full-screen triangle, no vertex input;
/// kEnvironmentLight is prepended to the fragment program.
inline constexpr const char *kSpecularSliceVertex = R"(
void main() {
    gl_Position = vec4(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1), 0.0, 1.0);
}
)";

inline constexpr const char *kSpecularSliceFragment = R"(
uniform sampler2D u_environment;
uniform float u_lod;   // the chain's level: roughness * (levels - 1)
uniform float u_inner; // N
out vec4 frag;

void main() {
    // The texel's place on the octahedral square, [-1, 1] inside; the border folds back in (the
    // map's edges are mirrored about their midpoints).
    vec2 p = (gl_FragCoord.xy - 0.5 * (u_inner + 2.0)) / (0.5 * u_inner);
    if (abs(p.x) > 1.0) {
        p = vec2(sign(p.x) * 2.0 - p.x, -p.y);
    }
    if (abs(p.y) > 1.0) {
        p = vec2(-p.x, sign(p.y) * 2.0 - p.y);
    }
    vec3 n = vec3(p.x, 1.0 - abs(p.x) - abs(p.y), p.y);
    if (n.y < 0.0) {
        n.xz = (1.0 - abs(n.zx)) * sign_not_zero(n.xz);
    }
    frag = vec4(textureLod(u_environment, equirectangular_uv(normalize(n)), u_lod).rgb, 1.0);
}
)";

inline constexpr const char *kPbrFragment = R"(
in vec2 v_uv_normal;
in vec3 v_world;
in vec3 v_L[LIGHTS];
in vec3 v_H[LIGHTS];
in vec3 v_V;
in vec3 v_T;
in vec3 v_N;
in float v_w;
in vec2 v_uv0;
in vec2 v_uv1;
in vec4 v_color;
#ifdef VERTEX_IRRADIANCE
in vec3 v_irradiance_even;
in vec3 v_irradiance_odd;
#endif

uniform sampler2D u_normal_map;
uniform sampler2D u_base_map;
uniform sampler2D u_gloss_map;     // glTF metallicRoughness: B metalness, G roughness
uniform sampler2D u_occlusion_map; // R
uniform sampler2D u_emissive_map;  // sRGB
uniform sampler2D u_environment;   // equirectangular, mip i prefiltered for roughness i / (levels - 1)
uniform sampler2D u_dfg;           // (N.V, roughness) -> (A, B)
uniform vec4 u_base_color;
uniform float u_metallic;
uniform float u_roughness;
uniform vec3 u_dielectric_f0;     // 0.04 for glTF's default ior 1.5, times specularColorFactor
uniform float u_specular_weight;  // KHR_materials_specular's specularFactor
uniform sampler2D u_specular_map;       // A: times specularFactor
uniform sampler2D u_specular_color_map; // sRGB: times specularColorFactor
uniform float u_clearcoat;
uniform float u_clearcoat_roughness;
uniform float u_clearcoat_normal_scale;
uniform sampler2D u_clearcoat_map;           // R
uniform sampler2D u_clearcoat_roughness_map; // G
uniform sampler2D u_clearcoat_normal_map;
uniform float u_transmission;
uniform sampler2D u_transmission_map;        // R
uniform float u_occlusion_strength;
uniform vec3 u_emissive;
uniform float u_normal_scale;
uniform float u_normal_y;
uniform float u_alpha_cutoff;
uniform bool u_double_sided;
uniform vec3 u_eye;
uniform vec4 u_light_color[LIGHTS];
uniform vec3 u_light_position[LIGHTS];
uniform vec3 u_attenuation[LIGHTS];
uniform float u_environment_intensity;
uniform float u_environment_levels;
#ifdef DFG_ROW
// The DFG table's row at the draw's roughness (DFG_ROW texels, N.V at their centres): each
// (A, B, and the step to the next texel's A, B).
uniform vec4 u_dfg_row[DFG_ROW];
#endif
#ifdef SPECULAR_SLICE
uniform sampler2D u_specular_slice; // kSpecularSlice's octahedral map at this draw's roughness
uniform float u_slice_scale;        // 0.5 * N / (N + 2): the N x N square inside its border
#endif
uniform float u_exposure;        // 2^exposure
// Each texture's UV set (0 or 1) and KHR_texture_transform (uv' = T R S uv as a matrix).
uniform int u_base_set;
uniform mat3 u_base_transform;
uniform int u_metallic_roughness_set;
uniform mat3 u_metallic_roughness_transform;
uniform int u_occlusion_set;
uniform mat3 u_occlusion_transform;
uniform int u_emissive_set;
uniform mat3 u_emissive_transform;
uniform int u_specular_set;
uniform mat3 u_specular_transform;
uniform int u_specular_color_set;
uniform mat3 u_specular_color_transform;
uniform int u_clearcoat_set;
uniform mat3 u_clearcoat_transform;
uniform int u_clearcoat_roughness_set;
uniform mat3 u_clearcoat_roughness_transform;
uniform int u_clearcoat_normal_set;
uniform mat3 u_clearcoat_normal_transform;
uniform int u_transmission_set;
uniform mat3 u_transmission_transform;

out vec4 frag;

const float PI = 3.14159265358979;

vec2 texture_uv(int set, mat3 transform) {
    return (transform * vec3(set == 1 ? v_uv1 : v_uv0, 1.0)).xy;
}

vec3 texture_normal() {
    vec3 n = vec3(0.0, 0.0, 1.0);
#ifdef HAS_NORMAL_MAP
    n = material_texture(u_normal_map, v_uv_normal).xyz * 2.0 - 1.0;
    n.y *= u_normal_y;
    n.xy *= u_normal_scale;
    n = normalize(n);
#endif
    return n;
}

// The clear coat's normal in the texture-space basis: its own map (with its scale), else the
// geometry's normal, as KHR_materials_clearcoat says.
vec3 clearcoat_normal() {
    vec3 n = vec3(0.0, 0.0, 1.0);
#ifdef HAS_CLEARCOAT_NORMAL_MAP
    n = material_texture(u_clearcoat_normal_map, texture_uv(u_clearcoat_normal_set, u_clearcoat_normal_transform)).xyz * 2.0 - 1.0;
    n.y *= u_normal_y;
    n.xy *= u_clearcoat_normal_scale;
    n = normalize(n);
#endif
    return n;
}

// glTF 2.0 Appendix B.3.2: D (Trowbridge-Reitz) and V (Smith height-correlated).
float distribution(float n_dot_h, float alpha) {
    float a2 = alpha * alpha;
    float f = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    return a2 / (PI * f * f);
}

float visibility(float n_dot_l, float n_dot_v, float alpha) {
    float a2 = alpha * alpha;
    float gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    float gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    return 0.5 / max(gv + gl, 1e-7);
}

// glTF 2.0 Appendix B.3.5: metal_brdf and dielectric_brdf mixed by metalness.
// `f0` and `weight` are the dielectric's (KHR_materials_ior and _specular); `transmission`
// takes that share of its diffuse lobe away (the light it lets through is not drawn).
vec3 brdf(vec3 base, float metallic, float alpha, vec3 f0, float weight, float transmission,
          float n_dot_l, float n_dot_v, float n_dot_h, float v_dot_h) {
    float specular = visibility(n_dot_l, n_dot_v, alpha) * distribution(n_dot_h, alpha);
    float schlick = pow(1.0 - v_dot_h, 5.0);
    vec3 metal = specular * (base + (1.0 - base) * schlick);
    vec3 f = weight * (f0 + (1.0 - f0) * schlick);
    vec3 dielectric = mix(base / PI * (1.0 - transmission), vec3(specular), f);
    return mix(dielectric, metal, metallic);
}

// KHR_materials_clearcoat's layer for one light: GGX with F0 0.04 (ior 1.5) and the coat's alpha.
float clearcoat_brdf(float alpha, float n_dot_l, float n_dot_v, float n_dot_h, float v_dot_h) {
    float f = 0.04 + 0.96 * pow(1.0 - v_dot_h, 5.0);
    return f * visibility(n_dot_l, n_dot_v, alpha) * distribution(n_dot_h, alpha);
}

vec3 environment_specular(vec3 r, float roughness) {
    vec2 uv = equirectangular_uv(environment_direction(r));
    return textureLod(u_environment, uv, roughness * (u_environment_levels - 1.0)).rgb;
}

// The base lobe's reflected light along the world direction r: from the draw's slice (a plain
// bilinear read, no atan or acos) where SPECULAR_SLICE, else from the chain.
vec3 reflected_light(vec3 r, float roughness) {
#ifdef SPECULAR_SLICE
    vec3 d = environment_direction(r);
    vec3 n = d / (abs(d.x) + abs(d.y) + abs(d.z));
    vec2 p = n.y >= 0.0 ? n.xz : (1.0 - abs(n.zx)) * sign_not_zero(n.xz);
    return textureLod(u_specular_slice, 0.5 + p * u_slice_scale, 0.0).rgb;
#else
    return environment_specular(r, roughness);
#endif
}

// The base lobe's split-sum pair (A, B) at (N.V, roughness). Under DFG_ROW (the draw's roughness
// is one value) from the table's row at that roughness, held in uniforms: the same bilinear read
// along N.V, a uniform array's element in place of a texture fetch. The row is made on the CPU for
// clamp(u_roughness, 0, 1) and does not look at `roughness`: a draw whose base roughness changes
// per pixel (a texture, or one widened by the geometry) must not define DFG_ROW, and reads the
// table.
vec2 base_dfg(float n_dot_v, float roughness) {
#ifdef DFG_ROW
    float x = clamp(n_dot_v * float(DFG_ROW) - 0.5, 0.0, float(DFG_ROW - 1));
    vec4 k = u_dfg_row[int(x)];
    return k.xy + fract(x) * k.zw;
#else
    return texture(u_dfg, vec2(n_dot_v, roughness)).rg;
#endif
}

// The diffuse environment light at the world normal n (side: 1, or -1 on a double-sided
// material's back face), per vertex where VERTEX_IRRADIANCE.
vec3 environment_irradiance(vec3 n, float side) {
#ifdef VERTEX_IRRADIANCE
    return max(v_irradiance_even + side * v_irradiance_odd, vec3(0.0));
#else
    vec3 d = environment_direction(n);
    return max(irradiance_even(d) + irradiance_odd(d), vec3(0.0));
#endif
}

void main() {
    vec4 base = u_base_color;
#ifdef HAS_COLOR
    base *= v_color; // glTF 2.0 3.9.2: COLOR_0 multiplies the base colour
#endif
#ifdef HAS_BASE_MAP
    // sRGB texture: decoded to linear by the sampler.
    base *= material_texture(u_base_map, texture_uv(u_base_set, u_base_transform));
#endif
#ifdef ALPHA_MASK
    if (base.a < u_alpha_cutoff) discard;
    base.a = 1.0;
#endif
#ifdef UNLIT
    // KHR_materials_unlit: the base colour is the colour; viewers tone map it as any other.
    frag = vec4(tone_map(base.rgb * u_exposure), base.a);
    return;
#endif
#ifdef METALLIC
    // A draw that is all metal or all dielectric: the constant lets the compiler drop the other
    // half of every mix by metalness.
    float metallic = float(METALLIC);
#else
    float metallic = u_metallic;
#endif
    float roughness = u_roughness;
#ifdef HAS_METALLIC_ROUGHNESS_MAP
    vec4 mr = material_texture(u_gloss_map, texture_uv(u_metallic_roughness_set, u_metallic_roughness_transform));
    roughness *= mr.g;
    metallic *= mr.b;
#endif
    metallic = clamp(metallic, 0.0, 1.0);
    roughness = clamp(roughness, 0.0, 1.0);
#if !defined(SPECULAR_SLICE) || defined(CLEARCOAT)
    // As three.js (model-viewer) widens a roughness: at least 0.0525, plus the geometry normal's
    // change across the pixel (max |dFdx|, |dFdy| of the interpolated normal), so a near-mirror on
    // a curved face is not point-sampled into streaks. The base lobe's in full up to
    // WIDENING_FULL, fading to none at WIDENING_NONE (kGeometryWidening): a roughness at or above
    // that is the material's, one value over a draw, which a specular slice can hold.
    vec3 geometry_dn = max(abs(dFdx(normalize(v_N))), abs(dFdy(normalize(v_N))));
    float geometry_roughness = max(max(geometry_dn.x, geometry_dn.y), geometry_dn.z);
#endif
#ifndef SPECULAR_SLICE
    float widening = clamp((WIDENING_NONE - roughness) / (WIDENING_NONE - WIDENING_FULL), 0.0, 1.0);
    roughness = min(max(roughness, 0.0525) + widening * geometry_roughness, 1.0);
#endif
    // A floor on alpha keeps a mirror's highlight from vanishing between samples.
    float alpha = max(roughness * roughness, 0.002);
    // KHR_materials_specular: F0 = min(F0(ior) * colour factor * colour texture, 1), and the
    // weight times the specular texture's alpha.
    vec3 dielectric_f0 = u_dielectric_f0;
#ifdef HAS_SPECULAR_COLOR_MAP
    dielectric_f0 *= material_texture(u_specular_color_map, texture_uv(u_specular_color_set, u_specular_color_transform)).rgb;
#endif
    dielectric_f0 = min(dielectric_f0, vec3(1.0));
    float dielectric_weight = u_specular_weight;
#ifdef HAS_SPECULAR_MAP
    dielectric_weight *= material_texture(u_specular_map, texture_uv(u_specular_set, u_specular_transform)).a;
#endif
    float transmission = 0.0;
#ifdef TRANSMISSION
    transmission = u_transmission;
#ifdef HAS_TRANSMISSION_MAP
    transmission *= material_texture(u_transmission_map, texture_uv(u_transmission_set, u_transmission_transform)).r;
#endif
#endif
    vec3 n = texture_normal();
    float side = (gl_FrontFacing || !u_double_sided) ? 1.0 : -1.0;
    vec3 color = vec3(0.0);
#ifdef CLEARCOAT
    float clearcoat = u_clearcoat;
#ifdef HAS_CLEARCOAT_MAP
    clearcoat *= material_texture(u_clearcoat_map, texture_uv(u_clearcoat_set, u_clearcoat_transform)).r;
#endif
    float clearcoat_roughness = u_clearcoat_roughness;
#ifdef HAS_CLEARCOAT_ROUGHNESS_MAP
    clearcoat_roughness *= material_texture(u_clearcoat_roughness_map, texture_uv(u_clearcoat_roughness_set, u_clearcoat_roughness_transform)).g;
#endif
    clearcoat = clamp(clearcoat, 0.0, 1.0);
    // The coat is widened as three.js widens it, with no cap: it always reads the chain.
    clearcoat_roughness = min(max(clearcoat_roughness, 0.0525) + geometry_roughness, 1.0);
    float clearcoat_alpha = max(clearcoat_roughness * clearcoat_roughness, 0.002);
    vec3 nc = clearcoat_normal() * side;
    vec3 coat = vec3(0.0); // the coat layer's own light, before its weight
#endif

    // Punctual lights, in texture space.
    vec3 V = normalize(v_V);
    vec3 nt = n * side;
    float n_dot_v = max(dot(nt, V), 1e-4);
#ifdef CLEARCOAT
    float nc_dot_v = max(dot(nc, V), 1e-4);
#endif
    for (int i = 0; i < LIGHTS; ++i) {
        vec3 L = normalize(v_L[i]);
        vec3 H = normalize(v_H[i]);
        float n_dot_l = dot(nt, L);
        float attenuation = 1.0;
#ifdef POINT_LIGHTS
        if (u_light_color[i].w > 0.5) {
            float d = length(u_light_position[i] - v_world);
            attenuation = 1.0 / max(u_attenuation[i].x + u_attenuation[i].y * d + u_attenuation[i].z * d * d, 1e-6);
        }
#endif
        if (n_dot_l > 0.0) {
            vec3 f = brdf(base.rgb, metallic, alpha, dielectric_f0, dielectric_weight, transmission,
                          n_dot_l, n_dot_v, max(dot(nt, H), 0.0), max(dot(L, H), 0.0));
            color += u_light_color[i].rgb * attenuation * f * n_dot_l;
        }
#ifdef CLEARCOAT
        float nc_dot_l = dot(nc, L);
        if (nc_dot_l > 0.0) {
            coat += u_light_color[i].rgb * attenuation * nc_dot_l *
                    clearcoat_brdf(clearcoat_alpha, nc_dot_l, nc_dot_v, max(dot(nc, H), 0.0),
                                   max(dot(L, H), 0.0));
        }
#endif
    }

#ifdef ENVIRONMENT
    // MikkTSpace's per-pixel reconstruction, in world space.
    vec3 bitangent = (v_w < 0.0 ? -1.0 : 1.0) * cross(v_N, v_T);
    vec3 nw = normalize(v_T * n.x + bitangent * n.y + v_N * n.z) * side;
    vec3 Vw = normalize(u_eye - v_world);
    float ndv = clamp(dot(nw, Vw), 1e-4, 1.0);
    vec2 dfg = base_dfg(ndv, roughness);
    vec3 f0 = mix(dielectric_f0, base.rgb, metallic);
    float specular_weight = mix(dielectric_weight, 1.0, metallic); // metals keep all of theirs
    vec3 diffuse_color = base.rgb * (1.0 - metallic);
    vec3 fss_ess = specular_weight * (f0 * dfg.x + dfg.y);
    float ems = 1.0 - (dfg.x + dfg.y);
    vec3 f_avg = specular_weight * (f0 + (1.0 - f0) / 21.0);
    vec3 fms_ems = ems * fss_ess * f_avg / (1.0 - f_avg * ems);
    vec3 kd = diffuse_color * (1.0 - fss_ess - fms_ems);
    vec3 radiance = reflected_light(reflect(-Vw, nw), roughness) * u_environment_intensity;
    vec3 irradiance = environment_irradiance(nw, side) * u_environment_intensity;
    float occlusion = 1.0;
#ifdef HAS_OCCLUSION_MAP
    occlusion = 1.0 + u_occlusion_strength * (material_texture(u_occlusion_map, texture_uv(u_occlusion_set, u_occlusion_transform)).r - 1.0);
#endif
    // KHR_materials_transmission, approximated: the dielectric's diffuse share mixed with the
    // environment seen through it, as mix(diffuse, specular_btdf, transmission).
#ifdef TRANSMISSION
    vec3 through = environment_specular(-Vw, roughness) * u_environment_intensity;
    color += occlusion * (fss_ess * radiance + fms_ems * irradiance +
                          kd * mix(irradiance, through, transmission));
#else
    color += occlusion * (fss_ess * radiance + (fms_ems + kd) * irradiance);
#endif
#ifdef CLEARCOAT
    vec3 ncw = normalize(v_T * nc.x + bitangent * nc.y + v_N * nc.z);
    float ncw_dot_v = clamp(dot(ncw, Vw), 1e-4, 1.0);
    vec2 coat_dfg = texture(u_dfg, vec2(ncw_dot_v, clearcoat_roughness)).rg;
    coat += occlusion * (0.04 * coat_dfg.x + coat_dfg.y) *
            environment_specular(reflect(-Vw, ncw), clearcoat_roughness) * u_environment_intensity;
#endif
#endif

    vec3 emissive = u_emissive;
#ifdef HAS_EMISSIVE_MAP
    emissive *= material_texture(u_emissive_map, texture_uv(u_emissive_set, u_emissive_transform)).rgb;
#endif
    color += emissive;
#ifdef CLEARCOAT
    // KHR_materials_clearcoat: the base under the coat, its emission included, loses what the
    // coat reflects.
    float coat_fresnel = 0.04 + 0.96 * pow(1.0 - nc_dot_v, 5.0);
    color = color * (1.0 - clearcoat * coat_fresnel) + clearcoat * coat;
#endif
    frag = vec4(tone_map(color * u_exposure), base.a);
}
)";

} // namespace dot3::gl
