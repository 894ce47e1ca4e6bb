// glTF 2.0 / GLB through tinygltf, with dot3's own checks first: GLB framing, JSON shape (depth,
// sizes), URIs, buffer and buffer-view ranges; file callbacks that serve only the files supplied
// with the request; images kept as bytes, never decoded by tinygltf.

#include "input/gltf_model.hpp"

#include "bases/basis_math.hpp"
#include "dot3/uri.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

namespace dot3::gltf {

namespace {

constexpr std::uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A; // "JSON"
constexpr std::uint32_t kChunkBin = 0x004E4942;  // "BIN\0"

std::uint32_t le32(const std::uint8_t *p) {
    return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
           std::uint32_t(p[3]) << 24;
}

// Where a URI may point: a data: URI, or a relative reference to a file supplied with the model.
// Returns the file's key in `files` (empty for data:), or an error naming `what`.
Result<std::string> check_uri(const std::string &uri, const FileMap &files,
                              const std::string &what) {
    if (uri.rfind("data:", 0) == 0) {
        return std::string();
    }
    auto unescaped = percent_decode(uri, PlusMeans::plus, what + ".uri");
    if (!unescaped) {
        return unescaped.error();
    }
    const std::string &decoded = unescaped.value();
    const auto forbidden = [&](const std::string &why) {
        return Error{ErrorCode::forbidden_uri, what + ": URI '" + uri + "' " + why};
    };
    if (decoded.empty()) {
        return forbidden("is empty");
    }
    const char first = decoded[0];
    if (first == '/' || first == '\\' || (decoded.size() > 1 && decoded[1] == ':')) {
        return forbidden("is an absolute path");
    }
    const auto colon = decoded.find(':');
    const auto slash = decoded.find('/');
    if (colon != std::string::npos && (slash == std::string::npos || colon < slash)) {
        return forbidden("has a scheme other than data: (dot3 reads no network or file URIs)");
    }
    std::size_t start = 0;
    while (start <= decoded.size()) {
        std::size_t end = decoded.find_first_of("/\\", start);
        if (end == std::string::npos) {
            end = decoded.size();
        }
        if (decoded.compare(start, end - start, "..") == 0) {
            return forbidden("climbs out of the model's folder with '..'");
        }
        start = end + 1;
    }
    if (decoded.find('\0') != std::string::npos) {
        return forbidden("holds a NUL byte");
    }
    std::string key = decoded;
    while (key.rfind("./", 0) == 0) {
        key = key.substr(2);
    }
    if (files.find(key) == files.end()) {
        return Error{ErrorCode::missing_file,
                     what + ": the file '" + decoded + "' it names was not supplied"};
    }
    return key;
}

// Bytes a data: URI holds, from its length alone (base64, or the raw remainder).
std::uint64_t data_uri_size(const std::string &uri) {
    const auto comma = uri.find(',');
    if (comma == std::string::npos) {
        return 0;
    }
    const std::uint64_t n = uri.size() - comma - 1;
    const std::string_view header(uri.data(), comma);
    if (header.size() >= 7 && header.substr(header.size() - 7) == ";base64") {
        std::uint64_t padding = 0;
        for (std::size_t i = uri.size(); i > comma + 1 && uri[i - 1] == '='; --i) {
            ++padding;
        }
        // Padding longer than its group ("data:;base64,==") holds nothing: never below zero.
        const std::uint64_t whole = n / 4 * 3;
        return whole - std::min<std::uint64_t>({padding, 2, whole});
    }
    return n;
}

bool is_uint(const nlohmann::json &j) {
    return j.is_number_unsigned() || (j.is_number_integer() && j.get<std::int64_t>() >= 0);
}

std::uint64_t get_u64(const nlohmann::json &o, const char *key, std::uint64_t fallback) {
    auto it = o.find(key);
    return it != o.end() && is_uint(*it) ? it->get<std::uint64_t>() : fallback;
}

// An EXT_meshopt_compression fallback buffer: its bytes exist only once its views decode.
bool is_meshopt_fallback(const nlohmann::json &buffer) {
    const auto e = buffer.find("extensions");
    if (e == buffer.end() || !e->is_object()) {
        return false;
    }
    const auto m = e->find("EXT_meshopt_compression");
    return m != e->end() && m->is_object() && m->value("fallback", nlohmann::json()) == true;
}

// Every extension the asset requires is one dot3 honours.
Status check_required_extensions(const nlohmann::json &root) {
    if (auto it = root.find("extensionsRequired"); it != root.end() && it->is_array()) {
        for (const auto &e : *it) {
            const std::string name = e.is_string() ? e.get<std::string>() : "?";
            const bool ok = supported_extension(name);
            if (!ok) {
                return Error{ErrorCode::unusable,
                             "extensionsRequired names '" + name + "', which dot3 cannot honour"};
            }
        }
    }
    return Ok{};
}

// Each buffer's byteLength, within the limit and within the data its uri (or the GLB's BIN
// chunk) holds, into buffer_sizes; all of them together within the budget.
Status check_buffers(const nlohmann::json &root, std::uint64_t bin_size, bool has_bin,
                     const FileMap &files, const LoadLimits &limits,
                     std::vector<std::uint64_t> &buffer_sizes) {
    if (auto it = root.find("buffers"); it != root.end()) {
        if (!it->is_array()) {
            return Error{ErrorCode::malformed, "buffers is not an array"};
        }
        for (std::size_t i = 0; i < it->size(); ++i) {
            const auto &b = (*it)[i];
            const std::string what = "buffers[" + std::to_string(i) + "]";
            if (!b.is_object() || !b.contains("byteLength") || !is_uint(b["byteLength"])) {
                return Error{ErrorCode::malformed,
                             what + ": byteLength is missing or not an unsigned integer"};
            }
            const std::uint64_t length = b["byteLength"].get<std::uint64_t>();
            if (length > limits.max_bytes) {
                return Error{ErrorCode::too_large, what + ": byteLength " + std::to_string(length) +
                                                       " is over the limit"};
            }
            std::uint64_t available = 0;
            if (auto u = b.find("uri"); u != b.end()) {
                if (!u->is_string()) {
                    return Error{ErrorCode::malformed, what + ".uri is not a string"};
                }
                auto key = check_uri(u->get<std::string>(), files, what);
                if (!key) {
                    return key.error();
                }
                available = key->empty() ? data_uri_size(u->get<std::string>())
                                         : files.find(*key)->second.size();
            } else if (i == 0 && has_bin) {
                available = bin_size;
            } else if (is_meshopt_fallback(b)) {
                available = length; // decoded into (zeroed, then filled by its views)
            } else {
                return Error{ErrorCode::malformed,
                             what + " has no uri and is not the GLB's BIN chunk"};
            }
            if (length > available) {
                return Error{ErrorCode::malformed, what + ": byteLength " + std::to_string(length) +
                                                       " is more than the " +
                                                       std::to_string(available) +
                                                       " bytes its data holds"};
            }
            buffer_sizes.push_back(length);
        }
        // tinygltf holds a copy of every buffer, even of one file that several buffers name.
        std::size_t total = 0;
        for (std::uint64_t b : buffer_sizes) {
            total = saturating_mul_add(1, total, std::size_t(b));
        }
        if (auto s = limits.budget.check_bytes(
                total, "the model's " + std::to_string(buffer_sizes.size()) + " buffers");
            !s) {
            return s;
        }
    }
    return Ok{};
}

// Each buffer view within its buffer, with a stride glTF allows.
Status check_buffer_views(const nlohmann::json &root,
                          const std::vector<std::uint64_t> &buffer_sizes) {
    if (auto it = root.find("bufferViews"); it != root.end()) {
        if (!it->is_array()) {
            return Error{ErrorCode::malformed, "bufferViews is not an array"};
        }
        for (std::size_t i = 0; i < it->size(); ++i) {
            const auto &v = (*it)[i];
            const std::string what = "bufferViews[" + std::to_string(i) + "]";
            if (!v.is_object() || !v.contains("buffer") || !is_uint(v["buffer"]) ||
                !v.contains("byteLength") || !is_uint(v["byteLength"])) {
                return Error{ErrorCode::malformed,
                             what + ": buffer and byteLength must be unsigned integers"};
            }
            const std::uint64_t buffer = v["buffer"].get<std::uint64_t>();
            if (buffer >= buffer_sizes.size()) {
                return Error{ErrorCode::unusable,
                             what + ": buffer " + std::to_string(buffer) + " does not exist"};
            }
            const std::uint64_t offset = get_u64(v, "byteOffset", 0),
                                length = v["byteLength"].get<std::uint64_t>();
            if (v.contains("byteOffset") && !is_uint(v["byteOffset"])) {
                return Error{ErrorCode::malformed,
                             what + ": byteOffset is not an unsigned integer"};
            }
            if (offset > buffer_sizes[buffer] || length > buffer_sizes[buffer] - offset) {
                return Error{ErrorCode::unusable,
                             what + ": bytes " + std::to_string(offset) + ".." +
                                 std::to_string(offset + length) + " lie outside buffers[" +
                                 std::to_string(buffer) + "] (" +
                                 std::to_string(buffer_sizes[buffer]) + " bytes)"};
            }
            if (auto s = v.find("byteStride"); s != v.end()) {
                if (!is_uint(*s) || s->get<std::uint64_t>() < 4 || s->get<std::uint64_t>() > 252 ||
                    s->get<std::uint64_t>() % 4 != 0) {
                    return Error{ErrorCode::unusable,
                                 what + ": byteStride must be a multiple of 4 from 4 to 252"};
                }
            }
        }
    }
    return Ok{};
}

// Each image's uri names a file given (or is a data URI), or its bufferView exists.
Status check_images(const nlohmann::json &root, const FileMap &files) {
    if (auto it = root.find("images"); it != root.end() && it->is_array()) {
        const std::size_t views = root.contains("bufferViews") ? root["bufferViews"].size() : 0;
        for (std::size_t i = 0; i < it->size(); ++i) {
            const auto &im = (*it)[i];
            const std::string what = "images[" + std::to_string(i) + "]";
            if (!im.is_object()) {
                return Error{ErrorCode::malformed, what + " is not an object"};
            }
            if (auto u = im.find("uri"); u != im.end()) {
                if (!u->is_string()) {
                    return Error{ErrorCode::malformed, what + ".uri is not a string"};
                }
                if (auto key = check_uri(u->get<std::string>(), files, what); !key) {
                    return key.error();
                }
            } else if (auto bv = im.find("bufferView"); bv != im.end()) {
                if (!is_uint(*bv) || bv->get<std::uint64_t>() >= views) {
                    return Error{ErrorCode::unusable, what + ": bufferView does not exist"};
                }
            }
        }
    }
    return Ok{};
}

// The checks tinygltf does not make, on the raw JSON, before tinygltf sees it.
Status prevalidate(const nlohmann::json &root, std::uint64_t bin_size, bool has_bin,
                   const FileMap &files, const LoadLimits &limits) {
    if (!root.is_object()) {
        return Error{ErrorCode::malformed, "the glTF JSON is not an object"};
    }
    if (auto s = check_required_extensions(root); !s) {
        return s;
    }
    std::vector<std::uint64_t> buffer_sizes;
    if (auto s = check_buffers(root, bin_size, has_bin, files, limits, buffer_sizes); !s) {
        return s;
    }
    if (auto s = check_buffer_views(root, buffer_sizes); !s) {
        return s;
    }
    return check_images(root, files);
}

// A fallback buffer without a uri gets one with this prefix (a scheme, which check_uri refuses
// from the file, so it names no supplied file): tinygltf reads it as that many zero bytes.
constexpr std::string_view kFallbackUri = "dot3-meshopt-fallback:";

struct Callbacks {
    const FileMap *files;
    std::map<int, std::vector<unsigned char>> *data_uri_images;
    std::map<std::string, std::size_t> fallbacks; // synthetic uri -> byteLength
};

// What tinygltf 2.7 would refuse in a compressed file, made parseable: every uri-less meshopt
// fallback buffer (but a GLB's first, which is its BIN chunk) gets a synthetic uri, and a Draco
// primitive's index accessor without a bufferView (the data is in the Draco stream) is taken out
// of the primitive, to be put back (draco_indices) once parsed. True when anything changed.
bool prepare_for_tinygltf(nlohmann::json &root, bool has_bin, Callbacks &callbacks,
                          std::vector<std::array<int, 3>> &draco_indices) {
    bool changed = false;
    if (auto meshes = root.find("meshes"); meshes != root.end() && meshes->is_array()) {
        const auto accessors = root.find("accessors");
        for (std::size_t mi = 0; mi < meshes->size(); ++mi) {
            auto &mesh = (*meshes)[mi];
            if (!mesh.is_object() || !mesh.contains("primitives") ||
                !mesh["primitives"].is_array()) {
                continue;
            }
            for (std::size_t pi = 0; pi < mesh["primitives"].size(); ++pi) {
                auto &p = mesh["primitives"][pi];
                if (!p.is_object() || !p.contains("indices") || !is_uint(p["indices"]) ||
                    !p.contains("extensions") || !p["extensions"].is_object() ||
                    !p["extensions"].contains("KHR_draco_mesh_compression") ||
                    accessors == root.end() || !accessors->is_array()) {
                    continue;
                }
                const std::uint64_t a = p["indices"].get<std::uint64_t>();
                if (a < accessors->size() && (*accessors)[a].is_object() &&
                    !(*accessors)[a].contains("bufferView")) {
                    draco_indices.push_back({int(mi), int(pi), int(a)});
                    p.erase("indices");
                    changed = true;
                }
            }
        }
    }
    if (auto it = root.find("buffers"); it != root.end() && it->is_array()) {
        for (std::size_t i = 0; i < it->size(); ++i) {
            auto &b = (*it)[i];
            if (b.contains("uri") || (i == 0 && has_bin) || !is_meshopt_fallback(b)) {
                continue;
            }
            const std::string uri = std::string(kFallbackUri) + std::to_string(i);
            b["uri"] = uri;
            callbacks.fallbacks[uri] = std::size_t(b["byteLength"].get<std::uint64_t>());
            changed = true;
        }
    }
    return changed;
}

const std::vector<std::uint8_t> *find_file(const std::string &path, void *user) {
    const auto *c = static_cast<Callbacks *>(user);
    std::string key = path;
    while (key.rfind("./", 0) == 0) {
        key = key.substr(2);
    }
    auto it = c->files->find(key);
    return it == c->files->end() ? nullptr : &it->second;
}

bool file_exists(const std::string &path, void *user) {
    return find_file(path, user) != nullptr ||
           static_cast<Callbacks *>(user)->fallbacks.count(path) != 0;
}
std::string expand_path(const std::string &path, void *) {
    return path;
}
bool read_whole_file(std::vector<unsigned char> *out, std::string *err, const std::string &path,
                     void *user) {
    if (auto fb = static_cast<Callbacks *>(user)->fallbacks.find(path);
        fb != static_cast<Callbacks *>(user)->fallbacks.end()) {
        out->assign(fb->second, 0);
        return true;
    }
    const auto *f = find_file(path, user);
    if (f == nullptr) {
        if (err) {
            *err += "file not supplied: " + path + "\n";
        }
        return false;
    }
    out->assign(f->begin(), f->end());
    return true;
}
bool write_whole_file(std::string *err, const std::string &, const std::vector<unsigned char> &,
                      void *) {
    if (err) {
        *err += "dot3 writes no files\n";
    }
    return false;
}

// Decoding happens later, with limits, by dot3. An image in a bufferView or a supplied file is
// referenced where it lies (LoadedModel::image_data); only a data: URI's bytes, which tinygltf
// decodes into a temporary, are kept.
bool keep_image(tinygltf::Image *image, const int index, std::string *, std::string *, int, int,
                const unsigned char *bytes, int size, void *user) {
    auto *c = static_cast<Callbacks *>(user);
    if (image->bufferView >= 0 || !image->uri.empty()) {
        return true;
    }
    if (bytes != nullptr && size > 0) {
        (*c->data_uri_images)[index].assign(bytes, bytes + size);
    }
    return true;
}

std::size_t component_size(int type) {
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
    }
}

double read_component(const unsigned char *p, int type, bool normalized) {
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
        const auto v = std::int8_t(p[0]);
        return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
        std::int16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        std::uint16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        std::uint32_t v;
        std::memcpy(&v, p, 4);
        return v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT: {
        std::int32_t v;
        std::memcpy(&v, p, 4);
        return v;
    }
    default: {
        float v;
        std::memcpy(&v, p, 4);
        return v;
    }
    }
}

