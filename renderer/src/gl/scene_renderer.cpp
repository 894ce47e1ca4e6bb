// dot3::render: uploads a prepared scene, draws it with the DOT3 shaders into a multisampled
// framebuffer, resolves and reads back.

#include "dot3/render.hpp"

#include "gl/context_impl.hpp"
#include "gl/pbr_shaders.hpp"
#include "gl/shaders.hpp"
#include "lint_seams.hpp"
#include "prepare/environment.hpp"
#include "prepare/mipmap.hpp"
#include "prepare/prepare.hpp"
#include "srgb.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>

namespace dot3 {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

int view_id(View v) {
    switch (v) {
    case View::shaded: return 0;
    case View::normal: return 1;
    case View::tangent: return 2;
    case View::bitangent: return 3;
    case View::handedness: return 4;
    case View::uv: return 5;
    case View::lint: return 6;
    }
    return 0;
}

// The clear colour for a background (linear, straight alpha) in the framebuffer's terms: the
// read-back is taken as premultiplied and the encoders divide its 8-bit sRGB colour by alpha, so a
// translucent background is stored as its sRGB colour times alpha (written back to linear for the
// sRGB framebuffer). Opaque and fully transparent backgrounds are cleared as given.
std::array<float, 4> premultiplied_clear(const std::array<float, 4> &bg) {
    if (bg[3] <= 0 || bg[3] >= 1) {
        return bg;
    }
    std::array<float, 4> out = bg;
    for (std::size_t c = 0; c < 3; ++c) {
        out[c] = detail::srgb_to_linear(detail::linear_to_srgb(bg[c]) * bg[3]);
    }
    return out;
}

// The program of a #define set: shading pbr's fragment program where PBR is defined, else the
// DOT3 one (the vertex stage is the same, with pbr's per-vertex terms before it under PBR).
Result<GLuint> program_for(RenderContext::Impl &ctx, const std::string &defines) {
    if (auto it = ctx.programs.find(defines); it != ctx.programs.end()) {
        return it->second;
    }
    // kMaterialTexture's footprint guard reads the coarsest level by number.
    const bool guard = defines.find("#define FOOTPRINT_GUARD ") != std::string::npos;
    const std::string header = std::string("#version 330 core\n") +
                               (guard ? "#extension GL_ARB_texture_query_levels : require\n" : "") +
                               defines;
    const bool pbr = defines.find("#define PBR ") != std::string::npos;
    const std::string pbr_vertex =
        pbr ? std::string(gl::kEnvironmentLight) + gl::kPbrVertex : std::string();
    auto p = gl::make_program(header + pbr_vertex + gl::kSceneVertex,
                              header + gl::kToneMapping + gl::kMaterialTexture +
                                  (pbr ? std::string(gl::kEnvironmentLight) + gl::kPbrFragment
                                       : std::string(gl::kSceneFragment)));
    if (!p) {
        return p.error();
    }
    ctx.programs.emplace(defines, *p);
    return *p;
}

// GL objects of one render, deleted on every path out.
struct Resources {
    std::vector<GLuint> buffers, vertex_arrays, textures, framebuffers, renderbuffers;
    ~Resources() {
        if (!buffers.empty())
            glDeleteBuffers(GLsizei(buffers.size()), buffers.data());
        if (!vertex_arrays.empty())
            glDeleteVertexArrays(GLsizei(vertex_arrays.size()), vertex_arrays.data());
        if (!textures.empty())
            glDeleteTextures(GLsizei(textures.size()), textures.data());
        if (!framebuffers.empty())
            glDeleteFramebuffers(GLsizei(framebuffers.size()), framebuffers.data());
        if (!renderbuffers.empty())
            glDeleteRenderbuffers(GLsizei(renderbuffers.size()), renderbuffers.data());
    }
    GLuint buffer() {
        GLuint b;
        glGenBuffers(1, &b);
        buffers.push_back(b);
        return b;
    }
    GLuint vertex_array() {
        GLuint b;
        glGenVertexArrays(1, &b);
        vertex_arrays.push_back(b);
        return b;
    }
    GLuint texture() {
        GLuint b;
        glGenTextures(1, &b);
        textures.push_back(b);
        return b;
    }
    GLuint framebuffer() {
        GLuint b;
        glGenFramebuffers(1, &b);
        framebuffers.push_back(b);
        return b;
    }
    GLuint renderbuffer() {
        GLuint b;
        glGenRenderbuffers(1, &b);
        renderbuffers.push_back(b);
        return b;
    }
};

// Uploads one mip level in bands of rows, checking the deadline between bands: an 8192^2 level
// is 256 MiB, which llvmpipe copies for seconds on a loaded machine. False once it passes.
// A 16-bit format gets its samples widened here (v * 257, exact): llvmpipe's own conversion
// from 8-bit texels took twice as long as the upload itself.
bool upload_level(GLint level, GLenum format, const Image &image, const Budget &budget) {
    const bool wide = format == GL_RGBA16;
    const GLenum type = wide ? GL_UNSIGNED_SHORT : GL_UNSIGNED_BYTE;
    glTexImage2D(GL_TEXTURE_2D, level, GLint(format), image.width, image.height, 0, GL_RGBA, type,
                 nullptr);
    constexpr std::size_t kBandBytes = 16u << 20;
    const std::size_t row_samples = std::size_t(image.width) * 4;
    const int rows = int(std::max<std::size_t>(1, kBandBytes / row_samples));
    std::vector<std::uint16_t> widened;
    for (int y = 0; y < image.height; y += rows) {
        if (!budget.check_deadline("uploading textures")) {
            return false;
        }
        const int n = std::min(rows, image.height - y);
        const std::uint8_t *band = image.at(0, y);
        if (!wide) {
            glTexSubImage2D(GL_TEXTURE_2D, level, 0, y, image.width, n, GL_RGBA, type, band);
            continue;
        }
        widened.resize(row_samples * std::size_t(n));
        for (std::size_t i = 0; i < widened.size(); ++i) {
            widened[i] = std::uint16_t(band[i] * 257u);
        }
        glTexSubImage2D(GL_TEXTURE_2D, level, 0, y, image.width, n, GL_RGBA, type, widened.data());
    }
    return true;
}

// Uploads a texture with its mip chain; 0 when `budget`'s deadline passes first (the frame
// loop's check then answers render_deadline before anything is drawn).
GLuint upload_texture(Resources &res, const Image &image, detail::TextureUse use,
                      const Budget &budget) {
    const bool srgb = use == detail::TextureUse::color;
    const auto levels = detail::build_mip_chain(image, srgb, budget.deadline);
    if (!budget.check_deadline("building mips")) {
        return 0;
    }
    const GLuint t = res.texture();
    glBindTexture(GL_TEXTURE_2D, t);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    // Normal maps for the normal view at 16 bits a channel (prepare.hpp's TextureUse).
    const GLenum format = srgb                                ? GL_SRGB8_ALPHA8
                          : use == detail::TextureUse::normal ? GL_RGBA16
                                                              : GL_RGBA8;
    if (!upload_level(0, format, image, budget)) {
        return 0;
    }
    for (std::size_t i = 0; i < levels.size(); ++i) {
        if (!upload_level(GLint(i + 1), format, levels[i], budget)) {
            return 0;
        }
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, GLint(levels.size()));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    return t;
}

// The bound 2D texture's sampler state for one draw: the wrap modes from the reference that
// reads it (glTF's sampler numbers are GL's own), its filters when `sampler_filters`, and the
// request's anisotropy. Under shading pbr a min filter of NEAREST or LINEAR reads level 0 alone
// and without anisotropy, as three.js and the Khronos viewer sample it (llvmpipe's anisotropic
// filter blurs even a level-0 read, and the mip chain would pull a clamped edge inward);
// otherwise trilinear. One texture read through references with other samplers, or by requests
// with other anisotropy, gets each one's state as it is bound for a draw.
void set_wrap(GLuint texture, const TextureRef &ref, float anisotropy, bool sampler_filters) {
    if (texture == 0) {
        return;
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GLint(ref.wrap_s));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GLint(ref.wrap_t));
    const GLint min_filter =
        sampler_filters && ref.min_filter != 0 ? GLint(ref.min_filter) : GL_LINEAR_MIPMAP_LINEAR;
    const GLint mag_filter =
        sampler_filters && ref.mag_filter != 0 ? GLint(ref.mag_filter) : GL_LINEAR;
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, min_filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, mag_filter);
    if (anisotropy > 0) {
        const bool level_zero = min_filter == GL_NEAREST || min_filter == GL_LINEAR;
        glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY, level_zero ? 1.0f : anisotropy);
    }
}

