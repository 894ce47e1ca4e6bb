#pragma once
// The DOT3 shaders (GLSL 3.30 core). NVIDIA, "Texture Space Bump Maps": per vertex, L and H move
// into the texture-space basis (T, B = cross(N, T) * w, N) "with a vertex program"; per pixel they
// are renormalized (the deck's cube-map normalization) and dotted with the normal map.
// Variants are compiled per #define set: LIGHTS, VIEW, HAS_NORMAL_MAP, HAS_BASE_MAP,
// HAS_GLOSS_MAP, GLOSS_FROM_ROUGHNESS, ALPHA_MASK, DEFORM, TONE_MAPPING (only when asked), and
// PBR, where the vertex stage also feeds pbr_shaders.hpp's fragment program.
//
// DEFORM (the deck's animated bases): morph targets add their deltas to position, N, T and the
// anisotropic magnitudes (T lerped, then normalized; the magnitudes lerped: "lerp, normalize,
// rescale by the lerped length"); then the bone matrices blended by the weights move the
// position and T (which lie along the surface) by the matrix and N by its cofactor, the inverse
// transpose up to scale, so non-uniform scale keeps N perpendicular; B is rebuilt as
// cross(N, T) * w, the deck's cheaper option. A stretched mapping's magnitudes scale with the
// lengths the matrix gives T and B.