// Checks that `count` elements of `element` bytes at `stride` from `offset` in bufferViews[view]
// lie inside the view and its buffer; returns a pointer to the first.
Result<const unsigned char *> view_range(const ModelData &data, int view, std::uint64_t offset,
                                         std::uint64_t count, std::uint64_t element,
                                         std::uint64_t stride, const std::string &what) {
    const tinygltf::Model &m = data.model;
    if (view < 0 || std::size_t(view) >= m.bufferViews.size()) {
        return Error{ErrorCode::unusable,
                     what + ": bufferView " + std::to_string(view) + " does not exist"};
    }
    const auto &v = m.bufferViews[std::size_t(view)];
    if (v.buffer < 0 || std::size_t(v.buffer) >= m.buffers.size()) {
        return Error{ErrorCode::unusable, what + ": its buffer does not exist"};
    }
    const auto b = data.buffer(v.buffer);
    const std::uint64_t view_offset = v.byteOffset, view_length = v.byteLength;
    if (view_offset > b.size() || view_length > b.size() - view_offset) {
        return Error{ErrorCode::unusable, what + ": its bufferView lies outside its buffer"};
    }
    if (count == 0) {
        return b.data() + view_offset;
    }
    // offset + (count - 1) * stride + element <= view length, without overflow.
    if (offset > view_length || element > view_length - offset ||
        (count - 1) > (view_length - offset - element) / std::max<std::uint64_t>(stride, 1)) {
        return Error{ErrorCode::unusable, what + ": " + std::to_string(count) +
                                              " elements from byte " + std::to_string(offset) +
                                              " (stride " + std::to_string(stride) +
                                              ") overrun bufferViews[" + std::to_string(view) +
                                              "] (" + std::to_string(view_length) + " bytes)"};
    }
    return b.data() + view_offset + offset;
}