void set_color(GLint location, const std::uint8_t *c) {
    glUniform3f(location, c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f);
}

// A float texture of RGB or RG texels, linear, clamped or wrapping across.
void float_texture(GLint level, GLenum internal, GLenum format, int w, int h, const float *data) {
    glTexImage2D(GL_TEXTURE_2D, level, GLint(internal), w, h, 0, format, GL_FLOAT, data);
}

// The prefiltered environment's texture on this context, made once per environment (a few
// kept): the specular chain as one equirectangular texture whose mip i is level i.
GLuint environment_texture(RenderContext::Impl &ctx, std::uint64_t key,
                           const detail::PrefilteredEnvironment &env) {
    if (auto it = ctx.environments.find(key); it != ctx.environments.end()) {
        return it->second;
    }
    constexpr std::size_t kKept = 5; // the neutral studio and the CPU cache's user images
    if (ctx.environments.size() >= kKept) {
        for (auto it = ctx.environments.begin(); it != ctx.environments.end(); ++it) {
            if (it->first != 0) {
                glDeleteTextures(1, &it->second);
                ctx.environments.erase(it);
                break;
            }
        }
    }
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    for (std::size_t i = 0; i < env.specular.size(); ++i) {
        const EnvironmentImage &l = env.specular[i];
        float_texture(GLint(i), GL_RGB16F, GL_RGB, l.width, l.height, l.rgb.data());
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, GLint(env.specular.size()) - 1);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    ctx.environments.emplace(key, t);
    return t;
}