namespace dot3::gl {

inline constexpr const char *kSceneVertex = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_tangent;
layout(location = 3) in vec2 a_uv_normal;
layout(location = 4) in vec2 a_uv_material;
layout(location = 5) in vec2 a_aniso;

#ifdef DEFORM
layout(location = 6) in vec4 a_joints;
layout(location = 7) in vec4 a_weights;
uniform samplerBuffer u_joint_matrices; // 4 texels (columns) a matrix
uniform samplerBuffer u_morph;          // 3 texels a vertex a target
uniform bool u_skinned;
uniform int u_vertex_count;
uniform int u_morph_count;
uniform int u_morph_index[8];
uniform float u_morph_weight[8];

mat4 joint_matrix(float j) {
    int b = int(j + 0.5) * 4;
    return mat4(texelFetch(u_joint_matrices, b), texelFetch(u_joint_matrices, b + 1),
                texelFetch(u_joint_matrices, b + 2), texelFetch(u_joint_matrices, b + 3));
}
#endif

uniform mat4 u_view_projection;
uniform vec3 u_eye;
uniform vec4 u_light[LIGHTS]; // xyz: travel direction (w = 0) or position (w = 1)

out vec2 v_uv_normal;
out vec2 v_uv_material;
out vec3 v_world;
#if VIEW == 0
out vec3 v_L[LIGHTS];
out vec3 v_H[LIGHTS];
#ifdef PBR
layout(location = 8) in vec2 a_uv0; // TEXCOORD_0, TEXCOORD_1, untransformed: each texture's
layout(location = 9) in vec2 a_uv1; // own set and KHR_texture_transform are applied per pixel
layout(location = 10) in vec4 a_color; // COLOR_0
out vec2 v_uv0;
out vec2 v_uv1;
out vec4 v_color;
out vec3 v_V;    // texture space: the punctual lights' BRDF (pbr_shaders.hpp)
out vec3 v_T;    // world space: the per-pixel basis for image-based light
out vec3 v_N;
out float v_w;
#endif
#else
out vec3 v_T;
out vec3 v_B;
out vec3 v_N;
out float v_w;
#endif

void main() {
    vec3 position = a_position;
    vec2 aniso = a_aniso;
#ifdef DEFORM
    vec3 normal = a_normal;
    vec3 tangent = a_tangent.xyz;
    for (int i = 0; i < u_morph_count; ++i) {
        int b = (u_morph_index[i] * u_vertex_count + gl_VertexID) * 3;
        vec4 d0 = texelFetch(u_morph, b), d1 = texelFetch(u_morph, b + 1), d2 = texelFetch(u_morph, b + 2);
        float w = u_morph_weight[i];
        position += w * d0.xyz;
        normal += w * d1.xyz;
        tangent += w * d2.xyz;
        aniso += w * vec2(d0.w, d1.w);
    }
    mat4 M = u_skinned ? a_weights.x * joint_matrix(a_joints.x) + a_weights.y * joint_matrix(a_joints.y) +
                         a_weights.z * joint_matrix(a_joints.z) + a_weights.w * joint_matrix(a_joints.w)
                       : joint_matrix(0.0);
    mat3 L = mat3(M);
    mat3 C = mat3(cross(L[1], L[2]), cross(L[2], L[0]), cross(L[0], L[1]));
    float handed = dot(L[0], C[0]) < 0.0 ? -1.0 : 1.0;
    vec3 N0 = normalize(normal);
    vec3 T0 = normalize(tangent - N0 * dot(N0, tangent));
    vec3 B0 = cross(N0, T0) * a_tangent.w;
    position = (M * vec4(position, 1.0)).xyz;
    vec3 N = normalize(C * N0 * handed);
    vec3 Tm = L * T0;
    vec3 T = normalize(Tm - N * dot(N, Tm));
    vec3 B = cross(N, T) * a_tangent.w;
    // Stretch from the bones: the lengths the matrix gives S and T, kept as a ratio.
    vec2 stretch = vec2(length(Tm), length(L * B0));
    aniso *= stretch / sqrt(max(stretch.x * stretch.y, 1e-30));
#else
    vec3 N = normalize(a_normal);
    vec3 T = normalize(a_tangent.xyz - N * dot(N, a_tangent.xyz));
    vec3 B = cross(N, T) * a_tangent.w;
#endif
    v_uv_normal = a_uv_normal;
    v_uv_material = a_uv_material;
    v_world = position;
#if VIEW == 0
    vec3 V = normalize(u_eye - position);
#ifdef PBR
    // The BRDF's dot products need an orthonormal frame: no anisotropic rescale.
    aniso = vec2(1.0);
    v_V = vec3(dot(T, V), dot(B, V), dot(N, V));
    v_uv0 = a_uv0;
    v_uv1 = a_uv1;
    v_color = a_color;
    v_T = T;
    v_N = N;
    v_w = a_tangent.w;
    pbr_vertex(N); // pbr_shaders.hpp's per-vertex environment terms
#endif
    for (int i = 0; i < LIGHTS; ++i) {
        vec3 Ld = u_light[i].w > 0.5 ? normalize(u_light[i].xyz - position) : -u_light[i].xyz;
        vec3 H = normalize(Ld + V);
        // Into texture space; the anisotropic seed basis scales S and T by their magnitudes.
        v_L[i] = vec3(dot(T, Ld) * aniso.x, dot(B, Ld) * aniso.y, dot(N, Ld));
        v_H[i] = vec3(dot(T, H) * aniso.x, dot(B, H) * aniso.y, dot(N, H));
    }
#else
    v_T = T;
    v_B = B;
    v_N = N;
    v_w = a_tangent.w;
#endif
    gl_Position = u_view_projection * vec4(position, 1.0);
}
)";

inline constexpr const char *kSceneFragment = R"(
in vec2 v_uv_normal;
in vec2 v_uv_material;
in vec3 v_world;
#if VIEW == 0
in vec3 v_L[LIGHTS];
in vec3 v_H[LIGHTS];
#else
in vec3 v_T;
in vec3 v_B;
in vec3 v_N;
in float v_w;
#endif