// Buffer 0's byteLength when it is a GLB's BIN chunk that can be borrowed (no uri, not empty),
// else 0. prevalidate has checked it against the chunk.
std::uint64_t bin_buffer_length(const nlohmann::json &root) {
    const auto buffers = root.find("buffers");
    if (buffers == root.end() || !buffers->is_array() || buffers->empty() ||
        !(*buffers)[0].is_object() || (*buffers)[0].contains("uri")) {
        return 0;
    }
    return get_u64((*buffers)[0], "byteLength", 0);
}

// The JSON tinygltf parses when the BIN chunk is borrowed: buffer 0 is one byte (tinygltf copies
// what it is told), and each view an image in buffer 0 lies in starts at 0 (tinygltf hands the
// image loader a pointer at the view's offset, which must lie in that one byte); their real
// offsets go into `image_view_offsets`, to be put back once parsed.
void cut_bin_chunk(nlohmann::json &root,
                   std::vector<std::pair<std::size_t, std::uint64_t>> &image_view_offsets) {
    root["buffers"][0]["byteLength"] = 1;
    const auto images = root.find("images");
    const auto views = root.find("bufferViews");
    if (images == root.end() || !images->is_array() || views == root.end() || !views->is_array()) {
        return;
    }
    for (const auto &image : *images) {
        const auto bv = image.is_object() ? image.find("bufferView") : image.end();
        if (bv == image.end() || !is_uint(*bv) || bv->get<std::uint64_t>() >= views->size()) {
            continue;
        }
        auto &view = (*views)[std::size_t(bv->get<std::uint64_t>())];
        if (get_u64(view, "buffer", 1) != 0 || !view.contains("byteOffset")) {
            continue; // another buffer's (a copy), or already at 0
        }
        image_view_offsets.emplace_back(std::size_t(bv->get<std::uint64_t>()),
                                        get_u64(view, "byteOffset", 0));
        view.erase("byteOffset");
    }
}

