#include "dot3/tangents.hpp"

#include "bases/basis_math.hpp"
#include "input/gltf_model.hpp"
#include "input/normal_fallback.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <ostream>
#include <streambuf>

namespace dot3 {

namespace {

// An output stream straight into a byte vector (the few kB of tinygltf's JSON).
class VectorSink : public std::streambuf {
  public:
    explicit VectorSink(std::vector<std::uint8_t> &out) : out_(out) {}

  protected:
    int_type overflow(int_type c) override {
        if (c != traits_type::eof()) {
            out_.push_back(std::uint8_t(c));
        }
        return c;
    }
    std::streamsize xsputn(const char *s, std::streamsize n) override {
        out_.insert(out_.end(), reinterpret_cast<const std::uint8_t *>(s),
                    reinterpret_cast<const std::uint8_t *>(s) + n);
        return n;
    }

  private:
    std::vector<std::uint8_t> &out_;
};

constexpr std::uint8_t kZeros[4] = {0, 0, 0, 0};

// Bytes appended after buffer 0 (new accessors, embedded images), as pieces that lie where they
// were made: the input's buffer stays where tinygltf put it, images where they were loaded, the
// computed arrays (TANGENT above all) where the basis wrote them, and each is written out once
// from there, never gathered into one block.
struct Appendix {
    std::size_t base = 0; ///< buffer 0's size rounded up to 4: where the appended bytes begin
    std::size_t size = 0; ///< bytes appended so far, padding included
    std::vector<std::span<const std::uint8_t>> pieces; ///< in file order
    std::vector<std::shared_ptr<void>> kept;           ///< the arrays pieces point into