GLuint dfg_texture(RenderContext::Impl &ctx) {
    if (ctx.dfg_texture == 0) {
        glGenTextures(1, &ctx.dfg_texture);
        glBindTexture(GL_TEXTURE_2D, ctx.dfg_texture);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        float_texture(0, GL_RG32F, GL_RG, detail::kDfgSize, detail::kDfgSize,
                      detail::dfg_table().data());
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    return ctx.dfg_texture;
}

// The DFG table's row at one roughness, as the pbr program's u_dfg_row holds it (base_dfg in
// pbr_shaders.hpp): the texture's bilinear read at that roughness between its two nearest rows
// (texel centres, clamped to the edge), at each N.V texel (A, B, then the step to the next
// texel's).
std::array<float, 4 * detail::kDfgSize> dfg_row(float roughness) {
    const int n = detail::kDfgSize;
    const std::vector<float> &table = detail::dfg_table();
    const float y =
        std::clamp(std::clamp(roughness, 0.0f, 1.0f) * float(n) - 0.5f, 0.0f, float(n - 1));
    const int y0 = int(y), y1 = std::min(y0 + 1, n - 1);
    const float fy = y - float(y0);
    const auto at = [&](int x, int c) {
        const float a = table[std::size_t((y0 * n + x) * 2 + c)];
        const float b = table[std::size_t((y1 * n + x) * 2 + c)];
        return a + fy * (b - a);
    };
    std::array<float, 4 * detail::kDfgSize> row{};
    for (int x = 0; x < n; ++x) {
        for (int c = 0; c < 2; ++c) {
            row[std::size_t(x * 4 + c)] = at(x, c);
            row[std::size_t(x * 4 + 2 + c)] = x + 1 < n ? at(x + 1, c) - at(x, c) : 0.0f;
        }
    }
    return row;
}

// The level of the specular chain a draw of this roughness reads, as the pbr program computes it
// (roughness * (levels - 1)).
float chain_level(float roughness, std::size_t levels) {
    return std::clamp(roughness, 0.0f, 1.0f) * (float(levels) - 1);
}

// The side of a specular slice's octahedral square: twice the height of the finer level it reads,
// so its texels are nowhere wider than that level's at its equator (pi / height radians).
int slice_side(const detail::PrefilteredEnvironment &env, float level) {
    const std::size_t i = std::min(std::size_t(level), env.specular.size() - 1);
    return 2 * env.specular[i].height;
}

constexpr int kSliceUnit = 16; // the texture unit a draw reads its specular slice from

// Whether a draw of this material may read a specular slice: its roughness is one value over
// the draw (no metallic-roughness texture) and the geometry's widening leaves it so
// (gl::kGeometryWidening).
bool slice_roughness(const Material &m, bool gloss_map) {
    return !(gloss_map && m.gloss_from_roughness) && m.roughness >= gl::kGeometryWidening.none;
}

// The specular slice (pbr_shaders.hpp's kSpecularSlice) of the environment `key`, whose chain is
// the texture `chain`, at chain level `level`: found on the context, else drawn once into an
// RGBA16F texture of (side + 2)^2 texels. At most kKept are kept; the ones in `keep` (this
// render's) are never the ones dropped. 0 where the GL cannot draw it (the draw then reads the
// chain).
GLuint specular_slice(RenderContext::Impl &ctx, std::uint64_t key, GLuint chain,
                      const detail::PrefilteredEnvironment &env, float level,
                      const std::vector<std::pair<std::uint64_t, float>> &keep) {
    const auto id = std::make_pair(key, level);
    if (auto it = ctx.specular_slices.find(id); it != ctx.specular_slices.end()) {
        return it->second;
    }
    constexpr std::size_t kKept = 16;
    for (auto it = ctx.specular_slices.begin();
         ctx.specular_slices.size() >= kKept && it != ctx.specular_slices.end();) {
        if (std::find(keep.begin(), keep.end(), it->first) == keep.end()) {
            glDeleteTextures(1, &it->second);
            it = ctx.specular_slices.erase(it);
        } else {
            ++it;
        }
    }
    const std::string program_key = "specular slice";
    auto found = ctx.programs.find(program_key);
    if (found == ctx.programs.end()) {
        const std::string header = "#version 330 core\n";
        auto p = gl::make_program(header + gl::kSpecularSliceVertex,
                                  header + gl::kEnvironmentLight + gl::kSpecularSliceFragment);
        if (!p) {
            return 0;
        }
        found = ctx.programs.emplace(program_key, *p).first;
    }
    const int side = slice_side(env, level), size = side + 2;
    GLuint t = 0, fbo = 0;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA16F, size, size, 0, GL_RGBA, GL_FLOAT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t, 0);
    const bool complete = glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
    if (complete) {
        glViewport(0, 0, size, size);
        glDisable(GL_DEPTH_TEST);
        glDisable(GL_BLEND);
        glDisable(GL_CULL_FACE);
        glDisable(GL_FRAMEBUFFER_SRGB);
        const GLuint prog = found->second;
        glUseProgram(prog);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, chain);
        glUniform1i(glGetUniformLocation(prog, "u_environment"), 0);
        glUniform1f(glGetUniformLocation(prog, "u_lod"), level);
        glUniform1f(glGetUniformLocation(prog, "u_inner"), float(side));
        if (ctx.empty_vao == 0) {
            glGenVertexArrays(1, &ctx.empty_vao);
        }
        glBindVertexArray(ctx.empty_vao);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glBindVertexArray(0);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    if (!complete || !gl::check("drawing a specular slice")) {
        glDeleteTextures(1, &t);
        return 0;
    }
    ctx.specular_slices.emplace(id, t);
    return t;
}

// The material-extension textures shading pbr reads (KHR_materials_specular, clearcoat,
// transmission): each one's sampler and transform names in the pbr fragment program (u_<name>_map,
// u_<name>_set, u_<name>_transform), its variant's #define, how it is uploaded, and its
// reference in the material. Bound to texture units 10 onward, in this order.
struct ExtensionMap {
    const char *name;
    const char *define;
    detail::TextureUse use;
    TextureRef Material::*ref;
};
constexpr ExtensionMap kExtensionMaps[] = {
    {"specular", "HAS_SPECULAR_MAP", detail::TextureUse::data, &Material::specular_texture},
    {"specular_color", "HAS_SPECULAR_COLOR_MAP", detail::TextureUse::color,
     &Material::specular_color_texture},
    {"clearcoat", "HAS_CLEARCOAT_MAP", detail::TextureUse::data, &Material::clearcoat_texture},
    {"clearcoat_roughness", "HAS_CLEARCOAT_ROUGHNESS_MAP", detail::TextureUse::data,
     &Material::clearcoat_roughness_texture},
    {"clearcoat_normal", "HAS_CLEARCOAT_NORMAL_MAP", detail::TextureUse::data,
     &Material::clearcoat_normal_texture},
    {"transmission", "HAS_TRANSMISSION_MAP", detail::TextureUse::data,
     &Material::transmission_texture},
};
constexpr std::size_t kExtensionMapCount = std::size(kExtensionMaps);
constexpr int kFirstExtensionUnit = 10;

struct Draw {
    GLuint vao = 0, lint_texture = 0, morph_texture = 0, joint_buffer = 0, joint_texture = 0;
    GLsizei count = 0, vertex_count = 0;
    const Material *material = nullptr;
    GLuint normal_map = 0, base_map = 0, gloss_map = 0, occlusion_map = 0, emissive_map = 0;
    std::array<GLuint, kExtensionMapCount> extension_maps{}; ///< kExtensionMaps' order, 0: none
    bool colored = false; ///< some vertex's COLOR_0 is not white (pbr multiplies by it)
};

// Whether a prepared primitive's COLOR_0 (prepare.hpp's vertex layout, white where the primitive
// has none) differs from white anywhere: shading pbr reads it only then.
bool has_color(const detail::PreparedPrimitive &p) {
    constexpr std::size_t kColor = 20; // the colour's offset in prepare.hpp's interleaved vertex
    for (std::size_t v = 0; v < p.vertex_count(); ++v) {
        const float *c = &p.vertices[v * std::size_t(detail::kVertexFloats) + kColor];
        if (c[0] != 1 || c[1] != 1 || c[2] != 1 || c[3] != 1) {
            return true;
        }
    }
    return false;
}

// One render on the context's thread, step by step: targets, uploads, each frame's draws, then
// resolve and read back. The GL calls happen in the same order as one straight-line function's.
struct SceneDraw {
    RenderContext::Impl &ctx;
    const Scene &scene;
    const RenderOptions &options;
    const detail::PreparedScene &prepared;
    RenderStats &st;
    Resources res;
    int cell_w = 0, cell_h = 0, w = 0, h = 0, samples = 1;
    bool shaded = true;
    bool pbr = false; ///< shading pbr (shaded view only: debug views stay raw)
    std::shared_ptr<const detail::PrefilteredEnvironment> environment; ///< pbr, unless none
    GLuint environment_map = 0;
    /// The specular slices this render's draws read, by chain level: texture and side.
    std::map<float, std::pair<GLuint, int>> slices;
    GLenum color_format = GL_RGBA8;
    GLuint resolve_fbo = 0, draw_fbo = 0;
    GLint max_texels = 0;
    /// Texture anisotropy for every material texture this request binds; 0 where the GL has none.
    float anisotropy = 0;
    std::map<std::pair<int, detail::TextureUse>, GLuint> uploaded; ///< each texture once a use