// Buffer 0 is `bin` where it lies, tinygltf's one byte dropped and the image views' offsets put
// back; unless the model has compressed data, which decompress reads and writes in tinygltf's
// buffers: then buffer 0 is copied after all.
void borrow_bin_chunk(std::span<const std::uint8_t> bin,
                      const std::vector<std::pair<std::size_t, std::uint64_t>> &image_view_offsets,
                      LoadedModel &out) {
    tinygltf::Model &m = out.model;
    for (const auto &[view, offset] : image_view_offsets) {
        if (view < m.bufferViews.size()) {
            m.bufferViews[view].byteOffset = std::size_t(offset);
        }
    }
    bool compressed = false;
    for (const auto &v : m.bufferViews) {
        compressed = compressed || v.extensions.count("EXT_meshopt_compression") != 0;
    }
    for (const auto &mesh : m.meshes) {
        for (const auto &p : mesh.primitives) {
            compressed = compressed || p.extensions.count("KHR_draco_mesh_compression") != 0;
        }
    }
    if (m.buffers.empty()) {
        return;
    }
    if (compressed) {
        m.buffers[0].data.assign(bin.begin(), bin.end());
        return;
    }
    m.buffers[0].data = {};
    out.bin = bin;
}

} // namespace

Status load_model(std::span<const std::uint8_t> bytes, const FileMap &files,
                  const LoadLimits &limits, LoadedModel &out, bool borrow_bin) {
    if (bytes.size() > limits.max_bytes) {
        return Error{ErrorCode::too_large, "the model is " + std::to_string(bytes.size()) +
                                               " bytes, over the limit of " +
                                               std::to_string(limits.max_bytes)};
    }
    std::string_view json;
    std::uint64_t bin_size = 0, bin_start = 0;
    bool has_bin = false;
    if (bytes.size() >= 4 && le32(bytes.data()) == kGlbMagic) {
        out.binary = true;
        if (bytes.size() < 20) {
            return Error{ErrorCode::malformed,
                         "the GLB is truncated: no room for its header and JSON chunk"};
        }
        const std::uint32_t version = le32(bytes.data() + 4), length = le32(bytes.data() + 8);
        if (version != 2) {
            return Error{ErrorCode::unsupported_format,
                         "GLB version " + std::to_string(version) + " is not 2"};
        }
        if (length != bytes.size()) {
            return Error{ErrorCode::malformed, "the GLB header says " + std::to_string(length) +
                                                   " bytes but " + std::to_string(bytes.size()) +
                                                   " arrived"};
        }
        const std::uint64_t json_length = le32(bytes.data() + 12);
        if (le32(bytes.data() + 16) != kChunkJson || json_length > bytes.size() - 20) {
            return Error{ErrorCode::malformed,
                         "the GLB's first chunk is not a JSON chunk inside the file"};
        }
        json = std::string_view(reinterpret_cast<const char *>(bytes.data() + 20), json_length);
        const std::uint64_t next = 20 + ((json_length + 3) & ~std::uint64_t(3));
        if (next + 8 <= bytes.size()) {
            const std::uint64_t chunk = le32(bytes.data() + next);
            if (le32(bytes.data() + next + 4) == kChunkBin) {
                if (chunk > bytes.size() - next - 8) {
                    return Error{ErrorCode::malformed,
                                 "the GLB's BIN chunk runs past the end of the file"};
                }
                has_bin = true;
                bin_size = chunk;
                bin_start = next + 8;
            }
        }
    } else {
        json = std::string_view(reinterpret_cast<const char *>(bytes.data()), bytes.size());
    }
    if (auto s = check_json_shape(json, limits); !s) {
        return s;
    }
    nlohmann::json root = nlohmann::json::parse(json, nullptr, false);
    if (root.is_discarded()) {
        return Error{ErrorCode::malformed, "the glTF JSON does not parse"};
    }
    if (auto s = prevalidate(root, bin_size, has_bin, files, limits); !s) {
        return s;
    }

    tinygltf::TinyGLTF loader;
    out.files = &files;
    Callbacks callbacks{&files, &out.data_uri_images, {}};
    // Meshopt fallback buffers without a uri: the JSON tinygltf parses names them. A borrowed BIN
    // chunk: tinygltf parses a one-byte buffer 0 (see cut_bin_chunk). Either way a GLB is rebuilt
    // around the new JSON chunk, with its BIN chunk copied or cut off.
    std::string rewritten;
    std::vector<std::uint8_t> rebuilt;
    std::vector<std::array<int, 3>> draco_indices;
    std::vector<std::pair<std::size_t, std::uint64_t>> image_view_offsets;
    const std::uint64_t bin_length = borrow_bin && has_bin ? bin_buffer_length(root) : 0;
    const bool borrowed = bin_length > 0;
    if (borrowed) {
        cut_bin_chunk(root, image_view_offsets);
    }
    if (prepare_for_tinygltf(root, has_bin, callbacks, draco_indices) || borrowed) {
        rewritten = root.dump();
        if (out.binary) {
            rewritten.resize((rewritten.size() + 3) / 4 * 4, ' ');
            const std::uint64_t old_next = 20 + ((json.size() + 3) & ~std::uint64_t(3));
            // What tinygltf reads of a borrowed BIN chunk: one byte of a 4-byte chunk.
            static constexpr std::uint8_t kCutBin[12] = {4, 0, 0, 0, 'B', 'I', 'N', 0};
            const std::span<const std::uint8_t> tail = borrowed
                                                           ? std::span<const std::uint8_t>(kCutBin)
                                                           : bytes.subspan(std::size_t(old_next));
            rebuilt.resize(20 + rewritten.size() + tail.size());
            const auto put32 = [&](std::size_t at, std::uint64_t v) {
                for (int k = 0; k < 4; ++k) {
                    rebuilt[at + std::size_t(k)] = std::uint8_t(v >> (8 * k));
                }
            };
            put32(0, kGlbMagic);
            put32(4, 2);
            put32(8, rebuilt.size());
            put32(12, rewritten.size());
            put32(16, kChunkJson);
            std::memcpy(rebuilt.data() + 20, rewritten.data(), rewritten.size());
            std::memcpy(rebuilt.data() + 20 + rewritten.size(), tail.data(), tail.size());
        }
        json = rewritten;
    }
    const std::span<const std::uint8_t> parsed =
        rebuilt.empty() ? bytes : std::span<const std::uint8_t>(rebuilt);
    tinygltf::FsCallbacks fs{&file_exists, &expand_path, &read_whole_file, &write_whole_file,
                             &callbacks};
    loader.SetFsCallbacks(fs);
    loader.SetImageLoader(&keep_image, &callbacks);
    std::string err, warn;
    const bool ok = out.binary
                        ? loader.LoadBinaryFromMemory(&out.model, &err, &warn, parsed.data(),
                                                      static_cast<unsigned int>(parsed.size()), "")
                        : loader.LoadASCIIFromString(&out.model, &err, &warn, json.data(),
                                                     static_cast<unsigned int>(json.size()), "");
    if (!ok) {
        while (!err.empty() && err.back() == '\n') {
            err.pop_back();
        }
        return Error{ErrorCode::malformed, "the glTF is invalid: " + err};
    }
    for (auto &b : out.model.buffers) {
        if (b.uri.rfind(kFallbackUri, 0) == 0) {
            b.uri.clear();
        }
    }
    for (const auto &[mesh, primitive, accessor] : draco_indices) {
        // Recorded from the raw JSON: tinygltf may have parsed fewer meshes or primitives.
        if (mesh < 0 || std::size_t(mesh) >= out.model.meshes.size() || primitive < 0 ||
            std::size_t(primitive) >= out.model.meshes[std::size_t(mesh)].primitives.size()) {
            return Error{ErrorCode::malformed,
                         "the glTF is invalid: meshes[" + std::to_string(mesh) + "].primitives[" +
                             std::to_string(primitive) + "] (a Draco primitive) did not parse"};
        }
        out.model.meshes[std::size_t(mesh)].primitives[std::size_t(primitive)].indices = accessor;
    }
    if (borrowed) {
        borrow_bin_chunk(bytes.subspan(std::size_t(bin_start), std::size_t(bin_length)),
                         image_view_offsets, out);
    }
    return decompress(out.model, limits, &out.decoded);
}