uniform sampler2D u_normal_map;
uniform sampler2D u_base_map;
uniform sampler2D u_gloss_map;
uniform usamplerBuffer u_lint;
uniform vec4 u_base_color;
uniform vec3 u_specular;
uniform float u_shininess;
uniform float u_normal_scale;
uniform float u_normal_y;      // 1, or -1 for a DirectX-style map
uniform float u_alpha_cutoff;
uniform bool u_double_sided;
uniform vec3 u_ambient;
uniform vec4 u_light_color[LIGHTS];    // rgb * intensity; w = 1 for point lights
uniform vec3 u_light_position[LIGHTS];
uniform vec3 u_attenuation[LIGHTS];    // constant, linear, quadratic
uniform vec3 u_lint_colors[6];
uniform vec3 u_handedness_colors[2];
uniform float u_exposure; // 2^exposure

out vec4 frag;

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

void main() {
    vec4 base = u_base_color;
#ifdef HAS_BASE_MAP
    base *= material_texture(u_base_map, v_uv_material); // sRGB texture: decoded to linear by the sampler
#endif
#ifdef ALPHA_MASK
    if (base.a < u_alpha_cutoff) discard;
    base.a = 1.0;
#endif
    vec3 n = texture_normal();
    // A double-sided material's back faces get the reversed normal.
    float side = (gl_FrontFacing || !u_double_sided) ? 1.0 : -1.0;
#if VIEW == 0
    float gloss = 1.0;
#ifdef HAS_GLOSS_MAP
#ifdef GLOSS_FROM_ROUGHNESS
    gloss = 1.0 - material_texture(u_gloss_map, v_uv_material).g;
#else
    gloss = material_texture(u_gloss_map, v_uv_material).r;
#endif
#endif
    vec3 color = u_ambient * base.rgb;
    for (int i = 0; i < LIGHTS; ++i) {
        vec3 L = normalize(v_L[i]);
        vec3 H = normalize(v_H[i]);
        float ndl = side * dot(n, L);
        if (ndl > 0.0) {
            float attenuation = 1.0;
            if (u_light_color[i].w > 0.5) {
                float d = length(u_light_position[i] - v_world);
                attenuation = 1.0 / max(u_attenuation[i].x + u_attenuation[i].y * d + u_attenuation[i].z * d * d, 1e-6);
            }
            float ndh = max(side * dot(n, H), 0.0);
            color += u_light_color[i].rgb * attenuation * (base.rgb * ndl + u_specular * gloss * pow(ndh, u_shininess));
        }
    }
#ifdef TONE_MAPPING
    color = tone_map(color * u_exposure); // only when a request asks: today's output otherwise
#endif
    frag = vec4(color, base.a);
#elif VIEW == 1
    // MikkTSpace's own reconstruction (mikktspace.h): the bitangent is rebuilt per pixel from the
    // interpolated, unnormalized normal and tangent, and only the combination is normalized.
    vec3 B = (v_w < 0.0 ? -1.0 : 1.0) * cross(v_N, v_T);
    vec3 world = normalize(v_T * n.x + B * n.y + v_N * n.z) * side;
    frag = vec4(world * 0.5 + 0.5, 1.0);
#elif VIEW == 2
    frag = vec4(normalize(v_T) * 0.5 + 0.5, 1.0);
#elif VIEW == 3
    frag = vec4(normalize(v_B) * 0.5 + 0.5, 1.0);
#elif VIEW == 4
    frag = vec4(v_w >= 0.0 ? u_handedness_colors[0] : u_handedness_colors[1], 1.0);
#elif VIEW == 5
    // 8 checker cells per UV unit; red grows with u, green with v (downward in the texture).
    vec2 uv = v_uv_normal;
    int cell = (int(floor(uv.x * 8.0)) + int(floor(uv.y * 8.0))) & 1;
    frag = vec4(fract(uv.x), fract(uv.y), cell == 1 ? 0.8 : 0.2, 1.0);
#else
    uint finding = texelFetch(u_lint, gl_PrimitiveID).r;
    frag = vec4(u_lint_colors[finding], 1.0);
#endif
}
)";

} // namespace dot3::gl