    // The lint view's class per triangle: the prepared ones, with the triangles beside a
    // seam_visible seam (lint's default threshold) marked 5. Computed only for this view.
    std::vector<std::uint8_t> lint_classes(const detail::PreparedPrimitive &p) const {
        std::vector<std::uint8_t> classes = detail::lint_classes(p);
        const Material &m = *p.material;
        const int texture = m.normal_texture.texture;
        if (p.has_uvs && p.source < scene.primitives.size() && texture >= 0 &&
            std::size_t(texture) < scene.textures.size()) {
            for (std::size_t t : visible_seam_triangles(scene.primitives[p.source], m,
                                                        scene.textures[std::size_t(texture)].image,
                                                        LintThresholds{}.seam_degrees)) {
                if (t < classes.size()) {
                    classes[t] = 5;
                }
            }
        }
        return classes;
    }

    SceneDraw(RenderContext::Impl &c, const Scene &s, const RenderOptions &o,
              const detail::PreparedScene &p, RenderStats &stats)
        : ctx(c), scene(s), options(o), prepared(p), st(stats) {
        cell_w = options.width;
        cell_h = options.height;
        w = cell_w * prepared.columns;
        h = cell_h * prepared.rows;
        shaded = options.view == View::shaded;
        samples = std::min(options.msaa, std::max(1, ctx.info.max_samples));
        // The raw debug views at bit_depth 16 draw into and read back 16 bits a channel, so a
        // normal is written to 1/65535 instead of 1/255; the shaded view stays sRGB 8-bit.
        color_format = shaded ? GL_SRGB8_ALPHA8 : options.bit_depth == 16 ? GL_RGBA16 : GL_RGBA8;
        pbr = shaded && options.shading == Shading::pbr;
        // 16x under pbr (oblique faces keep their texture), plain trilinear under dot3 so its
        // pixels stay what they were; the request's anisotropy overrides either.
        const int asked = options.anisotropy > 0            ? options.anisotropy
                          : options.shading == Shading::pbr ? 16
                                                            : 1;
        if (ctx.info.max_anisotropy > 1) {
            anisotropy = std::min(float(asked), ctx.info.max_anisotropy);
        }
    }

    // Shading pbr's environment: prefiltered on the CPU once (cached_environment), uploaded
    // once per context. A render that finds it still being made (dot3d warms the neutral one at
    // start-up) waits for it, up to the request's deadline.
    Status make_environment() {
        if (!pbr || options.environment == EnvironmentChoice::none) {
            return Ok{};
        }
        environment =
            detail::cached_environment(options.environment_image, options.budget.deadline);
        if (!environment) {
            return Error{ErrorCode::render_deadline,
                         "the deadline passed prefiltering the environment"};
        }
        const std::uint64_t key = detail::environment_key(options.environment_image.get());
        environment_map = environment_texture(ctx, key, *environment);
        dfg_texture(ctx);
        make_slices(key);
        return Ok{};
    }

    // The specular slices of the materials whose roughness is one value over a draw (no
    // metallic-roughness texture), at most kPerRender levels (the others read the chain).
    void make_slices(std::uint64_t key) {
        GLint units = 0;
        glGetIntegerv(GL_MAX_TEXTURE_IMAGE_UNITS, &units);
        if (units <= kSliceUnit) {
            return;
        }
        std::vector<float> levels;
        for (const detail::Frame &f : prepared.frames) {
            if (f.geometry == nullptr) {
                continue;
            }
            for (const detail::PreparedPrimitive &p : f.geometry->primitives) {
                const Material &m = *p.material;
                if (!m.unlit && slice_roughness(m, m.gloss_texture.texture >= 0)) {
                    levels.push_back(chain_level(m.roughness, environment->specular.size()));
                }
            }
        }
        std::sort(levels.begin(), levels.end());
        levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
        constexpr std::size_t kPerRender = 8;
        levels.resize(std::min(levels.size(), kPerRender));
        std::vector<std::pair<std::uint64_t, float>> keep;
        keep.reserve(levels.size());
        for (float l : levels) {
            keep.emplace_back(key, l);
        }
        for (float l : levels) {
            if (GLuint t = specular_slice(ctx, key, environment_map, *environment, l, keep)) {
                slices.emplace(l, std::make_pair(t, slice_side(*environment, l)));
            }
        }
    }

    // Whether the draw's base roughness changes from pixel to pixel (a metallic-roughness
    // texture, or the geometry's widening below gl::kGeometryWidening.none): where it does not,
    // the pbr program takes the specular slice and the DFG row (pbr_shaders.hpp) made for the
    // one value.
    static bool roughness_varies(const Draw &d) {
        return !slice_roughness(*d.material, d.gloss_map);
    }

    // This draw's specular slice: texture and side, or {0, 0} where it reads the chain.
    std::pair<GLuint, int> slice_for(const Draw &d) const {
        const Material &m = *d.material;
        if (!environment || roughness_varies(d)) {
            return {0, 0};
        }
        const auto it = slices.find(chain_level(m.roughness, environment->specular.size()));
        return it == slices.end() ? std::pair<GLuint, int>{0, 0} : it->second;
    }