Result<std::vector<float>> read_floats(const ModelData &data, int index, int components,
                                       const LoadLimits &limits, const std::string &what,
                                       Nonfinite nonfinite) {
    const tinygltf::Model &m = data.model;
    const std::string name = "accessors[" + std::to_string(index) + "] (" + what + ")";
    if (index < 0 || std::size_t(index) >= m.accessors.size()) {
        return Error{ErrorCode::unusable,
                     what + ": accessor " + std::to_string(index) + " does not exist"};
    }
    const auto &a = m.accessors[std::size_t(index)];
    const int n = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
    if (n != components) {
        return Error{ErrorCode::unusable, name + ": has " + std::to_string(n) + " components, " +
                                              std::to_string(components) + " expected"};
    }
    const std::size_t csize = component_size(a.componentType);
    if (csize == 0) {
        return Error{ErrorCode::unusable,
                     name + ": unknown componentType " + std::to_string(a.componentType)};
    }
    if (a.count > limits.max_vertices) {
        return Error{ErrorCode::too_large, name + ": count " + std::to_string(a.count) +
                                               " is over the limit of " +
                                               std::to_string(limits.max_vertices)};
    }
    std::vector<float> out(a.count * std::size_t(components), 0.0f);
    const std::uint64_t element = csize * std::uint64_t(components);
    if (a.bufferView >= 0) {
        if (std::size_t(a.bufferView) >= m.bufferViews.size()) {
            return Error{ErrorCode::unusable, name + ": bufferView does not exist"};
        }
        const auto &v = m.bufferViews[std::size_t(a.bufferView)];
        const std::uint64_t stride = v.byteStride > 0 ? std::uint64_t(v.byteStride) : element;
        if (stride < element) {
            return Error{ErrorCode::unusable, name + ": byteStride " + std::to_string(stride) +
                                                  " is less than an element"};
        }
        auto base = view_range(data, a.bufferView, a.byteOffset, a.count, element, stride, name);
        if (!base) {
            return base.error();
        }
        for (std::size_t i = 0; i < a.count; ++i) {
            const unsigned char *p = *base + i * stride;
            for (int c = 0; c < components; ++c) {
                out[i * std::size_t(components) + std::size_t(c)] = float(
                    read_component(p + std::size_t(c) * csize, a.componentType, a.normalized));
            }
        }
    }
    if (a.sparse.isSparse) {
        const auto &sp = a.sparse;
        if (sp.count < 0 || std::size_t(sp.count) > a.count) {
            return Error{ErrorCode::unusable, name + ": sparse count is more than the accessor's"};
        }
        const std::size_t isize = component_size(sp.indices.componentType);
        if (isize == 0 || sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
            return Error{ErrorCode::unusable, name + ": sparse indices have a bad componentType"};
        }
        auto ib = view_range(data, sp.indices.bufferView, std::uint64_t(sp.indices.byteOffset),
                             std::uint64_t(sp.count), isize, isize, name + " sparse indices");
        if (!ib) {
            return ib.error();
        }
        auto vb = view_range(data, sp.values.bufferView, std::uint64_t(sp.values.byteOffset),
                             std::uint64_t(sp.count), element, element, name + " sparse values");
        if (!vb) {
            return vb.error();
        }
        for (int i = 0; i < sp.count; ++i) {
            const auto at = std::uint64_t(
                read_component(*ib + std::size_t(i) * isize, sp.indices.componentType, false));
            if (at >= a.count) {
                return Error{ErrorCode::unusable,
                             name + ": sparse index " + std::to_string(at) + " is out of range"};
            }
            for (int c = 0; c < components; ++c) {
                out[at * std::size_t(components) + std::size_t(c)] =
                    float(read_component(*vb + std::size_t(i) * element + std::size_t(c) * csize,
                                         a.componentType, a.normalized));
            }
        }
    }
    for (std::size_t i = 0; nonfinite == Nonfinite::error && i < out.size(); ++i) {
        if (!std::isfinite(out[i])) {
            return Error{ErrorCode::unusable, "nonfinite: " + name + " element " +
                                                  std::to_string(i / std::size_t(components)) +
                                                  " is NaN or infinite"};
        }
    }
    return out;
}