    /// Keeps `data` until the GLB is written and returns its bytes (a moved vector keeps its
    /// storage, so the span stays valid).
    template <typename T> std::span<const std::uint8_t> keep(std::vector<T> &&data) {
        auto held = std::make_shared<std::vector<T>>(std::move(data));
        kept.push_back(held);
        return {reinterpret_cast<const std::uint8_t *>(held->data()), held->size() * sizeof(T)};
    }
};

// One buffer for the whole model when it has none or several (a GLB holds one BIN chunk); a
// model with one buffer keeps it as it is (where it lies, when borrowed).
void merge_buffers(gltf::LoadedModel &loaded) {
    tinygltf::Model &m = loaded.model;
    if (m.buffers.size() == 1) {
        return;
    }
    const gltf::ModelData data(loaded);
    std::vector<unsigned char> merged;
    std::size_t total = 0;
    for (std::size_t b = 0; b < m.buffers.size(); ++b) {
        total += data.buffer(int(b)).size() + 3;
    }
    merged.reserve(total);
    std::vector<std::size_t> base(m.buffers.size());
    for (std::size_t b = 0; b < m.buffers.size(); ++b) {
        while (merged.size() % 4 != 0) {
            merged.push_back(0);
        }
        base[b] = merged.size();
        const auto bytes = data.buffer(int(b));
        merged.insert(merged.end(), bytes.begin(), bytes.end());
    }
    for (auto &v : m.bufferViews) {
        v.byteOffset += base[std::size_t(v.buffer)];
        v.buffer = 0;
    }
    tinygltf::Buffer one;
    one.data = std::move(merged);
    m.buffers.clear();
    m.buffers.push_back(std::move(one));
    loaded.bin = {}; // buffer 0 is the merged copy now
}

// A new view of buffer 0 over `bytes` appended (4-aligned, as accessors need); `bytes` must stay
// valid until the GLB is written (Appendix::keep). Nothing reads an appended view back: the
// model's own checks (gltf::read_floats) see only buffer 0's data.
int append_view(tinygltf::Model &m, Appendix &extra, std::span<const std::uint8_t> bytes,
                int target) {
    if (const std::size_t pad = (4 - extra.size % 4) % 4; pad > 0) {
        extra.pieces.emplace_back(kZeros, pad);
        extra.size += pad;
    }
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = extra.base + extra.size;
    v.byteLength = bytes.size();
    v.target = target;
    extra.pieces.push_back(bytes);
    extra.size += bytes.size();
    m.bufferViews.push_back(v);
    return int(m.bufferViews.size()) - 1;
}

int append_floats(tinygltf::Model &m, Appendix &extra, std::vector<float> &&floats, int components,
                  bool min_max = false) {
    const auto &data = floats;
    const std::size_t count = data.size() / std::size_t(components);
    tinygltf::Accessor a;
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.count = count;
    a.type = components == 2   ? TINYGLTF_TYPE_VEC2
             : components == 3 ? TINYGLTF_TYPE_VEC3
             : components == 4 ? TINYGLTF_TYPE_VEC4
                               : TINYGLTF_TYPE_SCALAR;
    if (min_max && a.count > 0) {
        a.minValues.assign(std::size_t(components), 1e300);
        a.maxValues.assign(std::size_t(components), -1e300);
        for (std::size_t i = 0; i < data.size(); ++i) {
            const std::size_t c = i % std::size_t(components);
            a.minValues[c] = std::min(a.minValues[c], double(data[i]));
            a.maxValues[c] = std::max(a.maxValues[c], double(data[i]));
        }
    }
    a.bufferView =
        append_view(m, extra, extra.keep(std::move(floats)), TINYGLTF_TARGET_ARRAY_BUFFER);
    m.accessors.push_back(a);
    return int(m.accessors.size()) - 1;
}

int components_of(const tinygltf::Accessor &a) {
    return tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
}

// What adding tangents will hold, from declared counts, before any accessor is read: the parsed
// buffers and their merged copy, then per triangle primitive the rewritten attributes (at most
// 3 vertices a triangle where the basis splits or flat normals are made) with NORMAL, TANGENT
// and 32-bit indices, held in the merged buffer, the serialized GLB and the answer.
Result<std::size_t> check_tangents_budget(const gltf::LoadedModel &loaded,
                                          const LoadLimits &limits) {
    const tinygltf::Model &m = loaded.model;
    std::size_t buffers = 0, written = 0;
    for (std::size_t b = 0; b < m.buffers.size(); ++b) {
        buffers = saturating_mul_add(1, buffers, gltf::ModelData(loaded).buffer(int(b)).size());
    }
    for (const auto &mesh : m.meshes) {
        for (const auto &p : mesh.primitives) {
            auto pos = p.attributes.find("POSITION");
            if (pos == p.attributes.end()) {
                continue;
            }
            const std::size_t vertices = gltf::declared_count(m, pos->second);
            const std::size_t index_count =
                p.indices >= 0 ? gltf::declared_count(m, p.indices) : vertices;
            const bool strip =
                p.mode == TINYGLTF_MODE_TRIANGLE_STRIP || p.mode == TINYGLTF_MODE_TRIANGLE_FAN;
            const std::size_t corners = strip ? saturating_mul_add(index_count, 3) : index_count;
            const std::size_t out_vertices = basis_detail::estimated_basis_vertices(
                vertices, corners, p.attributes.count("NORMAL") != 0);
            std::size_t per_vertex = (3 + 4) * 4; // NORMAL, TANGENT
            for (const auto &[name, accessor] : p.attributes) {
                const std::size_t count =
                    std::max<std::size_t>(gltf::declared_count(m, accessor), 1);
                per_vertex = saturating_mul_add(1, per_vertex,
                                                gltf::declared_floats(m, accessor) / count * 4);
            }
            for (const auto &target : p.targets) {
                per_vertex = saturating_mul_add(1, per_vertex, target.size() * 3 * 4);
            }
            written = saturating_mul_add(out_vertices, per_vertex,
                                         saturating_mul_add(corners, 4, written));
        }
    }
    const std::size_t total = saturating_mul_add(buffers, 2, saturating_mul_add(written, 3));
    if (auto s = limits.budget.check_bytes(total, "adding tangents (buffers " +
                                                      std::to_string(buffers) + " bytes, " +
                                                      std::to_string(written) + " bytes written)");
        !s) {
        return s.error();
    }
    return written;
}

// Images travel as the bytes they came in, in buffer views of the one buffer.
Status embed_images(gltf::LoadedModel &loaded, Appendix &extra) {
    tinygltf::Model &m = loaded.model;
    for (std::size_t i = 0; i < m.images.size(); ++i) {
        auto &image = m.images[i];
        if (image.bufferView >= 0) {
            continue;
        }
        const auto encoded = loaded.image_data(int(i));
        if (encoded.empty()) {
            return Error{ErrorCode::missing_file, "images[" + std::to_string(i) + "] has no data"};
        }
        const bool png = encoded.size() > 4 && encoded[1] == 'P';
        image.bufferView = append_view(m, extra, encoded, 0); // lives as long as `loaded`
        image.mimeType = png ? "image/png" : "image/jpeg";
        image.uri.clear();
        image.image.clear();
        image.width = image.height = -1;
    }
    return Ok{};
}

// What a primitive's bases are computed from: its accessors where they lie when they are
// tightly packed floats and 32-bit triangles (gltf::packed_floats), else read into the vectors.
// A NORMAL of zero length or not finite is replaced as the loader replaces it for a render
// (input/normal_fallback.hpp), so the tangents are the ones a render computes; `replaced` lists
// those vertices, whose NORMAL the written GLB then holds too.
struct BasisArrays {
    std::span<const float> positions, uvs, normals;
    std::span<const std::uint32_t> indices;
    std::vector<float> own_positions, own_uvs, own_normals;
    std::vector<std::uint32_t> own_indices;
    std::vector<std::uint32_t> replaced;
};

Status read_basis_floats(const gltf::ModelData &m, int accessor, int components,
                         const LoadLimits &limits, const std::string &what,
                         std::span<const float> &out, std::vector<float> &own,
                         gltf::Nonfinite nonfinite = gltf::Nonfinite::error) {
    out = gltf::packed_floats(m, accessor, components, limits);
    if (!out.empty()) {
        return Ok{};
    }
    auto r = gltf::read_floats(m, accessor, components, limits, what, nonfinite);
    if (!r) {
        return r.error();
    }
    own = std::move(r.value());
    out = own;
    return Ok{};
}

Status read_basis_arrays(const gltf::ModelData &m, const tinygltf::Primitive &p,
                         const std::string &uv_name, const std::string &where,
                         const LoadLimits &limits, BasisArrays &out) {
    if (auto s = read_basis_floats(m, p.attributes.at("POSITION"), 3, limits, where + " POSITION",
                                   out.positions, out.own_positions);
        !s) {
        return s;
    }
    const std::size_t n = out.positions.size() / 3;
    if (auto s = read_basis_floats(m, p.attributes.at(uv_name), 2, limits, where + " " + uv_name,
                                   out.uvs, out.own_uvs);
        !s) {
        return s;
    }
    if (p.attributes.count("NORMAL")) {
        // Non-finite NORMALs are kept here and replaced below, as the loader does.
        if (auto s = read_basis_floats(m, p.attributes.at("NORMAL"), 3, limits, where + " NORMAL",
                                       out.normals, out.own_normals, gltf::Nonfinite::keep);
            !s) {
            return s;
        }
    }
    out.indices = gltf::packed_triangles(m, p, n, limits);
    if (out.indices.empty()) {
        auto indices = gltf::read_triangles(m, p, n, limits);
        if (!indices) {
            return indices.error();
        }
        out.own_indices = std::move(indices.value());
        out.indices = out.own_indices;
    }
    if (out.uvs.size() != n * 2 || (!out.normals.empty() && out.normals.size() != n * 3)) {
        return Error{ErrorCode::unusable, where + ": attributes differ in count"};
    }
    if (has_invalid_normal(out.normals)) {
        if (out.own_normals.empty()) {
            out.own_normals.assign(out.normals.begin(), out.normals.end());
        }
        out.replaced = replace_invalid_normals(out.positions, out.indices, out.own_normals);
        out.normals = out.own_normals;
    }
    return Ok{};
}

// An attribute re-indexed through the basis's source_vertex, as a new accessor (joint indices
// stay unsigned integers, as glTF requires; POSITION keeps its bounds).
// `replacement`, when not empty, is read instead of the accessor (NORMAL with the loader's
// replacements).
Result<int> remap_attribute(gltf::LoadedModel &loaded, Appendix &extra, int accessor,
                            const std::string &what,
                            const std::vector<std::uint32_t> &source_vertex,
                            const LoadLimits &limits, std::span<const float> replacement = {}) {
    tinygltf::Model &m = loaded.model;
    const int comps = components_of(m.accessors[std::size_t(accessor)]);
    std::span<const float> data = replacement;
    std::vector<float> own;
    if (data.empty()) {
        if (auto s = read_basis_floats(loaded, accessor, comps, limits, what, data, own); !s) {
            return s.error();
        }
    }
    std::vector<float> out(source_vertex.size() * std::size_t(comps));
    for (std::size_t v = 0; v < source_vertex.size(); ++v) {
        std::memcpy(&out[v * std::size_t(comps)], &data[source_vertex[v] * std::size_t(comps)],
                    std::size_t(comps) * 4);
    }
    if (what.find(" JOINTS_") != std::string::npos) {
        std::vector<std::uint16_t> joints(out.size());
        for (std::size_t i = 0; i < out.size(); ++i) {
            joints[i] = std::uint16_t(std::clamp(out[i], 0.0f, 65535.0f));
        }
        tinygltf::Accessor a;
        a.bufferView =
            append_view(m, extra, extra.keep(std::move(joints)), TINYGLTF_TARGET_ARRAY_BUFFER);
        a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
        a.count = source_vertex.size();
        a.type = TINYGLTF_TYPE_VEC4;
        m.accessors.push_back(a);
        return int(m.accessors.size()) - 1;
    }
    return append_floats(m, extra, std::move(out), comps,
                         what.find("POSITION") != std::string::npos);
}

// Every attribute but TANGENT, and every morph target's, re-indexed through source_vertex;
// NORMAL from `normals` when they replaced some of the accessor's.
Status remap_attributes(gltf::LoadedModel &m, Appendix &extra, tinygltf::Primitive &p,
                        const std::string &where, const std::vector<std::uint32_t> &source_vertex,
                        const LoadLimits &limits, std::span<const float> normals) {
    for (auto &[name, accessor] : p.attributes) {
        if (name == "TANGENT") {
            continue;
        }
        auto r = remap_attribute(m, extra, accessor, where + " " + name, source_vertex, limits,
                                 name == "NORMAL" ? normals : std::span<const float>{});
        if (!r) {
            return r.error();
        }
        accessor = *r;
    }
    for (std::size_t t = 0; t < p.targets.size(); ++t) {
        for (auto &[name, accessor] : p.targets[t]) {
            auto r = remap_attribute(m, extra, accessor,
                                     where + " targets[" + std::to_string(t) + "] " + name,
                                     source_vertex, limits);
            if (!r) {
                return r.error();
            }
            accessor = *r;
        }
    }
    return Ok{};
}

// One triangle primitive with UVs: its bases computed, its attributes re-indexed where the
// basis split vertices (or made flat normals), then TANGENT (and flat or replaced NORMAL) added.
Status add_primitive_tangents(gltf::LoadedModel &loaded, Appendix &extra, tinygltf::Primitive &p,
                              const std::string &where, BasisMethod method, int threads,
                              const LoadLimits &limits, std::vector<std::string> *notes) {
    tinygltf::Model &m = loaded.model;
    int set = 0;
    if (p.material >= 0 && std::size_t(p.material) < m.materials.size() &&
        m.materials[std::size_t(p.material)].normalTexture.index >= 0) {
        set = m.materials[std::size_t(p.material)].normalTexture.texCoord;
    }
    const std::string uv_name = "TEXCOORD_" + std::to_string(set);
    if (!p.attributes.count("POSITION") || !p.attributes.count(uv_name)) {
        return Ok{};
    }
    BasisArrays in;
    if (auto s = read_basis_arrays(loaded, p, uv_name, where, limits, in); !s) {
        return s;
    }
    const std::size_t n = in.positions.size() / 3;
    const bool converted =
        p.mode == TINYGLTF_MODE_TRIANGLE_STRIP || p.mode == TINYGLTF_MODE_TRIANGLE_FAN;
    BasisOptions o;
    o.method = method;
    o.triangle_facts = false; // lint's, not read here
    o.threads = threads;
    // The input's own triangle list stays the output's when nothing splits: not copied then.
    o.indices_only_when_split = !converted && p.indices >= 0;
    o.lean_scratch = true; // one mesh's bases, once, in a process whose peak is the file's
    auto basis = compute_basis({in.positions, in.normals, in.uvs, in.indices}, o);
    if (!basis) {
        return Error{basis.error().code, where + ": " + basis.error().message};
    }
    const bool identity = basis->source_vertex.size() == n && !basis->flat_normals;
    const std::span<const float> replaced_normals =
        in.replaced.empty() ? std::span<const float>{} : in.normals;
    if (!identity) {
        if (auto s = remap_attributes(loaded, extra, p, where, basis->source_vertex, limits,
                                      replaced_normals);
            !s) {
            return s;
        }
    } else if (!in.replaced.empty()) {
        p.attributes["NORMAL"] = append_floats(m, extra, std::move(in.own_normals), 3);
    }
    if (!in.replaced.empty() && notes) {
        notes->push_back(invalid_normals_note(where, in.replaced.size()) +
                         " (the GLB's NORMAL holds it, and TANGENT is computed against it)");
    }
    if (!identity || converted || p.indices < 0) {
        tinygltf::Accessor a;
        a.count = basis->indices.size();
        a.bufferView = append_view(m, extra, extra.keep(std::move(basis->indices)),
                                   TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
        a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        a.type = TINYGLTF_TYPE_SCALAR;
        m.accessors.push_back(a);
        p.indices = int(m.accessors.size()) - 1;
        p.mode = TINYGLTF_MODE_TRIANGLES;
    }
    if (basis->flat_normals) {
        p.attributes["NORMAL"] = append_floats(m, extra, std::move(basis->normals), 3);
    }
    // Written out from where the basis computed it.
    p.attributes["TANGENT"] = append_floats(m, extra, std::move(basis->tangents), 4);
    return Ok{};
}

// An integer accessor's min/max as the input gave them, kept from tinygltf's writer: it casts
// each to int, undefined behaviour for a value outside int's range (an UNSIGNED_INT past 2^31, or
// any number a hostile file writes). Such bounds are written back from here, as the numbers
// they were.
struct HeldBounds {
    std::size_t accessor = 0;
    std::vector<double> min, max;
};

bool fits_int(const std::vector<double> &values) {
    return std::all_of(values.begin(), values.end(), [](double v) {
        return v >= double(std::numeric_limits<int>::min()) &&
               v <= double(std::numeric_limits<int>::max());
    });
}

std::vector<HeldBounds> hold_integer_bounds(tinygltf::Model &m) {
    std::vector<HeldBounds> held;
    for (std::size_t i = 0; i < m.accessors.size(); ++i) {
        auto &a = m.accessors[i];
        const bool floats = a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                            a.componentType == TINYGLTF_COMPONENT_TYPE_DOUBLE;
        if (!floats && (!fits_int(a.minValues) || !fits_int(a.maxValues))) {
            held.push_back({i, std::move(a.minValues), std::move(a.maxValues)});
            a.minValues.clear();
            a.maxValues.clear();
        }
    }
    return held;
}

// Writes held bounds into the model's written JSON (integers where they are); the model, which
// is not written again, keeps them cleared.
void restore_integer_bounds(const std::vector<HeldBounds> &held, nlohmann::json &root) {
    const auto number = [](double v) -> nlohmann::json {
        if (std::trunc(v) == v && std::fabs(v) < 9.0e15) {
            return std::int64_t(v);
        }
        return v;
    };
    for (const auto &h : held) {
        auto &a = root["accessors"][h.accessor];
        for (const auto &[key, values] : {std::pair{"min", &h.min}, std::pair{"max", &h.max}}) {
            if (!values->empty()) {
                auto &out = a[key] = nlohmann::json::array();
                for (const double v : *values) {
                    out.push_back(number(v));
                }
            }
        }
    }
}

// The GLB's header and JSON chunk, and the BIN chunk's header, for `m` whose buffer 0 will be
// `bin_length` bytes. tinygltf writes the JSON with buffer 0 emptied (it would otherwise copy the
// buffer into the stream), and its byteLength is then set to what the BIN chunk will hold.
Result<std::string> glb_head(tinygltf::Model &m, std::size_t bin_length) {
    std::vector<unsigned char> held = std::move(m.buffers[0].data);
    m.buffers[0].data.clear();
    m.buffers[0].uri.clear();
    const std::vector<HeldBounds> bounds = hold_integer_bounds(m);
    std::vector<std::uint8_t> json_only;
    VectorSink sink(json_only);
    std::ostream stream(&sink);
    tinygltf::TinyGLTF writer;
    const bool written = writer.WriteGltfSceneToStream(&m, stream, false, true);
    m.buffers[0].data = std::move(held);
    if (!written || json_only.size() < 20) {
        return Error{ErrorCode::internal, "writing the GLB's JSON failed"};
    }
    const auto *text = reinterpret_cast<const char *>(json_only.data());
    nlohmann::json root = nlohmann::json::parse(text + 20, text + json_only.size(), nullptr, false);
    if (root.is_discarded() || !root.contains("buffers") || !root["buffers"].is_array() ||
        root["buffers"].empty() ||
        (!bounds.empty() && (!root.contains("accessors") || !root["accessors"].is_array() ||
                             root["accessors"].size() != m.accessors.size()))) {
        return Error{ErrorCode::internal, "the GLB's JSON has no buffer or lacks accessors"};
    }
    restore_integer_bounds(bounds, root);
    root["buffers"][0]["byteLength"] = bin_length;
    std::string json = root.dump();
    json.resize((json.size() + 3) / 4 * 4, ' ');
    const std::size_t bin_chunk = (bin_length + 3) / 4 * 4;
    const std::uint64_t total = 12 + 8 + json.size() + (bin_length > 0 ? 8 + bin_chunk : 0);
    if (total > UINT32_MAX) {
        return Error{ErrorCode::too_large, "the GLB would be over 4 GiB"};
    }
    std::string head(20, '\0');
    const auto put32 = [](std::string &to, std::size_t at, std::uint64_t v) {
        for (int k = 0; k < 4; ++k) {
            to[at + std::size_t(k)] = char(std::uint8_t(v >> (8 * k)));
        }
    };
    put32(head, 0, 0x46546C67); // "glTF"
    put32(head, 4, 2);
    put32(head, 8, total);
    put32(head, 12, json.size());
    put32(head, 16, 0x4E4F534A); // "JSON"
    head += json;
    if (bin_length > 0) {
        const std::size_t at = head.size();
        head.resize(at + 8);
        put32(head, at, bin_chunk);
        put32(head, at + 4, 0x004E4942); // "BIN\0"
    }
    return head;
}

} // namespace

Status write_tangents(std::span<const std::uint8_t> bytes, const GlbWriter &write,
                      const FileMap &files, BasisMethod method, const LoadLimits &limits,
                      int threads, std::vector<std::string> *notes,
                      const std::function<void()> &parsed) {
    gltf::LoadedModel loaded;
    // The BIN chunk is read where it lies in `bytes`, never copied (LoadedModel::bin).
    if (auto s = gltf::load_model(bytes, files, limits, loaded, true); !s) {
        return s;
    }
    if (parsed && loaded.bin.empty()) {
        parsed();
    }
    tinygltf::Model &m = loaded.model;
    if (notes && !loaded.decoded.empty()) {
        notes->push_back(loaded.decoded +
                         " decoded: the GLB is written uncompressed (asset.extras.dot3_decoded "
                         "says so too)");
    }
    auto written = check_tangents_budget(loaded, limits);
    if (!written) {
        return written.error();
    }
    merge_buffers(loaded);
    const auto bin = gltf::ModelData(loaded).buffer(0);
    Appendix extra;
    extra.base = (bin.size() + 3) / 4 * 4;
    if (auto s = embed_images(loaded, extra); !s) {
        return s;
    }
    for (std::size_t mi = 0; mi < m.meshes.size(); ++mi) {
        for (std::size_t pi = 0; pi < m.meshes[mi].primitives.size(); ++pi) {
            tinygltf::Primitive &p = m.meshes[mi].primitives[pi];
            const std::string where =
                "meshes[" + std::to_string(mi) + "].primitives[" + std::to_string(pi) + "]";
            if (auto s = limits.budget.check_deadline("tangents of " + where); !s) {
                return s;
            }
            if (p.mode != -1 && p.mode != TINYGLTF_MODE_TRIANGLES &&
                p.mode != TINYGLTF_MODE_TRIANGLE_STRIP && p.mode != TINYGLTF_MODE_TRIANGLE_FAN) {
                continue;
            }
            if (auto s =
                    add_primitive_tangents(loaded, extra, p, where, method, threads, limits, notes);
                !s) {
                return s;
            }
        }
    }
    const std::size_t bin_length = extra.size == 0 ? bin.size() : extra.base + extra.size;
    auto head = glb_head(m, bin_length);
    if (!head) {
        return head.error();
    }
    // The pieces in file order: header and JSON, buffer 0 where it lies, the appended views, and
    // zeros padding each part to 4.
    const std::size_t bin_pad = extra.size == 0 ? 0 : extra.base - bin.size();
    const std::size_t tail_pad = (4 - bin_length % 4) % 4;
    std::vector<std::span<const std::uint8_t>> pieces = {
        {reinterpret_cast<const std::uint8_t *>(head->data()), head->size()},
        {bin.data(), bin.size()},
        {kZeros, bin_pad},
    };
    pieces.insert(pieces.end(), extra.pieces.begin(), extra.pieces.end());
    pieces.emplace_back(kZeros, tail_pad);
    return write(pieces);
}

Result<std::vector<std::uint8_t>> add_tangents(std::span<const std::uint8_t> bytes,
                                               const FileMap &files, BasisMethod method,
                                               const LoadLimits &limits, int threads,
                                               std::vector<std::string> *notes) {
    std::vector<std::uint8_t> glb;
    const auto gather = [&glb](GlbPieces pieces) -> Status {
        std::size_t total = 0;
        for (const auto &piece : pieces) {
            total += piece.size();
        }
        glb.reserve(total);
        for (const auto &piece : pieces) {
            glb.insert(glb.end(), piece.begin(), piece.end());
        }
        return Ok{};
    };
    if (auto s = write_tangents(bytes, gather, files, method, limits, threads, notes); !s) {
        return s.error();
    }
    return glb;
}

} // namespace dot3