    // Targets: multisampled colour + depth, resolved into a single-sample colour buffer.
    Status make_targets() {
        resolve_fbo = res.framebuffer();
        const GLuint resolve_color = res.renderbuffer();
        glBindRenderbuffer(GL_RENDERBUFFER, resolve_color);
        glRenderbufferStorage(GL_RENDERBUFFER, color_format, w, h);
        glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                  resolve_color);
        draw_fbo = resolve_fbo;
        const GLuint depth = res.renderbuffer();
        if (samples > 1) {
            draw_fbo = res.framebuffer();
            const GLuint color = res.renderbuffer();
            glBindRenderbuffer(GL_RENDERBUFFER, color);
            glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, color_format, w, h);
            glBindRenderbuffer(GL_RENDERBUFFER, depth);
            glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
            glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color);
        } else {
            glBindRenderbuffer(GL_RENDERBUFFER, depth);
            glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
        }
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
            return Error{ErrorCode::gl_failed, "the render framebuffer is incomplete"};
        }
        glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &max_texels);
        return Ok{};
    }

    // A texture the materials use, uploaded once for each way it is read; 0 for none.
    GLuint texture_of(int index, detail::TextureUse use) {
        if (index < 0 || std::size_t(index) >= scene.textures.size() ||
            scene.textures[std::size_t(index)].image.width == 0) {
            return 0;
        }
        auto key = std::make_pair(index, use);
        if (auto it = uploaded.find(key); it != uploaded.end()) {
            return it->second;
        }
        const GLuint t =
            upload_texture(res, scene.textures[std::size_t(index)].image, use, options.budget);
        uploaded.emplace(key, t);
        return t;
    }

    static GLuint texture_buffer(Resources &r, const void *data, std::size_t bytes, GLenum format,
                                 GLuint *buffer) {
        const GLuint tbo = r.buffer();
        glBindBuffer(GL_TEXTURE_BUFFER, tbo);
        // At least 16 bytes (one texel of any format); the data fills only what it has.
        glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(std::max<std::size_t>(bytes, 16)), nullptr,
                     GL_STATIC_DRAW);
        if (data != nullptr && bytes > 0) {
            glBufferSubData(GL_TEXTURE_BUFFER, 0, GLsizeiptr(bytes), data);
        }
        const GLuint t = r.texture();
        glBindTexture(GL_TEXTURE_BUFFER, t);
        glTexBuffer(GL_TEXTURE_BUFFER, format, tbo);
        if (buffer)
            *buffer = tbo;
        return t;
    }

    // Uploads a geometry's primitives (once, or once a frame where the bases were recomputed).
    Result<std::vector<Draw>> upload(Resources &r, const PreparedGeometry &g) {
        std::vector<Draw> draws;
        for (const auto &p : g.primitives) {
            auto d = upload_primitive(r, g, p);
            if (!d) {
                return d.error();
            }
            draws.push_back(*d);
        }
        if (auto s = gl::check("uploading the scene"); !s) {
            return s.error();
        }
        return draws;
    }

    Result<Draw> upload_primitive(Resources &r, const PreparedGeometry &g,
                                  const detail::PreparedPrimitive &p) {
        Draw d{};
        d.vao = r.vertex_array();
        glBindVertexArray(d.vao);
        const GLuint vbo = r.buffer(), ebo = r.buffer();
        glBindBuffer(GL_ARRAY_BUFFER, vbo);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(p.vertices.size() * sizeof(float)),
                     p.vertices.data(), GL_STATIC_DRAW);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(p.indices.size() * 4), p.indices.data(),
                     GL_STATIC_DRAW);
        const GLsizei stride = detail::kVertexFloats * sizeof(float);
        // Locations 0-5, then 8-10 (pbr's UV sets and COLOR_0); 6 and 7 are the skin's.
        const GLuint locations[9] = {0, 1, 2, 3, 4, 5, 8, 9, 10};
        const int sizes[9] = {3, 3, 4, 2, 2, 2, 2, 2, 4};
        std::size_t offset = 0;
        for (std::size_t i = 0; i < 9; ++i) {
            glEnableVertexAttribArray(locations[i]);
            glVertexAttribPointer(locations[i], sizes[i], GL_FLOAT, GL_FALSE, stride,
                                  // NOLINTNEXTLINE(performance-no-int-to-ptr): GL takes offsets so
                                  reinterpret_cast<const void *>(offset * sizeof(float)));
            offset += std::size_t(sizes[i]);
        }
        d.count = GLsizei(p.indices.size());
        d.vertex_count = GLsizei(p.vertex_count());
        d.material = p.material;
        d.colored = pbr && has_color(p);
        if (g.deformable) {
            if (!p.skin.empty()) {
                const GLuint sbo = r.buffer();
                glBindBuffer(GL_ARRAY_BUFFER, sbo);
                glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(p.skin.size() * sizeof(float)),
                             p.skin.data(), GL_STATIC_DRAW);
                for (GLuint a = 6; a < 8; ++a) {
                    glEnableVertexAttribArray(a);
                    glVertexAttribPointer(
                        a, 4, GL_FLOAT, GL_FALSE, 8 * sizeof(float),
                        // NOLINTNEXTLINE(performance-no-int-to-ptr): GL takes offsets so
                        reinterpret_cast<const void *>(std::size_t(a - 6) * 4 * sizeof(float)));
                }
            } else {
                glVertexAttrib4f(6, 0, 0, 0, 0);
                glVertexAttrib4f(7, 1, 0, 0, 0);
            }
            if (p.morph.size() / 4 > std::size_t(max_texels)) {
                return Error{ErrorCode::too_large,
                             "the morph targets need " + std::to_string(p.morph.size() / 4) +
                                 " texels; this GL allows " + std::to_string(max_texels)};
            }
            d.morph_texture = texture_buffer(r, p.morph.data(), p.morph.size() * sizeof(float),
                                             GL_RGBA32F, nullptr);
            d.joint_texture = texture_buffer(r, nullptr, 64, GL_RGBA32F, &d.joint_buffer);
        }
        if (options.view == View::lint) {
            const std::vector<std::uint8_t> classes = lint_classes(p);
            d.lint_texture = texture_buffer(r, classes.data(), classes.size(), GL_R8UI, nullptr);
        }
        const Material &m = *p.material;
        d.normal_map =
            p.has_uvs ? texture_of(m.normal_texture.texture, detail::normal_map_use(options.view))
                      : 0;
        d.base_map = texture_of(m.base_color_texture.texture, detail::TextureUse::color);
        d.gloss_map = texture_of(m.gloss_texture.texture, detail::TextureUse::data);
        if (pbr) {
            d.occlusion_map = texture_of(m.occlusion_texture.texture, detail::TextureUse::data);
            d.emissive_map = texture_of(m.emissive_texture.texture, detail::TextureUse::color);
            for (std::size_t i = 0; i < kExtensionMapCount; ++i) {
                d.extension_maps[i] =
                    texture_of((m.*kExtensionMaps[i].ref).texture, kExtensionMaps[i].use);
            }
        }
        if (auto s = options.budget.check_deadline("uploading textures"); !s) {
            return s.error(); // an upload stopped part-way (its texture is 0)
        }
        return d;
    }

    void clear() {
        glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo);
        glViewport(0, 0, w, h);
        if (shaded) {
            glEnable(GL_FRAMEBUFFER_SRGB);
            const auto bg = premultiplied_clear(options.background);
            glClearColor(bg[0], bg[1], bg[2], bg[3]);
        } else {
            glDisable(GL_FRAMEBUFFER_SRGB);
            glClearColor(0, 0, 0, 0);
        }
        glClearDepth(1.0);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
        if (samples > 1) {
            glEnable(GL_MULTISAMPLE);
        }
    }

    // One frame into its cell of the sheet (row by row from the top left: the image is read back
    // top row first). GL defers deleting this frame's own buffers until its draws are done.
    Status draw_frame(std::size_t fi, std::vector<Draw> &shared_draws) {
        if (auto s = options.budget.check_deadline("frame " + std::to_string(fi)); !s) {
            return s;
        }
        const detail::Frame &frame = prepared.frames[fi];
        const int column = int(fi) % prepared.columns, row = int(fi) / prepared.columns;
        glViewport(column * cell_w, (prepared.rows - 1 - row) * cell_h, cell_w, cell_h);
        Resources frame_res;
        std::vector<Draw> own_draws;
        if (frame.owned) {
            const auto u0 = Clock::now();
            auto d = upload(frame_res, *frame.geometry);
            if (!d)
                return d.error();
            own_draws = std::move(d.value());
            st.upload_ms += ms_since(u0);
        }
        std::vector<Draw> &draws = frame.owned ? own_draws : shared_draws;
        const bool deform = frame.geometry->deformable && !frame.primitives.empty();
        for (std::size_t di = 0; di < draws.size() && deform; ++di) {
            const auto &fp = frame.primitives[di];
            glBindBuffer(GL_TEXTURE_BUFFER, draws[di].joint_buffer);
            glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(fp.matrices.size() * sizeof(float)),
                         fp.matrices.data(), GL_STREAM_DRAW);
        }
        // Opaque and masked first, then blended with depth writes off.
        for (int pass = 0; pass < 2; ++pass) {
            for (std::size_t di = 0; di < draws.size(); ++di) {
                const Draw &d = draws[di];
                const bool blend = d.material->alpha_mode == AlphaMode::blend && shaded;
                if (blend != (pass == 1)) {
                    continue;
                }
                if (auto s = draw_primitive(d, deform ? &frame.primitives[di] : nullptr, blend);
                    !s) {
                    return s;
                }
            }
        }
        return Ok{};
    }

    // The shader variant a draw needs.
    std::string defines_for(const Draw &d, bool deform) const {
        const Material &m = *d.material;
        const int light_count = std::max<int>(1, int(prepared.lights.size()));
        std::string defines = "#define LIGHTS " + std::to_string(light_count) + "\n#define VIEW " +
                              std::to_string(view_id(options.view)) + "\n";
        if (d.normal_map)
            defines += "#define HAS_NORMAL_MAP 1\n";
        if (d.base_map)
            defines += "#define HAS_BASE_MAP 1\n";
        if (d.gloss_map)
            defines += "#define HAS_GLOSS_MAP 1\n";
        if (m.gloss_from_roughness)
            defines += "#define GLOSS_FROM_ROUGHNESS 1\n";
        if (m.alpha_mode == AlphaMode::mask)
            defines += "#define ALPHA_MASK 1\n";
        if (deform)
            defines += "#define DEFORM 1\n";
        if (anisotropy > 1)
            defines += "#define FOOTPRINT_GUARD 1\n";
        if (pbr) {
            defines += "#define PBR 1\n";
            defines += "#define WIDENING_FULL " + std::to_string(gl::kGeometryWidening.full) +
                       "\n#define WIDENING_NONE " + std::to_string(gl::kGeometryWidening.none) +
                       "\n";
            const bool roughness_map = d.gloss_map && m.gloss_from_roughness;
            if (roughness_map)
                defines += "#define HAS_METALLIC_ROUGHNESS_MAP 1\n";
            if (d.colored)
                defines += "#define HAS_COLOR 1\n";
            if (std::any_of(prepared.lights.begin(), prepared.lights.end(),
                            [](const Light &l) { return l.type == Light::Type::point; }))
                defines += "#define POINT_LIGHTS 1\n";
            // pbr_shaders.hpp: the base lobe's reflection from a specular slice where the
            // roughness is one value, the diffuse environment light per vertex where no normal
            // map varies the normal per pixel.
            if (slice_for(d).first != 0)
                defines += "#define SPECULAR_SLICE 1\n";
            if (environment && !d.normal_map)
                defines += "#define VERTEX_IRRADIANCE 1\n";
            if (!roughness_map && (m.metallic <= 0 || m.metallic >= 1))
                defines += m.metallic >= 1 ? "#define METALLIC 1\n" : "#define METALLIC 0\n";
            if (environment && !roughness_varies(d))
                defines += "#define DFG_ROW " + std::to_string(detail::kDfgSize) + "\n";
            if (d.occlusion_map)
                defines += "#define HAS_OCCLUSION_MAP 1\n";
            if (d.emissive_map)
                defines += "#define HAS_EMISSIVE_MAP 1\n";
            if (environment)
                defines += "#define ENVIRONMENT 1\n";
            if (m.unlit)
                defines += "#define UNLIT 1\n";
            for (std::size_t i = 0; i < kExtensionMapCount; ++i) {
                if (d.extension_maps[i])
                    defines += std::string("#define ") + kExtensionMaps[i].define + " 1\n";
            }
            if (m.has_clearcoat)
                defines += "#define CLEARCOAT 1\n";
            if (m.transmission > 0)
                defines += "#define TRANSMISSION 1\n";
        }
        // dot3 shading is tone mapped only when asked, so its output stays as it was.
        if (shaded && (pbr || options.tone_mapping || options.exposure_given)) {
            const ToneMapping t =
                options.tone_mapping.value_or(pbr ? ToneMapping::neutral : ToneMapping::none);
            defines += "#define TONE_MAPPING " +
                       std::to_string(t == ToneMapping::neutral ? 1
                                      : t == ToneMapping::aces  ? 2
                                                                : 0) +
                       "\n";
        }
        return defines;
    }

    // The lights as the shader's arrays (at least one: "lights": [] means ambient only, and one
    // black light keeps the arrays non-empty while adding nothing).
    void set_lights(GLuint prog) const {
        const auto &lights = prepared.lights;
        const int light_count = std::max<int>(1, int(lights.size()));
        const auto loc = [&](const char *name) { return glGetUniformLocation(prog, name); };
        std::vector<float> light(std::size_t(light_count) * 4, 0),
            color(std::size_t(light_count) * 4, 0), position(std::size_t(light_count) * 3, 0),
            attenuation(std::size_t(light_count) * 3, 0);
        for (std::size_t i = 0; i < lights.size(); ++i) {
            const Light &l = lights[i];
            const bool point = l.type == Light::Type::point;
            for (int k = 0; k < 3; ++k) {
                light[i * 4 + std::size_t(k)] =
                    point ? l.position[std::size_t(k)] : l.direction[std::size_t(k)];
                color[i * 4 + std::size_t(k)] = l.color[std::size_t(k)] * l.intensity;
                position[i * 3 + std::size_t(k)] = l.position[std::size_t(k)];
                attenuation[i * 3 + std::size_t(k)] = l.attenuation[std::size_t(k)];
            }
            light[i * 4 + 3] = point ? 1.0f : 0.0f;
            color[i * 4 + 3] = point ? 1.0f : 0.0f;
        }
        if (lights.empty()) {
            light[2] = -1;
        }
        glUniform4fv(loc("u_light"), light_count, light.data());
        glUniform4fv(loc("u_light_color"), light_count, color.data());
        glUniform3fv(loc("u_light_position"), light_count, position.data());
        glUniform3fv(loc("u_attenuation"), light_count, attenuation.data());
    }

    // A texture reference's UV set and KHR_texture_transform, uv' = T R S uv, as the pbr
    // fragment program reads them (u_<name>_set, u_<name>_transform: a column-major mat3).
    static void set_texture_transform(GLuint prog, const std::string &name, const TextureRef &ref) {
        const float c = std::cos(ref.rotation), s = std::sin(ref.rotation);
        const float sx = ref.scale[0], sy = ref.scale[1];
        const float matrix[9] = {c * sx,        -s * sx,       0, s * sy, c * sy, 0,
                                 ref.offset[0], ref.offset[1], 1};
        glUniform1i(glGetUniformLocation(prog, ("u_" + name + "_set").c_str()),
                    ref.texcoord == 1 ? 1 : 0);
        glUniformMatrix3fv(glGetUniformLocation(prog, ("u_" + name + "_transform").c_str()), 1,
                           GL_FALSE, matrix);
    }

    // Shading pbr's material, environment and their textures (units 6 to 9, and from 10 the
    // material extensions' maps).
    void set_pbr_uniforms(GLuint prog, const Draw &d) const {
        const Material &m = *d.material;
        const auto loc = [&](const char *name) { return glGetUniformLocation(prog, name); };
        set_texture_transform(prog, "base", m.base_color_texture);
        set_texture_transform(prog, "metallic_roughness", m.gloss_texture);
        set_texture_transform(prog, "occlusion", m.occlusion_texture);
        set_texture_transform(prog, "emissive", m.emissive_texture);
        glUniform1f(loc("u_metallic"), m.metallic);
        glUniform1f(loc("u_roughness"), m.roughness);
        // KHR_materials_ior and KHR_materials_specular: the dielectric's F0 before its colour
        // texture and the clamp to 1 (both in the shader), and its weight.
        const float ior_ratio = (m.ior - 1) / (m.ior + 1);
        std::array<float, 3> f0{};
        for (std::size_t c = 0; c < 3; ++c) {
            f0[c] = ior_ratio * ior_ratio * m.specular_color_factor[c];
        }
        glUniform3fv(loc("u_dielectric_f0"), 1, f0.data());
        glUniform1f(loc("u_specular_weight"), m.specular_factor);
        glUniform1f(loc("u_clearcoat"), m.clearcoat);
        glUniform1f(loc("u_clearcoat_roughness"), m.clearcoat_roughness);
        glUniform1f(loc("u_clearcoat_normal_scale"), m.clearcoat_normal_scale);
        glUniform1f(loc("u_transmission"), m.transmission);
        for (std::size_t i = 0; i < kExtensionMapCount; ++i) {
            const ExtensionMap &e = kExtensionMaps[i];
            set_texture_transform(prog, e.name, m.*e.ref);
            const GLint unit = kFirstExtensionUnit + GLint(i);
            glActiveTexture(GLenum(GL_TEXTURE0 + unit));
            glBindTexture(GL_TEXTURE_2D, d.extension_maps[i]);
            set_wrap(d.extension_maps[i], m.*e.ref, anisotropy, pbr);
            glUniform1i(glGetUniformLocation(prog, ("u_" + std::string(e.name) + "_map").c_str()),
                        unit);
        }
        glUniform1f(loc("u_occlusion_strength"), m.occlusion_strength);
        glUniform3fv(loc("u_emissive"), 1, m.emissive.data());
        if (environment) {
            std::vector<float> sh;
            for (const Vec3f &c : environment->sh) {
                sh.insert(sh.end(), c.begin(), c.end());
            }
            glUniform3fv(loc("u_sh"), 9, sh.data());
            glUniform1f(loc("u_environment_intensity"), options.environment_intensity);
            const double r = double(options.environment_rotation) * 3.14159265358979 / 180;
            glUniform2f(loc("u_environment_turn"), float(std::cos(r)), float(std::sin(r)));
            glUniform1f(loc("u_environment_levels"), float(environment->specular.size()));
            if (!roughness_varies(d)) {
                const auto row = dfg_row(m.roughness);
                glUniform4fv(loc("u_dfg_row"), detail::kDfgSize, row.data());
            }
            if (const auto [slice, side] = slice_for(d); slice != 0) {
                glActiveTexture(GLenum(GL_TEXTURE0 + kSliceUnit));
                glBindTexture(GL_TEXTURE_2D, slice);
                glUniform1i(loc("u_specular_slice"), kSliceUnit);
                glUniform1f(loc("u_slice_scale"), 0.5f * float(side) / float(side + 2));
            }
        }
        const GLuint units[4] = {d.occlusion_map, d.emissive_map, environment_map,
                                 environment ? ctx.dfg_texture : 0};
        const char *names[4] = {"u_occlusion_map", "u_emissive_map", "u_environment", "u_dfg"};
        const TextureRef *refs[2] = {&m.occlusion_texture, &m.emissive_texture};
        for (int u = 0; u < 4; ++u) {
            glActiveTexture(GLenum(GL_TEXTURE0 + 6 + u));
            glBindTexture(GL_TEXTURE_2D, units[u]);
            if (u < 2) {
                set_wrap(units[u], *refs[u], anisotropy, pbr);
            }
            glUniform1i(loc(names[u]), 6 + u);
        }
    }

    // One primitive: its program, uniforms, textures and state, then the draw.
    Status draw_primitive(const Draw &d, const detail::FramePrimitive *fp, bool blend) {
        const Material &m = *d.material;
        auto program = program_for(ctx, defines_for(d, fp != nullptr));
        if (!program) {
            return program.error();
        }
        const GLuint prog = *program;
        glUseProgram(prog);
        const auto loc = [&](const char *name) { return glGetUniformLocation(prog, name); };
        glUniformMatrix4fv(loc("u_view_projection"), 1, GL_FALSE, prepared.view_projection.data());
        glUniform3fv(loc("u_eye"), 1, prepared.eye.data());
        set_lights(prog);
        glUniform3fv(loc("u_ambient"), 1, prepared.ambient.data());
        glUniform4fv(loc("u_base_color"), 1, m.base_color.data());
        glUniform3fv(loc("u_specular"), 1, m.specular.data());
        glUniform1f(loc("u_shininess"), std::max(m.shininess, 0.0f));
        glUniform1f(loc("u_normal_scale"), m.normal_scale);
        glUniform1f(loc("u_normal_y"),
                    options.normal_y_down.value_or(m.normal_y_down) ? -1.0f : 1.0f);
        glUniform1f(loc("u_alpha_cutoff"), m.alpha_cutoff);
        glUniform1i(loc("u_double_sided"), m.double_sided ? 1 : 0);
        const std::uint8_t *lint_colors[6] = {kLintClean,     kLintDegenerate, kLintMirrored,
                                              kLintStretched, kLintSkewed,     kLintSeam};
        for (int i = 0; i < 6; ++i) {
            set_color(loc(("u_lint_colors[" + std::to_string(i) + "]").c_str()), lint_colors[i]);
        }
        glUniform1f(loc("u_exposure"), std::exp2(options.exposure));
        if (pbr) {
            set_pbr_uniforms(prog, d);
        }
        set_color(loc("u_handedness_colors[0]"), kHandednessPositive);
        set_color(loc("u_handedness_colors[1]"), kHandednessNegative);
        const GLuint units[6] = {d.normal_map,   d.base_map,      d.gloss_map,
                                 d.lint_texture, d.joint_texture, d.morph_texture};
        const char *names[6] = {"u_normal_map", "u_base_map",       "u_gloss_map",
                                "u_lint",       "u_joint_matrices", "u_morph"};
        const TextureRef *refs[3] = {&m.normal_texture, &m.base_color_texture, &m.gloss_texture};
        for (int u = 0; u < 6; ++u) {
            glActiveTexture(GLenum(GL_TEXTURE0 + u));
            glBindTexture(u >= 3 ? GL_TEXTURE_BUFFER : GL_TEXTURE_2D, units[u]);
            if (u < 3) {
                set_wrap(units[u], *refs[u], anisotropy, pbr);
            }
            glUniform1i(loc(names[u]), u);
        }
        if (fp != nullptr) {
            glUniform1i(loc("u_skinned"), fp->skinned ? 1 : 0);
            glUniform1i(loc("u_vertex_count"), d.vertex_count);
            glUniform1i(loc("u_morph_count"), fp->morph_count);
            glUniform1iv(loc("u_morph_index"), detail::kMaxActiveTargets, fp->morph_index.data());
            glUniform1fv(loc("u_morph_weight"), detail::kMaxActiveTargets, fp->morph_weight.data());
        }
        if (m.double_sided) {
            glDisable(GL_CULL_FACE);
        } else {
            glEnable(GL_CULL_FACE);
            glCullFace(GL_BACK);
            glFrontFace(GL_CCW);
        }
        if (blend) {
            glEnable(GL_BLEND);
            glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE,
                                GL_ONE_MINUS_SRC_ALPHA);
            glDepthMask(GL_FALSE);
        } else {
            glDisable(GL_BLEND);
            glDepthMask(GL_TRUE);
        }
        glBindVertexArray(d.vao);
        glDrawElements(GL_TRIANGLES, d.count, GL_UNSIGNED_INT, nullptr);
        return Ok{};
    }

    // Resolves the samples and reads the image back.
    Result<Image> read_back() {
        glViewport(0, 0, w, h);
        glDepthMask(GL_TRUE);
        glDisable(GL_BLEND);
        glActiveTexture(GL_TEXTURE0);
        if (samples > 1) {
            glBindFramebuffer(GL_READ_FRAMEBUFFER, draw_fbo);
            glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo);
            glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        }
        glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_fbo);
        Image image = color_format == GL_RGBA16 ? gl::read_pixels16(w, h) : gl::read_pixels(w, h);
        glDisable(GL_FRAMEBUFFER_SRGB);
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glBindVertexArray(0);
        if (auto s = gl::check("drawing the scene"); !s) {
            return s.error();
        }
        return image;
    }
};

} // namespace