namespace {

// The bytes of `count` tightly packed elements of `element` bytes that `a` names, when they lie
// inside its view and buffer and start 4-byte aligned; null otherwise.
const unsigned char *packed_bytes(const ModelData &data, const tinygltf::Accessor &a,
                                  std::uint64_t element) {
    const tinygltf::Model &m = data.model;
    if (a.bufferView < 0 || std::size_t(a.bufferView) >= m.bufferViews.size() ||
        a.sparse.isSparse || a.count == 0) {
        return nullptr;
    }
    const auto &v = m.bufferViews[std::size_t(a.bufferView)];
    if (v.byteStride != 0 && std::uint64_t(v.byteStride) != element) {
        return nullptr;
    }
    auto base = view_range(data, a.bufferView, a.byteOffset, a.count, element, element, "");
    if (!base || reinterpret_cast<std::uintptr_t>(*base) % 4 != 0) {
        return nullptr;
    }
    return *base;
}

} // namespace

std::span<const float> packed_floats(const ModelData &data, int index, int components,
                                     const LoadLimits &limits) {
    const tinygltf::Model &m = data.model;
    if (index < 0 || std::size_t(index) >= m.accessors.size()) {
        return {};
    }
    const auto &a = m.accessors[std::size_t(index)];
    if (a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || a.normalized ||
        tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type)) != components ||
        a.count > limits.max_vertices) {
        return {};
    }
    const unsigned char *bytes = packed_bytes(data, a, 4 * std::uint64_t(components));
    if (bytes == nullptr) {
        return {};
    }
    const std::span<const float> out(reinterpret_cast<const float *>(bytes),
                                     a.count * std::size_t(components));
    for (const float f : out) {
        if (!std::isfinite(f)) {
            return {};
        }
    }
    return out;
}

std::span<const std::uint32_t> packed_triangles(const ModelData &data, const tinygltf::Primitive &p,
                                                std::size_t vertex_count,
                                                const LoadLimits &limits) {
    const tinygltf::Model &m = data.model;
    if ((p.mode != TINYGLTF_MODE_TRIANGLES && p.mode != -1) || p.indices < 0 ||
        std::size_t(p.indices) >= m.accessors.size()) {
        return {};
    }
    const auto &a = m.accessors[std::size_t(p.indices)];
    if (a.type != TINYGLTF_TYPE_SCALAR || a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT ||
        a.count > limits.max_indices) {
        return {};
    }
    const unsigned char *bytes = packed_bytes(data, a, 4);
    if (bytes == nullptr) {
        return {};
    }
    const std::span<const std::uint32_t> all(reinterpret_cast<const std::uint32_t *>(bytes),
                                             a.count);
    for (const std::uint32_t i : all) {
        if (i >= vertex_count) {
            return {};
        }
    }
    return all.first(a.count / 3 * 3);
}

