#include "prepare/prepare.hpp"
#include "dot3/sheet.hpp"

#include "bases/basis_internal.hpp"
#include "dot3/animation.hpp"
#include "math.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

namespace dot3::detail {

namespace {

constexpr float kPi = 3.14159265358979f;

Mat4 look_at(Vec3f eye, Vec3f target, Vec3f up) {
    const Vec3f f = normalizef(sub(target, eye));
    Vec3f s = crossf(f, up);
    if (dotf(s, s) < 1e-12f) {
        s = crossf(f, std::fabs(f[1]) < 0.9f ? Vec3f{0, 1, 0} : Vec3f{0, 0, 1});
    }
    s = normalizef(s);
    const Vec3f u = crossf(s, f);
    return {s[0], u[0], -f[0], 0, s[1],          u[1],          -f[1],        0,
            s[2], u[2], -f[2], 0, -dotf(s, eye), -dotf(u, eye), dotf(f, eye), 1};
}

Mat4 perspective(float fovy, float aspect, float near, float far) {
    const float f = 1.0f / std::tan(fovy / 2);
    return {f / aspect,
            0,
            0,
            0,
            0,
            f,
            0,
            0,
            0,
            0,
            (far + near) / (near - far),
            -1,
            0,
            0,
            2 * far * near / (near - far),
            0};
}

Mat4 orthographic(float half_w, float half_h, float near, float far) {
    return {1 / half_w,
            0,
            0,
            0,
            0,
            1 / half_h,
            0,
            0,
            0,
            0,
            -2 / (far - near),
            0,
            0,
            0,
            -(far + near) / (far - near),
            1};
}

// Framing: a render's camera fits a sphere about the centre of its positions' bounding box that
// holds every position (tighter than the box's half diagonal, so a sphere fills the frame).

// An axis-aligned bounding box, grown point by point (empty: lo above hi).
struct Box {
    Vec3f lo{std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
             std::numeric_limits<float>::max()};
    Vec3f hi{-lo[0], -lo[1], -lo[2]};
    void add(const float *p) {
        for (std::size_t k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], p[k]);
            hi[k] = std::max(hi[k], p[k]);
        }
    }
    void add(const Box &b) {
        for (std::size_t k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], b.lo[k]);
            hi[k] = std::max(hi[k], b.hi[k]);
        }
    }
    Vec3f centre() const { return {(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2}; }
};

// The larger of r2 and the squared distance from centre to each point of `points` (a position
// at the start of every `stride` floats).
float max_distance2(Vec3f centre, const std::vector<float> &points, std::size_t stride, float r2) {
    for (std::size_t v = 0; v + 2 < points.size(); v += stride) {
        const Vec3f d{points[v] - centre[0], points[v + 1] - centre[1], points[v + 2] - centre[2]};
        r2 = std::max(r2, dotf(d, d));
    }
    return r2;
}

// The framed radius of a sphere: a margin of 8% so silhouettes do not touch the edges.
float framed_radius(float radius) {
    return std::max(radius, 1e-6f) * 1.08f;
}

} // namespace

FramingSupport::FramingSupport(const std::array<Vec3f, 6> &d) : directions(d) {
    extent.fill(std::numeric_limits<float>::lowest());
}

void FramingSupport::add(const std::vector<float> &points, std::size_t stride) {
    for (std::size_t v = 0; v + 2 < points.size(); v += stride) {
        const Vec3f p{points[v], points[v + 1], points[v + 2]};
        for (std::size_t k = 0; k < directions.size(); ++k) {
            extent[k] = std::max(extent[k], dotf(directions[k], p));
        }
        empty = false;
    }
}

std::uint8_t lint_class(const TriangleFacts &f) {
    if (f.geometry_degenerate || f.uv_degenerate) {
        return 1;
    }
    if (f.handedness < 0) {
        return 2;
    }
    if (f.stretch > 2.0f || f.stretch < 0.5f) {
        return 3;
    }
    if (std::fabs(f.skew_degrees - 90.0f) > 30.0f) {
        return 4;
    }
    return 0;
}

std::vector<std::uint8_t> lint_classes(const PreparedPrimitive &p) {
    std::vector<std::uint8_t> classes(p.indices.size() / 3, 0);
    if (!p.has_uvs) {
        return classes;
    }
    // The unit normals the bases took, their sum the side that orients each face (as
    // compute_basis sums them), so that the facts are the bits the bases' would be.
    const auto normal = [&](std::uint32_t v) {
        const Vec3 n = load3(&p.vertices[std::size_t(v) * kVertexFloats + 3]);
        return p.given_normals ? basis_detail::unit_normal(n) : n;
    };
    for (std::size_t t = 0; t < classes.size(); ++t) {
        const std::uint32_t a = p.indices[t * 3], b = p.indices[t * 3 + 1],
                            c = p.indices[t * 3 + 2];
        const float *va = &p.vertices[std::size_t(a) * kVertexFloats];
        const float *vb = &p.vertices[std::size_t(b) * kVertexFloats];
        const float *vc = &p.vertices[std::size_t(c) * kVertexFloats];
        const Vec3 sum = normal(a) + normal(b) + normal(c);
        const float reference[3] = {sum.x, sum.y, sum.z};
        classes[t] = lint_class(triangle_facts(va, vb, vc, va + 10, vb + 10, vc + 10, reference));
    }
    return classes;
}

} // namespace dot3::detail