Result<Image> render(RenderContext &context, const Scene &scene, const RenderOptions &options,
                     RenderStats *stats, const PreparedGeometry *geometry) {
    RenderStats local;
    RenderStats &st = stats ? *stats : local;
    auto t0 = Clock::now();
    if (options.msaa != 1 && options.msaa != 2 && options.msaa != 4) {
        return Error{ErrorCode::invalid_argument, "msaa must be 1, 2 or 4"};
    }
    if (auto s = check_render_budget(scene, options, geometry); !s) {
        return s.error();
    }
    auto prepared = detail::prepare(scene, options, &st, geometry);
    if (!prepared) {
        return prepared.error();
    }
    st.prepare_ms = ms_since(t0);
    t0 = Clock::now();

    SceneDraw draw(*context.impl_, scene, options, *prepared, st);
    if (auto s = draw.make_targets(); !s) {
        return s.error();
    }
    if (auto s = draw.make_environment(); !s) {
        return s.error();
    }
    // The geometry every frame shares (all but recomputed frames), uploaded once.
    std::vector<Draw> shared_draws;
    const PreparedGeometry *shared_geometry = nullptr;
    for (const auto &f : prepared->frames) {
        if (!f.owned) {
            shared_geometry = f.geometry;
        }
    }
    if (shared_geometry) {
        auto d = draw.upload(draw.res, *shared_geometry);
        if (!d)
            return d.error();
        shared_draws = std::move(d.value());
    }
    st.upload_ms = ms_since(t0);
    t0 = Clock::now();
    draw.clear();
    for (std::size_t fi = 0; fi < prepared->frames.size(); ++fi) {
        if (auto s = draw.draw_frame(fi, shared_draws); !s) {
            return s.error();
        }
    }
    auto image = draw.read_back();
    st.draw_ms = ms_since(t0);
    return image;
}

} // namespace dot3