Result<std::vector<std::uint32_t>>
read_indices(const ModelData &data, int index, std::size_t vertex_count, const LoadLimits &limits) {
    const tinygltf::Model &m = data.model;
    const std::string name = "accessors[" + std::to_string(index) + "] (indices)";
    if (index < 0 || std::size_t(index) >= m.accessors.size()) {
        return Error{ErrorCode::unusable,
                     "indices: accessor " + std::to_string(index) + " does not exist"};
    }
    const auto &a = m.accessors[std::size_t(index)];
    if (a.type != TINYGLTF_TYPE_SCALAR ||
        (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
         a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
         a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
        return Error{ErrorCode::unusable,
                     name + ": indices must be unsigned byte, short or int scalars"};
    }
    if (a.count > limits.max_indices) {
        return Error{ErrorCode::too_large, name + ": count " + std::to_string(a.count) +
                                               " is over the limit of " +
                                               std::to_string(limits.max_indices)};
    }
    LoadLimits wide = limits;
    wide.max_vertices = limits.max_indices;
    // Read through the float path would lose precision past 2^24: read integers directly.
    const std::size_t csize = component_size(a.componentType);
    std::vector<std::uint32_t> out(a.count, 0);
    if (a.bufferView >= 0) {
        if (std::size_t(a.bufferView) >= m.bufferViews.size()) {
            return Error{ErrorCode::unusable, name + ": bufferView does not exist"};
        }
        const auto &v = m.bufferViews[std::size_t(a.bufferView)];
        const std::uint64_t stride = v.byteStride > 0 ? std::uint64_t(v.byteStride) : csize;
        auto base = view_range(data, a.bufferView, a.byteOffset, a.count, csize, stride, name);
        if (!base) {
            return base.error();
        }
        for (std::size_t i = 0; i < a.count; ++i) {
            out[i] = std::uint32_t(read_component(*base + i * stride, a.componentType, false));
        }
    }
    if (a.sparse.isSparse) {
        auto dense = read_floats(data, index, 1, wide, "indices");
        if (!dense) {
            return dense.error();
        }
        for (std::size_t i = 0; i < out.size(); ++i) {
            out[i] = std::uint32_t((*dense)[i]);
        }
    }
    for (std::size_t i = 0; i < out.size(); ++i) {
        if (out[i] >= vertex_count) {
            return Error{ErrorCode::unusable, "index_out_of_range: " + name + " element " +
                                                  std::to_string(i) + " is " +
                                                  std::to_string(out[i]) + " but there are " +
                                                  std::to_string(vertex_count) + " vertices"};
        }
    }
    return out;
}

bool to_triangles(int mode, std::vector<std::uint32_t> &idx) {
    if (mode == TINYGLTF_MODE_TRIANGLES || mode == -1) {
        idx.resize(idx.size() / 3 * 3);
        return true;
    }
    std::vector<std::uint32_t> out;
    if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        for (std::size_t i = 2; i < idx.size(); ++i) {
            // Every other triangle of a strip is wound the other way: swap to keep them all CCW.
            if (i % 2 == 0) {
                out.insert(out.end(), {idx[i - 2], idx[i - 1], idx[i]});
            } else {
                out.insert(out.end(), {idx[i - 1], idx[i - 2], idx[i]});
            }
        }
    } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
        for (std::size_t i = 2; i < idx.size(); ++i) {
            out.insert(out.end(), {idx[0], idx[i - 1], idx[i]});
        }
    } else {
        return false;
    }
    idx = std::move(out);
    return true;
}

Result<std::vector<std::uint32_t>> read_triangles(const ModelData &model,
                                                  const tinygltf::Primitive &p,
                                                  std::size_t vertex_count,
                                                  const LoadLimits &limits) {
    std::vector<std::uint32_t> indices;
    if (p.indices >= 0) {
        auto r = read_indices(model, p.indices, vertex_count, limits);
        if (!r) {
            return r.error();
        }
        indices = std::move(r.value());
    } else {
        indices.resize(vertex_count);
        for (std::size_t i = 0; i < vertex_count; ++i) {
            indices[i] = std::uint32_t(i);
        }
    }
    to_triangles(p.mode, indices);
    return indices;
}

std::span<const unsigned char> ModelData::buffer(int index) const {
    if (index < 0 || std::size_t(index) >= model.buffers.size()) {
        return {};
    }
    if (index == 0 && !borrowed_bin.empty()) {
        return borrowed_bin;
    }
    return model.buffers[std::size_t(index)].data;
}

std::span<const unsigned char> LoadedModel::image_data(int index) const {
    if (index < 0 || std::size_t(index) >= model.images.size()) {
        return {};
    }
    const tinygltf::Image &image = model.images[std::size_t(index)];
    if (image.bufferView >= 0) {
        if (std::size_t(image.bufferView) >= model.bufferViews.size()) {
            return {};
        }
        const auto &v = model.bufferViews[std::size_t(image.bufferView)];
        if (v.buffer < 0 || std::size_t(v.buffer) >= model.buffers.size()) {
            return {};
        }
        const auto data = ModelData(*this).buffer(v.buffer);
        if (v.byteOffset > data.size() || v.byteLength > data.size() - v.byteOffset) {
            return {};
        }
        return {data.data() + v.byteOffset, v.byteLength};
    }
    if (!image.uri.empty()) {
        auto name = percent_decode(image.uri);
        if (!name || files == nullptr) {
            return {};
        }
        std::string_view key = *name;
        while (key.substr(0, 2) == "./") {
            key.remove_prefix(2);
        }
        auto it = files->find(key);
        return it == files->end() ? std::span<const unsigned char>()
                                  : std::span<const unsigned char>(it->second);
    }
    auto it = data_uri_images.find(index);
    return it == data_uri_images.end() ? std::span<const unsigned char>()
                                       : std::span<const unsigned char>(it->second);
}

std::size_t declared_count(const tinygltf::Model &m, int accessor) {
    return accessor >= 0 && std::size_t(accessor) < m.accessors.size()
               ? m.accessors[std::size_t(accessor)].count
               : 0;
}

std::size_t declared_floats(const tinygltf::Model &m, int accessor) {
    if (accessor < 0 || std::size_t(accessor) >= m.accessors.size()) {
        return 0;
    }
    const auto &a = m.accessors[std::size_t(accessor)];
    const int n = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
    return saturating_mul_add(a.count, std::size_t(std::max(n, 0)));
}

std::size_t texture_bytes(std::size_t width, std::size_t height) {
    // RGBA pixels, a mip chain of a third more, and the GPU's copy of both.
    const std::size_t pixels = saturating_mul_add(width, height);
    return saturating_mul_add(pixels, 4 * 8 / 3);
}