namespace dot3 {

std::size_t PreparedGeometry::bytes() const {
    std::size_t n = sizeof(*this);
    for (const auto &p : primitives) {
        n += p.vertices.size() * 4 + p.indices.size() * 4 + p.skin.size() * 4 + p.morph.size() * 4;
    }
    return n;
}

std::size_t geometry_bytes(const PreparedGeometry &geometry) {
    return geometry.bytes();
}

namespace detail {
void add_deformation(const Primitive &p, const std::vector<std::uint32_t> &source_vertex,
                     const std::vector<float> &uvn, bool anisotropic,
                     PreparedPrimitive &pp); // below
} // namespace detail

Result<std::shared_ptr<const PreparedGeometry>>
prepare_geometry(const Scene &scene, BasisChoice basis_choice, bool anisotropic, RenderStats *stats,
                 const Budget &budget) {
    return detail::build_geometry(scene, scene.primitives, basis_choice, anisotropic, stats,
                                  scene.rig.has_value(), budget);
}

std::size_t detail::estimate_geometry_bytes(const std::vector<Primitive> &primitives,
                                            bool with_deformation) {
    std::size_t total = 0;
    for (const Primitive &p : primitives) {
        const std::size_t vertices = p.vertex_count(), corners = p.indices.size();
        const std::size_t prepared =
            basis_detail::estimated_basis_vertices(vertices, corners, !p.normals.empty());
        std::size_t per_vertex =
            kVertexFloats * 4 + 12 * 4; // interleaved, and the basis's working arrays
        if (with_deformation) {
            per_vertex += (p.joints.empty() ? 0 : 8 * 4) + p.targets.size() * 12 * 4;
        }
        // Indices, 4 bytes a corner. The lint view's classes (1 byte a triangle) are not the
        // geometry's: made while that view uploads and dropped, as PreparedGeometry::bytes says.
        total = saturating_mul_add(prepared, per_vertex, saturating_mul_add(corners, 4, total));
    }
    return total;
}

Status detail::check_triangle_work(std::size_t triangles, std::size_t frames, bool recomputing) {
    const std::size_t drawn = saturating_mul_add(triangles, frames);
    const std::size_t budget = recomputing ? kMaxRecomputedTriangles : kMaxDrawnTriangles;
    if (drawn <= budget) {
        return Ok{};
    }
    return Error{ErrorCode::too_large,
                 std::to_string(frames) + " frames of " + std::to_string(triangles) +
                     " triangles are " + std::to_string(drawn) + " triangles" +
                     (recomputing ? " to re-base" : " to draw") + "; at most " +
                     std::to_string(budget) +
                     (recomputing ? " (fewer frames, or animate=skin)" : " (fewer frames)")};
}

Status check_render_budget(const Scene &scene, const RenderOptions &o,
                           const PreparedGeometry *geometry) {
    std::size_t scene_bytes = 0;
    for (const Primitive &p : scene.primitives) {
        std::size_t floats = p.positions.size() + p.normals.size() + p.tangents.size() +
                             p.joints.size() + p.weights.size();
        for (const auto &uv : p.uvs) {
            floats += uv.size();
        }
        for (const auto &t : p.targets) {
            floats += t.positions.size() + t.normals.size() + t.tangents.size();
        }
        scene_bytes = saturating_mul_add(floats + p.indices.size(), 4, scene_bytes);
    }
    const bool deformable = scene.rig.has_value();
    std::size_t triangles = 0;
    for (const Primitive &p : scene.primitives) {
        triangles += p.indices.size() / 3;
    }
    if (o.width < 1 || o.height < 1 || o.width > kMaxSheetSide || o.height > kMaxSheetSide) {
        return Ok{}; // out of range: prepare() answers invalid_argument naming the size
    }
    auto layout = sheet_layout(o);
    if (!layout) {
        return layout.error();
    }
    if (auto s = detail::check_triangle_work(triangles, std::size_t(layout->cells),
                                             deformable &&
                                                 o.animate == RenderOptions::Animate::recompute);
        !s) {
        return s;
    }
    const std::size_t one = geometry
                                ? geometry->bytes()
                                : detail::estimate_geometry_bytes(scene.primitives, deformable);
    const std::size_t count = std::size_t(std::max(o.frames, 1));
    const bool recomputing =
        deformable && o.animate == RenderOptions::Animate::recompute && (o.frames > 0 || o.time);
    // Each recomputed frame keeps its own geometry until the sheet is drawn; every frame's is
    // uploaded, one at a time.
    const std::size_t geometry_bytes =
        recomputing ? saturating_mul_add(one, count + 1, one) : saturating_mul_add(one, 2);
    // Each texture is uploaded once for each way it is read (sRGB as a decal, linear as a normal
    // or gloss map): the GPU holds it with its mips (a third more), and the mips are built on
    // the CPU one upload at a time.
    std::vector<std::pair<int, detail::TextureUse>> uploads;
    const auto use = [&](const TextureRef &ref, detail::TextureUse how) {
        if (ref.texture >= 0 && std::size_t(ref.texture) < scene.textures.size() &&
            std::find(uploads.begin(), uploads.end(), std::make_pair(ref.texture, how)) ==
                uploads.end()) {
            uploads.emplace_back(ref.texture, how);
        }
    };
    for (const Material &m : scene.materials) {
        use(m.base_color_texture, detail::TextureUse::color);
        use(m.normal_texture, detail::normal_map_use(o.view));
        use(m.gloss_texture, detail::TextureUse::data);
        if (o.shading == Shading::pbr) {
            use(m.occlusion_texture, detail::TextureUse::data);
            use(m.emissive_texture, detail::TextureUse::color);
            use(m.specular_texture, detail::TextureUse::data);
            use(m.specular_color_texture, detail::TextureUse::color);
            use(m.clearcoat_texture, detail::TextureUse::data);
            use(m.clearcoat_roughness_texture, detail::TextureUse::data);
            use(m.clearcoat_normal_texture, detail::TextureUse::data);
            use(m.transmission_texture, detail::TextureUse::data);
        }
    }
    std::size_t texture_bytes = 0, largest_mips = 0;
    for (const auto &[index, how] : uploads) {
        const Image &image = scene.textures[std::size_t(index)].image;
        // The CPU builds 8-bit mips (a third more) one upload at a time.
        const std::size_t bytes = std::size_t(image.width) * std::size_t(image.height) * 4;
        texture_bytes = saturating_mul_add(bytes / 3, detail::gpu_texel_bytes(how), texture_bytes);
        largest_mips = std::max(largest_mips, bytes / 3);
    }
    texture_bytes = saturating_mul_add(1, texture_bytes, largest_mips);
    for (const Texture &t : scene.textures) {
        scene_bytes = saturating_mul_add(std::size_t(t.image.width) * std::size_t(t.image.height),
                                         4, scene_bytes);
    }
    // Multisampled colour and depth (4 bytes each a sample), the resolved colour, the read-back
    // RGBA and the encoded answer with its working copies: an 8-bit PNG at most about as large as
    // the RGBA, a 16-bit one twice that, WebP a straight-alpha copy and the encoder's own ARGB
    // besides its output. A raw view at bit_depth 16 draws into a 16-bit colour buffer (8 bytes
    // a sample) and reads back 16 bits besides the 8-bit copy (8 + 4 bytes).
    const std::size_t samples = std::size_t(std::max(o.msaa, 1));
    const bool read_16 = o.bit_depth == 16 && o.view != View::shaded;
    const std::size_t color_bytes = read_16 ? 8 : 4;
    const std::size_t read_back_bytes = read_16 ? 12 : 4;
    const std::size_t answer_bytes = o.bit_depth == 16 ? 8 : o.format == ImageFormat::webp ? 12 : 4;
    const std::size_t drawn_per_pixel =
        (samples > 1 ? samples * (color_bytes + 4) : 4) + color_bytes + read_back_bytes;
    const std::size_t cell_pixels = std::size_t(o.width) * std::size_t(o.height);
    const std::size_t cells_pixels = saturating_mul_add(cell_pixels, std::size_t(layout->cells));
    std::size_t pixels = 0, target_bytes = 0;
    if (layout->single_pass()) {
        pixels = std::size_t(layout->width) * std::size_t(layout->height);
        target_bytes = saturating_mul_add(pixels, drawn_per_pixel + answer_bytes);
    } else {
        // Cells drawn one at a time (a frame sheet at once), every cell kept, then the sheet (16
        // bits besides 8 when its cells have both) and its encoding, or the animation's encoding
        // of every cell.
        pixels = layout->animated ? cells_pixels
                                  : std::size_t(layout->width) * std::size_t(layout->height);
        const std::size_t drawn = layout->kind == SheetKind::frames ? cells_pixels : cell_pixels;
        target_bytes = saturating_mul_add(
            drawn, drawn_per_pixel,
            saturating_mul_add(cells_pixels, read_back_bytes,
                               saturating_mul_add(pixels, read_back_bytes + answer_bytes)));
    }
    const std::size_t total =
        saturating_mul_add(1, saturating_mul_add(1, scene_bytes, geometry_bytes),
                           saturating_mul_add(1, texture_bytes, target_bytes));
    if (total <= o.budget.max_bytes) {
        return Ok{};
    }
    return o.budget.check_bytes(
        total,
        "the render (geometry " + std::to_string(geometry_bytes) + " bytes" +
            (recomputing ? " for " + std::to_string(count) + " re-based frames" : std::string()) +
            ", textures " + std::to_string(texture_bytes) + " bytes, " +
            (layout->animated ? std::to_string(layout->cells) + " frames of " : std::string()) +
            std::to_string(layout->width) + "x" + std::to_string(layout->height) +
            " pixels at msaa " + std::to_string(samples) + ": " + std::to_string(target_bytes) +
            " bytes)");
}

namespace {

using detail::Box;
using detail::dotf;
using detail::kVertexFloats;
using detail::lint_class;
using detail::normalizef;
using detail::PreparedPrimitive;
using detail::sub;

// The kept bases normalize by division (normalizef), as they always have: the bases' own
// reciprocal rounding (basis_math.hpp) would move their rendered bytes by an ulp.
Vec3 unit_by_division(Vec3 a) {
    const Vec3f n = normalizef({a.x, a.y, a.z});
    return {n[0], n[1], n[2]};
}

// The part of t perpendicular to unit n (Gram-Schmidt, before normalizing).
Vec3f perpendicular(Vec3f t, Vec3f n) {
    return sub(t, Vec3f{n[0] * dotf(n, t), n[1] * dotf(n, t), n[2] * dotf(n, t)});
}

// Provided tangents, or no UVs at all: keep the vertices; frames from TANGENT or from the normal
// (flat normals, one vertex a corner, where there are none). The lint view's facts come from the
// UVs when there are some (lint_classes); the arrays are checked as computed bases check them.
Result<Basis> kept_vertex_basis(const Primitive &p, const std::vector<float> &uvn,
                                bool has_normal_uvs, bool provided, const std::string &where) {
    const std::size_t n = p.vertex_count();
    Basis basis;
    if (has_normal_uvs) {
        if (auto s = basis_detail::check_input({p.positions, p.normals, uvn, p.indices}); !s) {
            return Error{s.error().code, where + ": " + s.error().message};
        }
    }
    if (p.normals.empty()) {
        // Flat normals: one vertex a corner.
        for (std::size_t c = 0; c < p.indices.size(); ++c) {
            basis.source_vertex.push_back(p.indices[c]);
            basis.indices.push_back(std::uint32_t(c));
        }
        basis_detail::flat_normals(p.positions, p.indices, basis.normals, unit_by_division);
        basis.flat_normals = true;
    } else {
        for (std::size_t v = 0; v < n; ++v) {
            basis.source_vertex.push_back(std::uint32_t(v));
        }
        basis.indices = p.indices;
        basis.normals = p.normals;
    }
    const std::size_t total = basis.source_vertex.size();
    basis.tangents.resize(total * 4);
    for (std::size_t v = 0; v < total; ++v) {
        const Vec3f nv =
            normalizef({basis.normals[v * 3], basis.normals[v * 3 + 1], basis.normals[v * 3 + 2]});
        Vec3f t{};
        float w = 1;
        bool ok = false;
        if (provided) {
            const float *pt = &p.tangents[basis.source_vertex[v] * 4];
            const Vec3f raw{pt[0], pt[1], pt[2]};
            const Vec3f ortho = perpendicular(raw, nv);
            if (dotf(ortho, ortho) > 1e-12f) {
                t = normalizef(ortho);
                w = pt[3] < 0 ? -1.0f : 1.0f;
                ok = true;
            }
        }
        if (!ok) {
            const Vec3 axis = basis_detail::fallback_axis(load3(nv.data()));
            t = normalizef(perpendicular({axis.x, axis.y, axis.z}, nv));
            ++basis.fallback_vertices;
        }
        basis.tangents[v * 4] = t[0];
        basis.tangents[v * 4 + 1] = t[1];
        basis.tangents[v * 4 + 2] = t[2];
        basis.tangents[v * 4 + 3] = w;
    }
    if (!has_normal_uvs) {
        basis.fallback_vertices = 0; // no normal map: the frame is never used for shading
    }
    return basis;
}

const Material &material_of(const Scene &scene, const Primitive &p) {
    static const Material kDefaultMaterial = gltf_default_material();
    return p.material >= 0 && std::size_t(p.material) < scene.materials.size()
               ? scene.materials[std::size_t(p.material)]
               : kDefaultMaterial;
}

// Normal-map UVs (set `set`) with the texture transform applied: the basis follows them, so a
// rotated texture turns the basis too.
std::vector<float> normal_map_uvs(const Primitive &p, const TextureRef &ref, int set) {
    std::vector<float> uvn = p.uvs[std::size_t(set)];
    if (ref.has_transform()) {
        for (std::size_t v = 0; v < p.vertex_count(); ++v) {
            const auto t = ref.transformed(uvn[v * 2], uvn[v * 2 + 1]);
            uvn[v * 2] = t[0];
            uvn[v * 2 + 1] = t[1];
        }
    }
    return uvn;
}

// Whether a primitive's bases are its TANGENT (with its NORMAL) as given.
bool keeps_tangents(const Primitive &p, BasisChoice choice) {
    return !p.tangents.empty() && !p.normals.empty() &&
           (choice == BasisChoice::automatic || choice == BasisChoice::provided);
}

// A primitive's bases: provided TANGENT, or computed by the chosen method (seed or MikkTSpace).
Result<Basis> primitive_basis(const Primitive &p, const std::vector<float> &uvn,
                              bool has_normal_uvs, BasisChoice choice, bool anisotropic,
                              const std::string &where, RenderStats &st) {
    const bool provided = keeps_tangents(p, choice);
    if (choice == BasisChoice::provided && p.tangents.empty()) {
        st.notes.push_back(where + ": basis 'provided' but no TANGENT: mikktspace used");
    }
    if (!has_normal_uvs || provided) {
        return kept_vertex_basis(p, uvn, has_normal_uvs, provided, where);
    }
    BasisOptions bo;
    bo.method = choice == BasisChoice::seed ? BasisMethod::seed : BasisMethod::mikktspace;
    bo.anisotropic = anisotropic && bo.method == BasisMethod::seed;
    bo.triangle_facts = false; // only the lint view reads them: lint_classes makes them there
    auto b = compute_basis({p.positions, p.normals, uvn, p.indices}, bo);
    if (!b) {
        return Error{b.error().code, where + ": " + b.error().message};
    }
    return b;
}

// The interleaved vertices of a primitive over its basis's vertices (kVertexFloats each, see
// prepare.hpp), growing `box` by their positions.
void interleave(const Primitive &p, const Basis &basis, const std::vector<float> &uvn,
                const Material &m, PreparedPrimitive &pp, Box &box) {
    const bool has_normal_uvs = !uvn.empty();
    // One UV set (and transform) for every material texture: the base colour's, else the first
    // other one the material has.
    const TextureRef &mref = m.base_color_texture.texture >= 0  ? m.base_color_texture
                             : m.gloss_texture.texture >= 0     ? m.gloss_texture
                             : m.occlusion_texture.texture >= 0 ? m.occlusion_texture
                                                                : m.emissive_texture;
    const int material_set = mref.texcoord;
    const bool has_material_uvs = material_set >= 0 && std::size_t(material_set) < p.uvs.size();
    const std::size_t total = basis.source_vertex.size();
    pp.vertices.resize(total * kVertexFloats);
    for (std::size_t v = 0; v < total; ++v) {
        const std::uint32_t s = basis.source_vertex[v];
        float *dst = &pp.vertices[v * kVertexFloats];
        std::copy_n(&p.positions[s * 3], 3, dst);
        std::copy_n(&basis.normals[v * 3], 3, dst + 3);
        std::copy_n(&basis.tangents[v * 4], 4, dst + 6);
        if (has_normal_uvs) {
            dst[10] = uvn[s * 2];
            dst[11] = uvn[s * 2 + 1];
        }
        if (has_material_uvs) {
            const auto t = mref.transformed(p.uvs[std::size_t(material_set)][s * 2],
                                            p.uvs[std::size_t(material_set)][s * 2 + 1]);
            dst[12] = t[0];
            dst[13] = t[1];
        }
        // Anisotropic seed: the deck's rescale by the mean gradient magnitudes, normalized by
        // their geometric mean so only the anisotropy matters, not the texture's scale.
        float ms = 1, mt = 1;
        if (!basis.magnitudes.empty()) {
            const float a = basis.magnitudes[v * 2], b = basis.magnitudes[v * 2 + 1];
            const float g = std::sqrt(a * b);
            if (g > 0 && std::isfinite(g)) {
                ms = a / g;
                mt = b / g;
            }
        }
        dst[14] = ms;
        dst[15] = mt;
        // Shading pbr reads every texture through its own set and transform (applied per pixel):
        // TEXCOORD_0 and TEXCOORD_1 as they are, and COLOR_0 (white without one).
        for (std::size_t set = 0; set < 2; ++set) {
            if (set < p.uvs.size()) {
                std::copy_n(&p.uvs[set][s * 2], 2, dst + 16 + set * 2);
            }
        }
        if (p.colors.empty()) {
            std::fill_n(dst + 20, 4, 1.0f);
        } else {
            std::copy_n(&p.colors[s * 4], 4, dst + 20);
        }
        box.add(dst);
    }
}

// One primitive with triangles: its bases, interleaved vertices, deformation data and lint
// classes, appended to out.primitives.
Status prepare_primitive(const Scene &scene, const Primitive &p, std::size_t index,
                         const std::string &where, BasisChoice choice, bool anisotropic,
                         bool with_deformation, RenderStats &st, Box &box, PreparedGeometry &out) {
    const Material &m = material_of(scene, p);
    const bool wants_normal_map = m.normal_texture.texture >= 0;
    const int normal_set = m.normal_texture.texcoord;
    const bool has_normal_uvs = normal_set >= 0 && std::size_t(normal_set) < p.uvs.size();
    if (wants_normal_map && !has_normal_uvs) {
        return Error{ErrorCode::unusable, "uv_missing: " + where +
                                              " has a normal map but no TEXCOORD_" +
                                              std::to_string(normal_set)};
    }
    const std::vector<float> uvn =
        has_normal_uvs ? normal_map_uvs(p, m.normal_texture, normal_set) : std::vector<float>{};
    auto basis = primitive_basis(p, uvn, has_normal_uvs, choice, anisotropic, where, st);
    if (!basis) {
        return basis.error();
    }
    st.fallback_vertices += basis->fallback_vertices;
    st.triangles += basis->indices.size() / 3;
    PreparedPrimitive pp;
    pp.material = &m;
    pp.has_uvs = has_normal_uvs;
    pp.given_normals = keeps_tangents(p, choice);
    pp.source = index;
    interleave(p, *basis, uvn, m, pp, box);
    pp.indices = std::move(basis->indices);
    if (with_deformation) {
        detail::add_deformation(p, basis->source_vertex, uvn,
                                anisotropic && choice == BasisChoice::seed, pp);
    }
    out.primitives.push_back(std::move(pp));
    return Ok{};
}

} // namespace

Result<std::shared_ptr<const PreparedGeometry>>
detail::build_geometry(const Scene &scene, const std::vector<Primitive> &primitives,
                       BasisChoice basis_choice, bool anisotropic, RenderStats *stats,
                       bool with_deformation, const Budget &budget) {
    auto geometry = std::make_shared<PreparedGeometry>();
    PreparedGeometry &out = *geometry;
    RenderStats st;
    Box box;
    out.deformable = with_deformation;
    for (std::size_t pi = 0; pi < primitives.size(); ++pi) {
        const Primitive &p = primitives[pi];
        const std::string where = "meshes[" + std::to_string(p.mesh) + "].primitives[" +
                                  std::to_string(p.primitive) + "]";
        if (auto s = budget.check_deadline("the bases of " + where); !s) {
            return s.error();
        }
        if (p.vertex_count() == 0 || p.indices.empty()) {
            continue;
        }
        if (auto s = prepare_primitive(scene, p, pi, where, basis_choice, anisotropic,
                                       with_deformation, st, box, out);
            !s) {
            return s.error();
        }
    }
    if (out.primitives.empty()) {
        // What loading skipped or found invalid is most often why (points only, a primitives
        // field of the wrong type): say it.
        std::string why;
        for (std::size_t i = 0; i < scene.notes.size() && i < 4; ++i) {
            why += (i == 0 ? " (" : "; ") + scene.notes[i];
        }
        return Error{ErrorCode::unusable,
                     "the scene has no triangles to draw" + why + (why.empty() ? "" : ")")};
    }
    // The sphere about the box's centre that holds every vertex (tighter than the box's half
    // diagonal, so a sphere fills the frame).
    out.centre = box.centre();
    float radius2 = 0;
    for (const auto &pp : out.primitives) {
        radius2 = detail::max_distance2(out.centre, pp.vertices, kVertexFloats, radius2);
    }
    out.radius = detail::framed_radius(std::sqrt(radius2));
    out.triangles = st.triangles;
    out.fallback_vertices = st.fallback_vertices;
    out.notes = st.notes;
    if (stats) {
        stats->triangles += out.triangles;
        stats->fallback_vertices += out.fallback_vertices;
        stats->notes.insert(stats->notes.end(), out.notes.begin(), out.notes.end());
    }
    return std::shared_ptr<const PreparedGeometry>(std::move(geometry));
}

} // namespace dot3

