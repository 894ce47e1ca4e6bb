#pragma once
// The DOT3 shaders (GLSL 3.30 core). NVIDIA, "Texture Space Bump Maps": per vertex, L and H move
// into the texture-space basis (T, B = cross(N, T) * w, N) "with a vertex program"; per pixel they
// are renormalized (the deck's cube-map normalization) and dotted with the normal map.
// Variants are compiled per #define set: LIGHTS, VIEW, HAS_NORMAL_MAP, HAS_BASE_MAP,
// HAS_GLOSS_MAP, GLOSS_FROM_ROUGHNESS, ALPHA_MASK.

namespace dot3::gl {

inline constexpr const char *kSceneVertex = R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_tangent;
layout(location = 3) in vec2 a_uv_normal;
layout(location = 4) in vec2 a_uv_material;
layout(location = 5) in vec2 a_aniso;

uniform mat4 u_view_projection;
uniform vec3 u_eye;
uniform vec4 u_light[LIGHTS]; // xyz: travel direction (w = 0) or position (w = 1)

out vec2 v_uv_normal;
out vec2 v_uv_material;
out vec3 v_world;
#if VIEW == 0
out vec3 v_L[LIGHTS];
out vec3 v_H[LIGHTS];
#else
out vec3 v_T;
out vec3 v_B;
out vec3 v_N;
out float v_w;
#endif

void main() {
    vec3 N = normalize(a_normal);
    vec3 T = normalize(a_tangent.xyz - N * dot(N, a_tangent.xyz));
    vec3 B = cross(N, T) * a_tangent.w;
    v_uv_normal = a_uv_normal;
    v_uv_material = a_uv_material;
    v_world = a_position;
#if VIEW == 0
    vec3 V = normalize(u_eye - a_position);
    for (int i = 0; i < LIGHTS; ++i) {
        vec3 L = u_light[i].w > 0.5 ? normalize(u_light[i].xyz - a_position) : -u_light[i].xyz;
        vec3 H = normalize(L + V);
        // Into texture space; the anisotropic seed basis scales S and T by their magnitudes.
        v_L[i] = vec3(dot(T, L) * a_aniso.x, dot(B, L) * a_aniso.y, dot(N, L));
        v_H[i] = vec3(dot(T, H) * a_aniso.x, dot(B, H) * a_aniso.y, dot(N, H));
    }
#else
    v_T = T;
    v_B = B;
    v_N = N;
    v_w = a_tangent.w;
#endif
    gl_Position = u_view_projection * vec4(a_position, 1.0);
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
uniform vec3 u_lint_colors[5];
uniform vec3 u_handedness_colors[2];

out vec4 frag;

vec3 texture_normal() {
    vec3 n = vec3(0.0, 0.0, 1.0);
#ifdef HAS_NORMAL_MAP
    n = texture(u_normal_map, v_uv_normal).xyz * 2.0 - 1.0;
    n.y *= u_normal_y;
    n.xy *= u_normal_scale;
    n = normalize(n);
#endif
    return n;
}

void main() {
    vec4 base = u_base_color;
#ifdef HAS_BASE_MAP
    base *= texture(u_base_map, v_uv_material); // sRGB texture: decoded to linear by the sampler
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
    gloss = 1.0 - texture(u_gloss_map, v_uv_material).g;
#else
    gloss = texture(u_gloss_map, v_uv_material).r;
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
    frag = vec4(color, base.a);
#elif VIEW == 1
    vec3 world = normalize(v_T * n.x + v_B * n.y + v_N * n.z) * side;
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