namespace {

// Bytes one instance of a triangle primitive holds: its attributes and targets as floats, its
// indices, then the prepared interleaved copy (16 floats a vertex, plus skin and morph data) and
// the GPU's copy of that. Without NORMAL, flat normals give every triangle its own 3 vertices.
std::size_t primitive_bytes(const tinygltf::Model &m, const tinygltf::Primitive &p) {
    auto pos = p.attributes.find("POSITION");
    if (pos == p.attributes.end() ||
        (p.mode != -1 && p.mode != TINYGLTF_MODE_TRIANGLES &&
         p.mode != TINYGLTF_MODE_TRIANGLE_STRIP && p.mode != TINYGLTF_MODE_TRIANGLE_FAN)) {
        return 0;
    }
    const std::size_t vertices = declared_count(m, pos->second);
    const std::size_t index_count = p.indices >= 0 ? declared_count(m, p.indices) : vertices;
    const std::size_t triangles =
        p.mode == TINYGLTF_MODE_TRIANGLE_STRIP || p.mode == TINYGLTF_MODE_TRIANGLE_FAN
            ? (index_count > 2 ? index_count - 2 : 0)
            : index_count / 3;
    std::size_t floats = 0;
    for (const auto &[name, accessor] : p.attributes) {
        floats = saturating_mul_add(1, floats, declared_floats(m, accessor));
    }
    for (const auto &target : p.targets) {
        for (const auto &[name, accessor] : target) {
            floats = saturating_mul_add(1, floats, declared_floats(m, accessor));
        }
    }
    const bool skinned = p.attributes.count("JOINTS_0") != 0;
    const std::size_t corners = saturating_mul_add(triangles, 3);
    // A mesh that splits more than estimated is caught once its geometry exists, before it is
    // uploaded (check_render_budget).
    const std::size_t prepared_vertices = basis_detail::estimated_basis_vertices(
        vertices, corners, p.attributes.count("NORMAL") != 0);
    const std::size_t per_vertex = 16 * 4 + (skinned ? 8 * 4 : 0) + p.targets.size() * 12 * 4;
    const std::size_t scene =
        saturating_mul_add(floats, 4, saturating_mul_add(index_count + corners, 4));
    const std::size_t prepared = saturating_mul_add(prepared_vertices, per_vertex,
                                                    saturating_mul_add(corners, 4, triangles));
    return saturating_mul_add(prepared, 2, scene);
}

// A node's copies of its mesh: EXT_mesh_gpu_instancing's declared count (its largest attribute
// accessor's), else 1.
std::size_t gpu_instances(const tinygltf::Model &m, const tinygltf::Node &node) {
    auto e = node.extensions.find("EXT_mesh_gpu_instancing");
    if (e == node.extensions.end() || !e->second.Has("attributes") ||
        !e->second.Get("attributes").IsObject()) {
        return 1;
    }
    std::size_t most = 0;
    bool any = false;
    for (const char *name : {"TRANSLATION", "ROTATION", "SCALE"}) {
        const auto &attributes = e->second.Get("attributes");
        if (attributes.Has(name) && attributes.Get(name).IsInt()) {
            most = std::max(most, declared_count(m, attributes.Get(name).GetNumberAsInt()));
            any = true;
        }
    }
    return any ? most : 1;
}

} // namespace

Status check_model_budget(const LoadedModel &loaded, const LoadLimits &limits) {
    const tinygltf::Model &m = loaded.model;
    // Instances of each mesh: the node forest walked as the loader walks it (a node reached
    // twice is counted once; the loader refuses such a graph).
    std::vector<std::size_t> instances(m.meshes.size(), 0);
    std::vector<int> stack;
    const int scene = m.defaultScene >= 0 ? m.defaultScene : 0;
    if (std::size_t(scene) < m.scenes.size()) {
        stack = m.scenes[std::size_t(scene)].nodes;
    } else {
        for (std::size_t i = 0; i < m.nodes.size(); ++i) {
            stack.push_back(int(i));
        }
    }
    std::vector<std::uint8_t> seen(m.nodes.size(), 0);
    while (!stack.empty()) {
        const int n = stack.back();
        stack.pop_back();
        if (n < 0 || std::size_t(n) >= m.nodes.size() || seen[std::size_t(n)]) {
            continue;
        }
        seen[std::size_t(n)] = 1;
        const auto &node = m.nodes[std::size_t(n)];
        if (node.mesh >= 0 && std::size_t(node.mesh) < m.meshes.size()) {
            instances[std::size_t(node.mesh)] =
                saturating_mul_add(1, instances[std::size_t(node.mesh)], gpu_instances(m, node));
        }
        stack.insert(stack.end(), node.children.begin(), node.children.end());
    }
    std::size_t geometry = 0, most = 0;
    int largest = -1;
    for (std::size_t mi = 0; mi < m.meshes.size(); ++mi) {
        std::size_t mesh = 0;
        for (const auto &p : m.meshes[mi].primitives) {
            mesh = saturating_mul_add(1, mesh, primitive_bytes(m, p));
        }
        const std::size_t all = saturating_mul_add(mesh, instances[mi]);
        geometry = saturating_mul_add(1, geometry, all);
        if (all >= most) {
            most = all;
            largest = int(mi);
        }
    }
    // Each distinct image a texture uses, once, whatever the number of textures naming it.
    std::size_t images = 0;
    std::vector<const unsigned char *> counted;
    for (const auto &t : m.textures) {
        const int source = texture_image(t);
        const auto bytes = loaded.image_data(source);
        if (bytes.empty() ||
            std::find(counted.begin(), counted.end(), bytes.data()) != counted.end()) {
            continue; // no data: the loader names it; or already counted
        }
        counted.push_back(bytes.data());
        auto size = read_image_size(bytes, limits.image);
        if (!size) {
            return Error{size.error().code,
                         "images[" + std::to_string(source) + "]: " + size.error().message};
        }
        images = saturating_mul_add(
            1, images, texture_bytes(std::size_t(size->width), std::size_t(size->height)));
    }
    std::size_t buffers = 0;
    for (std::size_t b = 0; b < m.buffers.size(); ++b) {
        buffers = saturating_mul_add(1, buffers, ModelData(loaded).buffer(int(b)).size());
    }
    const std::size_t total =
        saturating_mul_add(1, saturating_mul_add(1, geometry, images), buffers);
    if (total <= limits.budget.max_bytes) {
        return Ok{};
    }
    std::string what = "the model (geometry " + std::to_string(geometry) + " bytes";
    if (largest >= 0) {
        what += ", most in meshes[" + std::to_string(largest) + "] x " +
                std::to_string(instances[std::size_t(largest)]) + " instances";
    }
    what += "; images " + std::to_string(images) + " bytes; buffers " + std::to_string(buffers) +
            " bytes)";
    return limits.budget.check_bytes(total, what);
}

} // namespace dot3::gltf