namespace dot3::detail {

namespace {

// Seed frames of a primitive on a prepared vertex layout (expanded vertices, `source` naming the
// primitive's vertex each came from), with the positions and normals moved by `target` (or not):
// per vertex the summed, orthonormalized texture gradient S and the mean gradient magnitudes.
struct LayoutFrames {
    std::vector<float> tangents;   // 3 a vertex
    std::vector<float> magnitudes; // 2 a vertex (|S|, |T| normalized by their geometric mean)
};
LayoutFrames layout_frames(const Primitive &p, const std::vector<std::uint32_t> &source,
                           const std::vector<std::uint32_t> &indices, const std::vector<float> &uvn,
                           const MorphTarget *target, const std::vector<float> &normals) {
    const std::size_t nv = source.size();
    std::vector<Vec3f> sum_s(nv, Vec3f{0, 0, 0});
    std::vector<float> len_s(nv, 0), len_t(nv, 0), count(nv, 0);
    const auto position = [&](std::uint32_t v) {
        const std::uint32_t s = source[v];
        Vec3f q{p.positions[s * 3], p.positions[s * 3 + 1], p.positions[s * 3 + 2]};
        if (target && !target->positions.empty()) {
            for (int k = 0; k < 3; ++k)
                q[std::size_t(k)] += target->positions[s * 3 + std::size_t(k)];
        }
        return q;
    };
    for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
        const std::uint32_t a = indices[t], b = indices[t + 1], c = indices[t + 2];
        const Vec3f pa = position(a);
        const basis_detail::TextureGradients g = basis_detail::texture_gradients(
            load3(sub(position(b), pa).data()), load3(sub(position(c), pa).data()),
            &uvn[source[a] * 2], &uvn[source[b] * 2], &uvn[source[c] * 2]);
        if (!(std::fabs(g.det) > 1e-20f)) {
            continue;
        }
        const Vec3f S{g.s.x, g.s.y, g.s.z};
        const Vec3f sn = normalizef(S);
        const float ls = std::sqrt(dotf(S, S)), lt = length(g.t);
        for (std::uint32_t v : {a, b, c}) {
            for (int k = 0; k < 3; ++k)
                sum_s[v][std::size_t(k)] += sn[std::size_t(k)];
            len_s[v] += ls;
            len_t[v] += lt;
            count[v] += 1;
        }
    }
    LayoutFrames out;
    out.tangents.resize(nv * 3);
    out.magnitudes.resize(nv * 2, 1.0f);
    for (std::size_t v = 0; v < nv; ++v) {
        Vec3f n{normals[v * 3], normals[v * 3 + 1], normals[v * 3 + 2]};
        if (target && !target->normals.empty()) {
            for (int k = 0; k < 3; ++k)
                n[std::size_t(k)] += target->normals[source[v] * 3 + std::size_t(k)];
        }
        n = normalizef(n);
        const Vec3f sv = sum_s[v];
        const Vec3f ortho =
            sub(sv, Vec3f{n[0] * dotf(n, sv), n[1] * dotf(n, sv), n[2] * dotf(n, sv)});
        const Vec3f t = dotf(ortho, ortho) > 1e-20f ? normalizef(ortho) : Vec3f{0, 0, 0};
        std::copy(t.begin(), t.end(), &out.tangents[v * 3]);
        if (count[v] > 0) {
            const float a = len_s[v] / count[v], b = len_t[v] / count[v], g = std::sqrt(a * b);
            if (g > 0 && std::isfinite(g)) {
                out.magnitudes[v * 2] = a / g;
                out.magnitudes[v * 2 + 1] = b / g;
            }
        }
    }
    return out;
}

} // namespace

void add_deformation(const Primitive &p, const std::vector<std::uint32_t> &source,
                     const std::vector<float> &uvn, bool anisotropic, PreparedPrimitive &pp) {
    const std::size_t nv = source.size();
    if (!p.joints.empty() && p.weights.size() == p.joints.size()) {
        pp.skin.resize(nv * 8);
        for (std::size_t v = 0; v < nv; ++v) {
            std::copy_n(&p.joints[source[v] * 4], 4, &pp.skin[v * 8]);
            std::copy_n(&p.weights[source[v] * 4], 4, &pp.skin[v * 8 + 4]);
        }
    }
    pp.targets = p.targets.size();
    if (pp.targets == 0) {
        return;
    }
    pp.morph.assign(pp.targets * nv * 12, 0.0f);
    std::vector<float> normals(nv * 3);
    for (std::size_t v = 0; v < nv; ++v) {
        std::copy_n(&pp.vertices[v * kVertexFloats + 3], 3, &normals[v * 3]);
    }
    const bool has_uvs = !uvn.empty();
    LayoutFrames rest;
    if (has_uvs) {
        rest = layout_frames(p, source, pp.indices, uvn, nullptr, normals);
    }
    for (std::size_t ti = 0; ti < pp.targets; ++ti) {
        const MorphTarget &target = p.targets[ti];
        // The deck's keyframed bases: each target's own frame, as a delta from the rest frame,
        // where the asset gives no TANGENT deltas.
        LayoutFrames moved;
        const bool compute =
            has_uvs && (target.tangents.empty() || anisotropic) && !target.positions.empty();
        if (compute) {
            moved = layout_frames(p, source, pp.indices, uvn, &target, normals);
        }
        for (std::size_t v = 0; v < nv; ++v) {
            const std::uint32_t s = source[v];
            float *d = &pp.morph[(ti * nv + v) * 12];
            if (!target.positions.empty())
                std::copy_n(&target.positions[s * 3], 3, d);
            if (!target.normals.empty() && !p.normals.empty())
                std::copy_n(&target.normals[s * 3], 3, d + 4);
            if (!target.tangents.empty()) {
                std::copy_n(&target.tangents[s * 3], 3, d + 8);
            } else if (compute) {
                const float *a = &rest.tangents[v * 3], *b = &moved.tangents[v * 3];
                const bool both =
                    (a[0] != 0 || a[1] != 0 || a[2] != 0) && (b[0] != 0 || b[1] != 0 || b[2] != 0);
                for (int k = 0; k < 3; ++k)
                    d[8 + k] = both ? b[k] - a[k] : 0.0f;
            }
            if (compute && anisotropic) {
                d[3] = moved.magnitudes[v * 2] - rest.magnitudes[v * 2];
                d[7] = moved.magnitudes[v * 2 + 1] - rest.magnitudes[v * 2 + 1];
            }
        }
    }
}

} // namespace dot3::detail

namespace dot3::detail {

namespace {

using Clock = std::chrono::steady_clock;

// One frame's bounding box and the sphere about its centre that holds its positions.
struct Sphere {
    Box box;
    Vec3f centre;
    float radius;
};

Sphere sphere_of(const std::vector<const std::vector<float> *> &positions) {
    Sphere sphere;
    for (const auto *ps : positions) {
        for (std::size_t v = 0; v + 2 < ps->size(); v += 3) {
            sphere.box.add(&(*ps)[v]);
        }
    }
    sphere.centre = sphere.box.centre();
    float r2 = 0;
    for (const auto *ps : positions) {
        r2 = max_distance2(sphere.centre, *ps, 3, r2);
    }
    sphere.radius = std::sqrt(r2);
    return sphere;
}

// The sheet's columns and rows for `count` frames, at most 4096 pixels a side.
Status sheet_layout(const RenderOptions &o, int count, PreparedScene &out) {
    out.columns = o.frames > 0 ? (o.columns > 0 ? std::min(o.columns, count)
                                                : int(std::ceil(std::sqrt(double(count)) - 1e-9)))
                               : 1;
    out.rows = (count + out.columns - 1) / out.columns;
    if (long(o.width) * out.columns > kMaxSheetSide || long(o.height) * out.rows > kMaxSheetSide) {
        return Error{ErrorCode::too_large,
                     "the frame sheet would be " + std::to_string(o.width * out.columns) + "x" +
                         std::to_string(o.height * out.rows) + " pixels; at most " +
                         std::to_string(kMaxSheetSide) + " a side (lower the size or the columns)"};
    }
    return Ok{};
}

// The animation a rigged render plays: the one named, else the first when a time or frames ask
// for one; -1 (the rest pose) when there is none.
Result<int> chosen_animation(const Rig &rig, const RenderOptions &o, RenderStats *stats) {
    if (!rig.animations.empty() && (o.animation || o.time || o.frames > 0)) {
        return o.animation ? find_animation(rig, *o.animation) : Result<int>(0);
    }
    if (stats && (o.animation || o.time)) {
        stats->notes.push_back("the asset has no animation: its rest pose is rendered");
    }
    return -1;
}

// A frame deformed on the CPU with its bases computed again (animate=recompute: the "obvious
// approach"), its own geometry.
Status recomputed_frame(const Scene &scene, const RenderOptions &o,
                        const std::vector<PrimitivePose> &poses, Frame &frame, Sphere &sphere,
                        FramingSupport *support) {
    std::vector<Primitive> deformed;
    deformed.reserve(scene.primitives.size());
    for (std::size_t i = 0; i < scene.primitives.size(); ++i) {
        deformed.push_back(deform(scene.primitives[i], poses[i]));
    }
    auto g = build_geometry(scene, deformed, o.basis, o.anisotropic, nullptr, false, o.budget);
    if (!g)
        return g.error();
    frame.owned = std::move(g.value());
    frame.geometry = frame.owned.get();
    std::vector<const std::vector<float> *> ps;
    ps.reserve(deformed.size());
    for (const auto &d : deformed) {
        ps.push_back(&d.positions);
        if (support) {
            support->add(d.positions, 3);
        }
    }
    sphere = sphere_of(ps);
    return Ok{};
}

// A prepared primitive's deformation in one pose: its bone matrices and its largest morph weights
// (a vertex shader sums at most kMaxActiveTargets targets).
FramePrimitive frame_primitive(const PreparedPrimitive &pp, const PrimitivePose &pr) {
    FramePrimitive fp;
    fp.skinned = pr.skinned;
    for (const auto &m : pr.matrices)
        fp.matrices.insert(fp.matrices.end(), m.begin(), m.end());
    std::vector<int> order;
    for (std::size_t k = 0; k < pr.morph_weights.size() && k < pp.targets; ++k) {
        if (pr.morph_weights[k] != 0)
            order.push_back(int(k));
    }
    std::sort(order.begin(), order.end(), [&](int a, int b) {
        return std::fabs(pr.morph_weights[std::size_t(a)]) >
               std::fabs(pr.morph_weights[std::size_t(b)]);
    });
    fp.morph_count = int(std::min<std::size_t>(order.size(), kMaxActiveTargets));
    for (int k = 0; k < fp.morph_count; ++k) {
        fp.morph_index[std::size_t(k)] = order[std::size_t(k)];
        fp.morph_weight[std::size_t(k)] = pr.morph_weights[std::size_t(order[std::size_t(k)])];
    }
    return fp;
}

// A frame that draws the shared geometry, deformed by the vertex shader (animate=skin); its
// sphere from the positions the CPU deforms the same way.
void skinned_frame(const Scene &scene, const PreparedGeometry &geometry,
                   const std::vector<PrimitivePose> &poses, Frame &frame, Sphere &sphere,
                   FramingSupport *support) {
    frame.geometry = &geometry;
    std::vector<std::vector<float>> posed(geometry.primitives.size());
    std::vector<const std::vector<float> *> ps;
    for (std::size_t i = 0; i < geometry.primitives.size(); ++i) {
        const PreparedPrimitive &pp = geometry.primitives[i];
        const PrimitivePose &pr = poses[pp.source];
        frame.primitives.push_back(frame_primitive(pp, pr));
        deform_positions(scene.primitives[pp.source], pr, posed[i]);
        ps.push_back(&posed[i]);
        if (support) {
            support->add(posed[i], 3);
        }
    }
    sphere = sphere_of(ps);
}

// The times the orbit camera of an animation is fitted over (every render of it, one time or a
// sheet, shares that camera): kFramingSamples evenly spaced from start to end and every
// keyframe time (where linear motion turns), at most kMaxFramingTimes in all.
constexpr int kFramingSamples = 33;
constexpr std::size_t kMaxFramingTimes = 256;

std::vector<float> framing_times(const Animation &a) {
    std::vector<float> keys;
    for (const AnimationSampler &sampler : a.samplers) {
        keys.insert(keys.end(), sampler.times.begin(), sampler.times.end());
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    const std::size_t room = kMaxFramingTimes - std::size_t(kFramingSamples);
    std::vector<float> times = frame_times(a, kFramingSamples);
    for (std::size_t k = 0; k < room && k < keys.size(); ++k) {
        // Evenly thinned where there are more keys than room.
        times.push_back(keys[keys.size() <= room ? k : k * keys.size() / room]);
    }
    std::sort(times.begin(), times.end());
    times.erase(std::unique(times.begin(), times.end()), times.end());
    return times;
}

// Grows `support` by every position of the animation at its framing times (the CPU's skinning
// and morphing, as the vertex shader does them).
Status frame_over_motion(const Scene &scene, const Rig &rig, int animation, const Pose &rest,
                         FramingSupport &support, const Budget &budget) {
    std::vector<float> posed;
    for (float t : framing_times(rig.animations[std::size_t(animation)])) {
        if (auto s = budget.check_deadline("framing the animation"); !s) {
            return s;
        }
        const Pose pose = evaluate_pose(rig, animation, t);
        for (const Primitive &p : scene.primitives) {
            deform_positions(p, primitive_pose(rig, pose, rest, p), posed);
            support.add(posed, 3);
        }
    }
    return Ok{};
}

} // namespace

Status build_frames(const Scene &scene, const RenderOptions &o, const PreparedGeometry &geometry,
                    PreparedScene &out, RenderStats *stats, FramingSupport *support) {
    const int count = std::max(o.frames, 1);
    if (auto s = sheet_layout(o, count, out); !s) {
        return s;
    }
    // Bounded work: a sheet draws its triangles once a frame, and recompute re-bases them each
    // frame (about 4 M triangles a second for MikkTSpace on one core).
    if (auto s = check_triangle_work(geometry.triangles, std::size_t(count),
                                     scene.rig && o.animate == RenderOptions::Animate::recompute);
        !s) {
        return s;
    }
    if (!scene.rig) {
        // A static asset: every frame is its one pose.
        out.frames.assign(std::size_t(count), Frame{nullptr, &geometry, {}});
        out.centre = geometry.centre;
        out.radius = geometry.radius;
        for (const PreparedPrimitive &pp : geometry.primitives) {
            if (support) {
                support->add(pp.vertices, kVertexFloats);
            }
        }
        if (stats && (o.time || o.animation)) {
            stats->notes.push_back("the asset has no animation: its static pose is rendered");
        }
        return Ok{};
    }
    const auto t0 = Clock::now();
    const Rig &rig = *scene.rig;
    auto chosen = chosen_animation(rig, o, stats);
    if (!chosen)
        return chosen.error();
    const int animation = *chosen;
    std::vector<float> times;
    if (animation >= 0) {
        const Animation &a = rig.animations[std::size_t(animation)];
        times =
            o.frames > 0 ? frame_times(a, o.frames) : std::vector<float>{o.time.value_or(a.start)};
    } else {
        times.assign(std::size_t(count), 0.0f);
    }
    const Pose rest = evaluate_pose(rig, -1, 0);
    Box box;
    std::vector<Sphere> spheres;
    double recompute_ms = 0;
    for (float t : times) {
        const Pose pose = animation >= 0 ? evaluate_pose(rig, animation, t) : rest;
        std::vector<PrimitivePose> poses;
        poses.reserve(scene.primitives.size());
        for (const Primitive &p : scene.primitives) {
            poses.push_back(primitive_pose(rig, pose, rest, p));
        }
        Frame frame;
        Sphere sphere{};
        // An animation's camera is fitted to the whole motion below, not to the frames drawn.
        FramingSupport *drawn = animation >= 0 ? nullptr : support;
        if (o.animate == RenderOptions::Animate::recompute) {
            const auto r0 = Clock::now();
            if (auto s = recomputed_frame(scene, o, poses, frame, sphere, drawn); !s) {
                return s;
            }
            recompute_ms += std::chrono::duration<double, std::milli>(Clock::now() - r0).count();
        } else {
            skinned_frame(scene, geometry, poses, frame, sphere, drawn);
        }
        box.add(sphere.box);
        spheres.push_back(sphere);
        out.frames.push_back(std::move(frame));
    }
    if (support && animation >= 0) {
        if (auto s = frame_over_motion(scene, rig, animation, rest, *support, o.budget); !s) {
            return s;
        }
    }
    // One camera for the whole sheet: the sphere about the union's box centre that holds every
    // frame's sphere (for one frame, exactly the static framing).
    const Vec3f c = box.centre();
    float r = 0;
    for (const Sphere &sp : spheres) {
        const Vec3f d = sub(sp.centre, c);
        r = std::max(r, spheres.size() == 1 ? sp.radius : std::sqrt(dotf(d, d)) + sp.radius);
    }
    out.centre = spheres.size() == 1 ? spheres[0].centre : c;
    out.radius = framed_radius(r);
    if (stats) {
        stats->pose_ms +=
            std::chrono::duration<double, std::milli>(Clock::now() - t0).count() - recompute_ms;
        stats->recompute_ms += recompute_ms;
        stats->frames = times.size();
    }
    return Ok{};
}

namespace {

// Where the camera looks from and to, and which way is up.
struct CameraFrame {
    Vec3f eye, target, up;
};

// The camera a render looks through: the asset's N-th when camera=asset:N asks for it (and only
// then), else the request's: the orbit camera, or an exact look-at camera.
Result<Camera> chosen_camera(const Scene &scene, const RenderOptions &o) {
    if (o.asset_camera < 0) {
        Camera camera = o.camera;
        if (o.view_preset) {
            camera.yaw = kViewPresetAngles[std::size_t(*o.view_preset)][0];
            camera.pitch = kViewPresetAngles[std::size_t(*o.view_preset)][1];
        }
        return camera;
    }
    if (std::size_t(o.asset_camera) < scene.cameras.size()) {
        return scene.cameras[std::size_t(o.asset_camera)];
    }
    const std::string asked =
        o.asset_camera == 0 ? "asset" : "asset:" + std::to_string(o.asset_camera);
    return Error{ErrorCode::unusable,
                 "camera=" + asked + ": the asset has " + std::to_string(scene.cameras.size()) +
                     (scene.cameras.size() == 1 ? " camera" : " cameras") +
                     (scene.cameras.empty() ? ""
                                            : " (asset:0 to asset:" +
                                                  std::to_string(scene.cameras.size() - 1) + ")")};
}

// The orbit camera's axes: it looks at the model from yaw degrees about +Y and pitch degrees up
// from the +Z view; right and up as look_at makes them.
struct Orbit {
    Vec3f forward, right, up, look_up;
};

Orbit orbit_of(const Camera &cam) {
    const float yaw = cam.yaw * kPi / 180, pitch = cam.pitch * kPi / 180;
    Orbit o;
    o.forward = {-std::cos(pitch) * std::sin(yaw), -std::sin(pitch),
                 -std::cos(pitch) * std::cos(yaw)};
    o.look_up = {0, 1, 0};
    if (std::fabs(std::cos(pitch)) < 1e-4f) {
        o.look_up = {-std::sin(yaw) * (pitch > 0 ? 1.0f : -1.0f), 0,
                     -std::cos(yaw) * (pitch > 0 ? 1.0f : -1.0f)};
    }
    const Vec3f f = normalizef(o.forward);
    Vec3f s = crossf(f, o.look_up);
    if (dotf(s, s) < 1e-12f) {
        s = crossf(f, std::fabs(f[1]) < 0.9f ? Vec3f{0, 1, 0} : Vec3f{0, 0, 1});
    }
    o.forward = f;
    o.right = normalizef(s);
    o.up = crossf(o.right, f);
    return o;
}

Vec3f along(Vec3f a, float x, Vec3f b, float y) {
    return {a[0] * x + b[0] * y, a[1] * x + b[1] * y, a[2] * x + b[2] * y};
}

// The orbit camera's half-extents of the frame the model may fill: tangents of the half fields
// of view (perspective) or 1 (orthographic, scaled later), less the margin.
std::array<float, 2> fill_tangents(const Camera &cam, float aspect) {
    const float fovy = std::clamp(cam.yfov_degrees, 1.0f, 179.0f) * kPi / 180;
    const float t = cam.orthographic ? 1.0f : std::tan(fovy / 2);
    return {t * aspect * (1 - kFramingMargin), t * (1 - kFramingMargin)};
}

// The directions the fit needs (FramingSupport): the frame's right, left, top and bottom side
// planes' outward normals, then forward and backward.
std::array<Vec3f, 6> framing_directions(const Camera &cam, float aspect) {
    const Orbit v = orbit_of(cam);
    const auto [tx, ty] =
        cam.orthographic ? std::array<float, 2>{0, 0} : fill_tangents(cam, aspect);
    const Vec3f back{-v.forward[0], -v.forward[1], -v.forward[2]};
    return {along(v.right, 1, v.forward, -tx),
            along(v.right, -1, v.forward, -tx),
            along(v.up, 1, v.forward, -ty),
            along(v.up, -1, v.forward, -ty),
            v.forward,
            back};
}

// The fitted orbit camera (docs/scene-document.md, "Framing"): looking along the orbit's forward,
// placed so that every drawn point lies inside the frame less the margin, touching it on both
// sides of the axis that limits the fit and centred on the other, so the model's projected
// extent, not its box's centre, is centred. For the perspective frustum's side planes
// (right - tx forward) . (p - eye) <= 0 and so on, the tightest eye is, in the camera's axes,
//   e_right = (R - L) / 2, e_up = (T - B) / 2,
//   e_forward = min(-(R + L) / (2 tx), -(T + B) / (2 ty)),
// with R, L, T, B the support of the points along the four planes' normals. Orthographic: the
// box of the points' camera coordinates, centred, its larger side (for the aspect) fitted.
struct Fit {
    Vec3f eye, target;
    float near, far, half_h;
};

Fit fit_orbit(const Camera &cam, float aspect, const FramingSupport &support) {
    const Orbit v = orbit_of(cam);
    const auto &e = support.extent;
    const auto [tx, ty] = fill_tangents(cam, aspect);
    Fit fit{};
    float er = 0, eu = 0, ef = 0;
    if (cam.orthographic) {
        const float half_w = (e[0] + e[1]) / 2 / (1 - kFramingMargin);
        fit.half_h = std::max({(e[2] + e[3]) / 2 / (1 - kFramingMargin), half_w / aspect, 1e-6f});
        er = (e[0] - e[1]) / 2;
        eu = (e[2] - e[3]) / 2;
        ef = -e[5] - std::max(e[4] + e[5], fit.half_h); // stand back by the depth, at least
    } else {
        er = (e[0] - e[1]) / 2;
        eu = (e[2] - e[3]) / 2;
        ef = std::min(-(e[0] + e[1]) / (2 * tx), -(e[2] + e[3]) / (2 * ty));
    }
    // A model with no extent (one point): stand a little way off rather than on it.
    const float floor_depth = 1e-6f * std::max(1.0f, std::fabs(e[4]) + std::fabs(e[5]));
    ef = std::min(ef, -e[5] - floor_depth);
    const float z_near = -e[5] - ef, z_far = e[4] - ef;
    fit.eye = along(along(v.right, er, v.up, eu), 1, v.forward, ef);
    fit.target = along(fit.eye, 1, v.forward, (z_near + z_far) / 2);
    fit.near = std::max(z_near * 0.9f, z_far * 1e-5f);
    fit.far = z_far * 1.1f + floor_depth;
    return fit;
}

// The camera: the orbit camera fitted to `support` (the points drawn), or the exact camera given;
// out.view_projection and out.eye. Inputs that would draw nothing are errors, not blank images.
Result<CameraFrame> place_camera(const Camera &cam, const RenderOptions &o,
                                 const FramingSupport *support, PreparedScene &out) {
    const Vec3f centre = out.centre;
    const float radius = out.radius;
    const float aspect = float(o.width) / float(o.height);
    const float fovy = std::clamp(cam.yfov_degrees, 1.0f, 179.0f) * kPi / 180;
    Vec3f eye, target = centre, up = cam.up;
    float near = 0, far = 0, half_h = cam.ymag;
    if (cam.position || support == nullptr || support->empty) {
        eye = cam.position.value_or(Vec3f{centre[0], centre[1], centre[2] + radius * 3});
        target = cam.target ? *cam.target : centre;
        const float distance = std::sqrt(dotf(sub(centre, eye), sub(centre, eye)));
        near = std::max({distance - radius * 1.05f, distance * 1e-3f, 1e-4f});
        far = distance + radius * 1.05f;
    } else {
        const Fit fit = fit_orbit(cam, aspect, *support);
        eye = fit.eye;
        target = fit.target;
        up = orbit_of(cam).look_up;
        near = fit.near;
        far = fit.far;
        half_h = fit.half_h;
    }
    const Mat4 view = look_at(eye, target, up);
    const Mat4 projection = cam.orthographic ? orthographic(half_h * aspect, half_h, near, far)
                                             : perspective(fovy, aspect, near, far);
    out.view_projection = multiply(projection, view);
    out.eye = eye;
    if (cam.position && dotf(sub(target, eye), sub(target, eye)) == 0) {
        return Error{ErrorCode::invalid_argument, "camera: position and target are the same point"};
    }
    const bool finite =
        std::isfinite(radius) &&
        std::all_of(centre.begin(), centre.end(), [](float v) { return std::isfinite(v); }) &&
        std::all_of(out.view_projection.begin(), out.view_projection.end(),
                    [](float v) { return std::isfinite(v); });
    if (!finite) {
        return Error{ErrorCode::unusable,
                     "nonfinite: the model's extent (centre " + std::to_string(centre[0]) + ", " +
                         std::to_string(centre[1]) + ", " + std::to_string(centre[2]) +
                         ", radius " + std::to_string(radius) +
                         ") or the camera overflows single precision: "
                         "coordinates must stay well below 1e19"};
    }
    return CameraFrame{eye, target, up};
}

} // namespace

Light key_light(Vec3f forward, Vec3f up, Shading shading) {
    Light key;
    const Vec3f f = forward;
    const Vec3f s = normalizef(crossf(f, up));
    const Vec3f u = crossf(s, f);
    // Travelling right, down and forward in the camera's frame.
    key.direction =
        normalizef({0.35f * s[0] - 0.45f * u[0] + f[0], 0.35f * s[1] - 0.45f * u[1] + f[1],
                    0.35f * s[2] - 0.45f * u[2] + f[2]});
    if (shading == Shading::pbr) {
        key.intensity = 3.14159265358979f;
    }
    return key;
}

Light orbit_key_light(const Camera &camera, Shading shading) {
    const Orbit v = orbit_of(camera);
    return key_light(v.forward, v.look_up, shading);
}

bool uses_key_light(const Scene &scene, const RenderOptions &o) {
    return !o.lights_given && scene.lights.empty() &&
           !(o.shading == Shading::pbr && o.environment != EnvironmentChoice::none);
}

namespace {

// The lights: the request's, else the asset's, else a key light over the camera's left shoulder
// (shading pbr: only without an environment, and with intensity pi, so a white matte surface
// facing it is as bright as under dot3); the request's colour and intensity over each; at most 8.
void choose_lights(const Scene &scene, const RenderOptions &o, const CameraFrame &v,
                   PreparedScene &out, RenderStats *stats) {
    if (o.lights_given) {
        out.lights = o.lights;
    } else if (!scene.lights.empty()) {
        out.lights = scene.lights;
    } else if (o.shading == Shading::pbr && o.environment != EnvironmentChoice::none) {
        out.lights.clear(); // the environment lights it, as glTF viewers do
    } else {
        out.lights = {key_light(normalizef(sub(v.target, v.eye)), v.up, o.shading)};
    }
    for (Light &l : out.lights) {
        if (o.light_color)
            l.color = *o.light_color;
        if (o.light_intensity)
            l.intensity = *o.light_intensity;
    }
    if (out.lights.size() > 8) {
        if (stats) {
            stats->notes.push_back("only the first 8 lights are used");
        }
        out.lights.resize(8);
    }
}

} // namespace

Result<PreparedScene> prepare(const Scene &scene, const RenderOptions &o, RenderStats *stats,
                              const PreparedGeometry *geometry) {
    if (o.width < 1 || o.width > 4096 || o.height < 1 || o.height > 4096) {
        return Error{ErrorCode::invalid_argument, "width and height must be 1..4096"};
    }
    const auto camera = chosen_camera(scene, o);
    if (!camera) {
        return camera.error();
    }
    // The orbit camera is fitted to every point drawn, gathered while the frames are built.
    std::optional<FramingSupport> support;
    if (!camera->position) {
        support.emplace(framing_directions(*camera, float(o.width) / float(o.height)));
    }
    PreparedScene out;
    if (stats) {
        // What loading skipped or read leniently comes first in the answer's notes.
        stats->notes.insert(stats->notes.begin(), scene.notes.begin(), scene.notes.end());
    }
    if (geometry == nullptr) {
        auto g = prepare_geometry(scene, o.basis, o.anisotropic, stats, o.budget);
        if (!g) {
            return g.error();
        }
        out.owned = std::move(g.value());
        geometry = out.owned.get();
    } else if (stats) {
        stats->triangles += geometry->triangles;
        stats->fallback_vertices += geometry->fallback_vertices;
        stats->notes.insert(stats->notes.end(), geometry->notes.begin(), geometry->notes.end());
    }
    out.geometry = geometry;
    if (auto st = build_frames(scene, o, *geometry, out, stats, support ? &*support : nullptr);
        !st) {
        return st.error();
    }
    auto view = place_camera(*camera, o, support ? &*support : nullptr, out);
    if (!view) {
        return view.error();
    }
    choose_lights(scene, o, *view, out, stats);
    out.ambient = o.ambient;
    out.anisotropic = o.anisotropic;
    return out;
}

} // namespace dot3::detail
