// Compressed glTF decoded into plain glTF, in place, right after tinygltf has parsed it: meshopt
// buffer views (EXT_meshopt_compression, libmeshoptimizer) into the bytes their view names, Draco
// primitives (KHR_draco_mesh_compression, libdraco) into a new buffer their accessors then point
// at. Every range and count is checked against what the file declares before the decoders run and
// again after; what follows (the scene loader, the tangents writer) reads ordinary accessors.

#include "input/gltf_model.hpp"

#include <draco/compression/decode.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace dot3::gltf {

namespace {

const tinygltf::Value *find_extension(const tinygltf::ExtensionMap &m, const char *name) {
    auto it = m.find(name);
    return it != m.end() && it->second.IsObject() ? &it->second : nullptr;
}

// An unsigned integer member of `o` (tinygltf keeps large integers as doubles); `fallback` when
// absent; nullopt-like false in `ok` when present but not an unsigned integer.
std::uint64_t member_u64(const tinygltf::Value &o, const char *key, std::uint64_t fallback,
                         bool &ok) {
    if (!o.Has(key)) {
        return fallback;
    }
    const auto &v = o.Get(key);
    if (v.IsInt() && v.GetNumberAsInt() >= 0) {
        return std::uint64_t(v.GetNumberAsInt());
    }
    if (v.IsReal()) {
        const double d = v.GetNumberAsDouble();
        if (d >= 0 && d < 9007199254740992.0 && std::floor(d) == d) {
            return std::uint64_t(d);
        }
    }
    ok = false;
    return 0;
}

std::string member_string(const tinygltf::Value &o, const char *key, const char *fallback) {
    if (!o.Has(key) || !o.Get(key).IsString()) {
        return fallback;
    }
    return o.Get(key).Get<std::string>();
}

void erase_extension_name(std::vector<std::string> &names, const char *name) {
    names.erase(std::remove(names.begin(), names.end(), name), names.end());
}

Error bad(const std::string &where, const std::string &why) {
    return Error{ErrorCode::unusable, where + ": " + why};
}

// One EXT_meshopt_compression view: its compressed bytes decoded (and unfiltered) into the bytes
// the view itself names, in its own buffer (a fallback buffer, allocated zeroed, or real data).
Status decode_meshopt_view(tinygltf::Model &m, std::size_t vi, const tinygltf::Value &e) {
    const std::string where = "bufferViews[" + std::to_string(vi) + "] EXT_meshopt_compression";
    bool ok = true;
    const std::uint64_t buffer = member_u64(e, "buffer", std::uint64_t(-1), ok),
                        offset = member_u64(e, "byteOffset", 0, ok),
                        length = member_u64(e, "byteLength", std::uint64_t(-1), ok),
                        stride = member_u64(e, "byteStride", 0, ok),
                        count = member_u64(e, "count", std::uint64_t(-1), ok);
    if (!ok || buffer == std::uint64_t(-1) || length == std::uint64_t(-1) ||
        count == std::uint64_t(-1) || stride == 0) {
        return bad(where, "buffer, byteLength, byteStride and count must be unsigned integers");
    }
    const std::string mode = member_string(e, "mode", ""),
                      filter = member_string(e, "filter", "NONE");
    if (buffer >= m.buffers.size()) {
        return bad(where, "buffer " + std::to_string(buffer) + " does not exist");
    }
    const auto &src_data = m.buffers[std::size_t(buffer)].data;
    if (offset > src_data.size() || length > src_data.size() - offset) {
        return bad(where, "the compressed bytes " + std::to_string(offset) + ".." +
                              std::to_string(offset + length) + " lie outside buffers[" +
                              std::to_string(buffer) + "] (" + std::to_string(src_data.size()) +
                              " bytes)");
    }
    if (mode == "ATTRIBUTES") {
        if (stride % 4 != 0 || stride > 256) {
            return bad(where, "ATTRIBUTES need a byteStride that is a multiple of 4 up to 256");
        }
    } else if (mode == "TRIANGLES" || mode == "INDICES") {
        if (stride != 2 && stride != 4) {
            return bad(where, mode + " need a byteStride of 2 or 4");
        }
        if (mode == "TRIANGLES" && count % 3 != 0) {
            return bad(where, "TRIANGLES need a count that is a multiple of 3");
        }
    } else {
        return bad(where, "mode '" + mode + "' is not ATTRIBUTES, TRIANGLES or INDICES");
    }
    const bool filter_ok =
        filter == "NONE" || (mode == "ATTRIBUTES" &&
                             ((filter == "OCTAHEDRAL" && (stride == 4 || stride == 8)) ||
                              (filter == "QUATERNION" && stride == 8) || filter == "EXPONENTIAL"));
    if (!filter_ok) {
        return bad(where, "filter '" + filter + "' does not fit mode " + mode + " and byteStride " +
                              std::to_string(stride));
    }
    auto &view = m.bufferViews[vi];
    if (view.buffer < 0 || std::size_t(view.buffer) >= m.buffers.size()) {
        return bad(where, "the view's buffer does not exist");
    }
    auto &dst_data = m.buffers[std::size_t(view.buffer)].data;
    // The decoded size is the one the file declared (count x byteStride), and must fit the view.
    if (count > view.byteLength / stride || view.byteOffset > dst_data.size() ||
        view.byteLength > dst_data.size() - view.byteOffset) {
        return bad(where, std::to_string(count) + " elements of " + std::to_string(stride) +
                              " bytes do not fit the view's " + std::to_string(view.byteLength) +
                              " bytes");
    }
    const std::size_t n = std::size_t(count), size = std::size_t(stride);
    std::vector<unsigned char> decoded(n * size);
    const unsigned char *src = src_data.data() + offset;
    int rc = 0;
    if (mode == "ATTRIBUTES") {
        rc = meshopt_decodeVertexBuffer(decoded.data(), n, size, src, std::size_t(length));
    } else if (mode == "TRIANGLES") {
        rc = meshopt_decodeIndexBuffer(decoded.data(), n, size, src, std::size_t(length));
    } else {
        rc = meshopt_decodeIndexSequence(decoded.data(), n, size, src, std::size_t(length));
    }
    if (rc != 0) {
        return bad(where, "the " + mode +
                              " stream does not decode (truncated or corrupt: meshopt " + "error " +
                              std::to_string(rc) + ")");
    }
    if (filter == "OCTAHEDRAL") {
        meshopt_decodeFilterOct(decoded.data(), n, size);
    } else if (filter == "QUATERNION") {
        meshopt_decodeFilterQuat(decoded.data(), n, size);
    } else if (filter == "EXPONENTIAL") {
        meshopt_decodeFilterExp(decoded.data(), n, size);
    }
    std::copy(decoded.begin(), decoded.end(), dst_data.begin() + std::ptrdiff_t(view.byteOffset));
    view.extensions.erase("EXT_meshopt_compression");
    return Ok{};
}

std::size_t component_bytes(int type) {
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
    }
}

// One point's attribute value as `components` values of the accessor's component type.
bool convert_point(const draco::PointAttribute &att, draco::AttributeValueIndex at, int type,
                   int components, unsigned char *out) {
    const auto c = std::int8_t(components);
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
        return att.ConvertValue<std::int8_t>(at, c, reinterpret_cast<std::int8_t *>(out));
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return att.ConvertValue<std::uint8_t>(at, c, out);
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
        std::int16_t v[4] = {};
        const bool ok = att.ConvertValue<std::int16_t>(at, c, v);
        std::memcpy(out, v, std::size_t(components) * 2);
        return ok;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        std::uint16_t v[4] = {};
        const bool ok = att.ConvertValue<std::uint16_t>(at, c, v);
        std::memcpy(out, v, std::size_t(components) * 2);
        return ok;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        std::uint32_t v[4] = {};
        const bool ok = att.ConvertValue<std::uint32_t>(at, c, v);
        std::memcpy(out, v, std::size_t(components) * 4);
        return ok;
    }
    default: {
        float v[4] = {};
        const bool ok = att.ConvertValue<float>(at, c, v);
        std::memcpy(out, v, std::size_t(components) * 4);
        return ok;
    }
    }
}

// A new tightly packed view of `bytes` at the end of `data` (4-byte aligned), in buffer `buffer`.
int append_view(tinygltf::Model &m, std::vector<unsigned char> &data, int buffer,
                std::size_t bytes) {
    data.resize((data.size() + 3) / 4 * 4);
    tinygltf::BufferView v;
    v.buffer = buffer;
    v.byteOffset = data.size();
    v.byteLength = bytes;
    data.resize(data.size() + bytes);
    m.bufferViews.push_back(v);
    return int(m.bufferViews.size() - 1);
}

// A Draco stream's face count (and, for sequential encoding, point count) read from its header
// without decoding, so that a stream claiming more than the file declares is refused before
// libdraco allocates for it. False when the header is not one this reads (older than 2.2, or with
// metadata first): libdraco's own checks and the counts after decoding then stand alone.
bool peek_draco_counts(const unsigned char *p, std::size_t n, std::uint64_t &faces,
                       std::uint64_t &points, bool &has_points) {
    if (n < 11 || std::memcmp(p, "DRACO", 5) != 0) {
        return false;
    }
    const int major = p[5], minor = p[6], type = p[7], method = p[8];
    const unsigned flags = unsigned(p[9]) | unsigned(p[10]) << 8;
    if (major * 100 + minor < 202 || type != 1 || (flags & 0x8000) != 0 || method > 1) {
        return false;
    }
    std::size_t at = 11;
    const auto varint = [&](std::uint64_t &v) {
        v = 0;
        for (int shift = 0; shift < 64 && at < n; shift += 7) {
            const unsigned char b = p[at++];
            v |= std::uint64_t(b & 0x7f) << shift;
            if ((b & 0x80) == 0) {
                return true;
            }
        }
        return false;
    };
    if (method == 0) { // sequential: faces, points
        has_points = true;
        return varint(faces) && varint(points);
    }
    std::uint64_t encoded_vertices = 0;
    has_points = false;
    if (at >= n) {
        return false;
    }
    ++at; // edgebreaker: traversal decoder type, encoded vertices, faces
    return varint(encoded_vertices) && varint(faces);
}

// One KHR_draco_mesh_compression primitive decoded into a buffer of its own: each attribute the
// extension names into its accessor's declared type, the faces into its index accessor. The
// decoded counts must be the declared ones.
Status decode_draco_primitive(tinygltf::Model &m, std::size_t mi, std::size_t pi,
                              const tinygltf::Value &e, const LoadLimits &limits) {
    const std::string where = "meshes[" + std::to_string(mi) + "].primitives[" +
                              std::to_string(pi) + "] KHR_draco_mesh_compression";
    bool ok = true;
    const std::uint64_t view = member_u64(e, "bufferView", std::uint64_t(-1), ok);
    if (!ok || view >= m.bufferViews.size()) {
        return bad(where, "bufferView does not exist");
    }
    if (!e.Has("attributes") || !e.Get("attributes").IsObject()) {
        return bad(where, "attributes is not an object");
    }
    const auto &bv = m.bufferViews[std::size_t(view)];
    if (bv.buffer < 0 || std::size_t(bv.buffer) >= m.buffers.size() ||
        bv.byteOffset > m.buffers[std::size_t(bv.buffer)].data.size() ||
        bv.byteLength > m.buffers[std::size_t(bv.buffer)].data.size() - bv.byteOffset) {
        return bad(where, "its bufferView lies outside its buffer");
    }
    tinygltf::Primitive &p = m.meshes[mi].primitives[pi];
    // What the file declares: every attribute's accessor, one vertex count, the index count.
    const auto &attributes = e.Get("attributes");
    std::vector<std::pair<int, int>> pairs; // accessor, Draco unique id
    std::size_t vertices = 0;
    for (const auto &name : attributes.Keys()) {
        auto it = p.attributes.find(name);
        if (it == p.attributes.end() || it->second < 0 ||
            std::size_t(it->second) >= m.accessors.size()) {
            return bad(where, "names " + name + ", which the primitive has no accessor for");
        }
        const std::uint64_t id = member_u64(attributes, name.c_str(), std::uint64_t(-1), ok);
        if (!ok || id > std::uint64_t(std::numeric_limits<int>::max())) {
            return bad(where, "attributes." + name + " is not a Draco attribute id");
        }
        const auto &a = m.accessors[std::size_t(it->second)];
        if (!pairs.empty() && a.count != vertices) {
            return bad(where, "its accessors declare different vertex counts");
        }
        vertices = a.count;
        pairs.emplace_back(it->second, int(id));
    }
    if (pairs.empty()) {
        return bad(where, "names no attributes");
    }
    if (vertices > limits.max_vertices) {
        return Error{ErrorCode::too_large, where + ": " + std::to_string(vertices) +
                                               " vertices declared, over the limit of " +
                                               std::to_string(limits.max_vertices)};
    }
    const std::size_t declared_indices =
        p.indices >= 0 && std::size_t(p.indices) < m.accessors.size()
            ? m.accessors[std::size_t(p.indices)].count
            : vertices;
    if (declared_indices > limits.max_indices) {
        return Error{ErrorCode::too_large, where + ": " + std::to_string(declared_indices) +
                                               " indices declared, over the limit of " +
                                               std::to_string(limits.max_indices)};
    }

    const auto &src = m.buffers[std::size_t(bv.buffer)].data;
    std::uint64_t stream_faces = 0, stream_points = 0;
    bool has_points = false;
    if (peek_draco_counts(src.data() + bv.byteOffset, bv.byteLength, stream_faces, stream_points,
                          has_points) &&
        (stream_faces != declared_indices / 3 || (has_points && stream_points != vertices))) {
        return bad(where, "the Draco stream's header claims " + std::to_string(stream_faces) +
                              " faces" +
                              (has_points ? " and " + std::to_string(stream_points) + " vertices"
                                          : std::string()) +
                              " but the file declares " + std::to_string(declared_indices / 3) +
                              " faces and " + std::to_string(vertices) + " vertices");
    }
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char *>(src.data() + bv.byteOffset), bv.byteLength);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok() || !decoded.value()) {
        return bad(where, "the Draco stream does not decode: " +
                              (decoded.ok() ? std::string("no mesh")
                                            : std::string(decoded.status().error_msg())));
    }
    const draco::Mesh &mesh = *decoded.value();
    if (mesh.num_points() != vertices) {
        return bad(where, "the Draco stream decodes to " + std::to_string(mesh.num_points()) +
                              " vertices but the accessors declare " + std::to_string(vertices));
    }
    const std::size_t corners = std::size_t(mesh.num_faces()) * 3;
    if (corners != declared_indices) {
        return bad(where, "the Draco stream decodes to " + std::to_string(corners) +
                              " indices but the file declares " + std::to_string(declared_indices));
    }

    m.buffers.emplace_back();
    const int out_buffer = int(m.buffers.size() - 1);
    std::vector<unsigned char> data;
    for (const auto &[accessor, id] : pairs) {
        auto &a = m.accessors[std::size_t(accessor)];
        const draco::PointAttribute *att = mesh.GetAttributeByUniqueId(std::uint32_t(id));
        const int components = tinygltf::GetNumComponentsInType(std::uint32_t(a.type));
        const std::size_t csize = component_bytes(a.componentType);
        if (att == nullptr) {
            return bad(where, "the Draco stream has no attribute " + std::to_string(id));
        }
        if (components < 1 || components > 4 || csize == 0 || att->num_components() < components) {
            return bad(where, "accessors[" + std::to_string(accessor) + "] of " +
                                  std::to_string(components) +
                                  " components cannot take Draco attribute " + std::to_string(id) +
                                  " of " + std::to_string(att->num_components()));
        }
        const std::size_t element = csize * std::size_t(components);
        const int v = append_view(m, data, out_buffer, element * vertices);
        unsigned char *out = data.data() + m.bufferViews[std::size_t(v)].byteOffset;
        for (std::size_t i = 0; i < vertices; ++i) {
            const auto at = att->mapped_index(draco::PointIndex(std::uint32_t(i)));
            if (at.value() >= att->size() ||
                !convert_point(*att, at, a.componentType, components, out + i * element)) {
                return bad(where, "Draco attribute " + std::to_string(id) +
                                      " has no value for vertex " + std::to_string(i));
            }
        }
        a.bufferView = v;
        a.byteOffset = 0;
        a.sparse.isSparse = false;
    }
    if (p.indices < 0) {
        tinygltf::Accessor a;
        a.type = TINYGLTF_TYPE_SCALAR;
        a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        a.count = corners;
        m.accessors.push_back(a);
        p.indices = int(m.accessors.size() - 1);
    }
    auto &ia = m.accessors[std::size_t(p.indices)];
    const std::size_t isize = component_bytes(ia.componentType);
    if (ia.type != TINYGLTF_TYPE_SCALAR || isize == 0 ||
        ia.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
        ia.componentType == TINYGLTF_COMPONENT_TYPE_BYTE ||
        ia.componentType == TINYGLTF_COMPONENT_TYPE_SHORT) {
        return bad(where, "indices must be unsigned byte, short or int scalars");
    }
    const std::uint64_t most = isize == 1 ? 0xff : isize == 2 ? 0xffff : 0xffffffff;
    const int iv = append_view(m, data, out_buffer, corners * isize);
    unsigned char *out = data.data() + m.bufferViews[std::size_t(iv)].byteOffset;
    for (draco::FaceIndex f(0); f < mesh.num_faces(); ++f) {
        const auto &face = mesh.face(f);
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t index = face[k].value();
            if (index >= vertices || index > most) {
                return bad(where, "face " + std::to_string(f.value()) + " names vertex " +
                                      std::to_string(index) + " of " + std::to_string(vertices));
            }
            std::memcpy(out + (std::size_t(f.value()) * 3 + std::size_t(k)) * isize, &index, isize);
        }
    }
    ia.bufferView = iv;
    ia.byteOffset = 0;
    ia.sparse.isSparse = false;
    m.buffers[std::size_t(out_buffer)].data = std::move(data);
    p.extensions.erase("KHR_draco_mesh_compression");
    return Ok{};
}

// What decoding will hold beyond the buffers, from declared sizes alone, within the budget: for
// each Draco primitive its declared attributes and indices twice (libdraco's mesh, then dot3's
// copy), and the largest meshopt view once (decoded aside, then copied into place).
Status check_decode_budget(const tinygltf::Model &m, const LoadLimits &limits) {
    std::size_t draco = 0, meshopt = 0, buffers = 0;
    for (const auto &b : m.buffers) {
        buffers = saturating_mul_add(1, buffers, b.data.size());
    }
    for (const auto &mesh : m.meshes) {
        for (const auto &p : mesh.primitives) {
            if (p.extensions.count("KHR_draco_mesh_compression") == 0) {
                continue;
            }
            std::size_t values = p.indices >= 0 ? declared_count(m, p.indices) : 0;
            for (const auto &[name, accessor] : p.attributes) {
                values = saturating_mul_add(1, values, declared_floats(m, accessor));
            }
            draco = saturating_mul_add(values, 8, draco);
        }
    }
    for (const auto &v : m.bufferViews) {
        if (find_extension(v.extensions, "EXT_meshopt_compression") != nullptr) {
            meshopt = std::max(meshopt, v.byteLength);
        }
    }
    return limits.budget.check_bytes(
        saturating_mul_add(1, buffers, saturating_mul_add(1, draco, meshopt)),
        "decoding the model's compressed data (buffers " + std::to_string(buffers) +
            " bytes; Draco meshes " + std::to_string(draco) + " bytes; meshopt " +
            std::to_string(meshopt) + " bytes)");
}

} // namespace

Status decompress(tinygltf::Model &m, const LoadLimits &limits, std::string *decoded_names) {
    if (auto s = check_decode_budget(m, limits); !s) {
        return s;
    }
    for (std::size_t vi = 0; vi < m.bufferViews.size(); ++vi) {
        if (const auto *e =
                find_extension(m.bufferViews[vi].extensions, "EXT_meshopt_compression")) {
            if (auto s = limits.budget.check_deadline("decoding meshopt views"); !s) {
                return s;
            }
            const tinygltf::Value copy = *e; // the view's map changes when it is erased
            if (auto s = decode_meshopt_view(m, vi, copy); !s) {
                return s;
            }
        }
    }
    for (auto &b : m.buffers) {
        b.extensions.erase("EXT_meshopt_compression");
    }
    for (std::size_t mi = 0; mi < m.meshes.size(); ++mi) {
        for (std::size_t pi = 0; pi < m.meshes[mi].primitives.size(); ++pi) {
            const auto &ext = m.meshes[mi].primitives[pi].extensions;
            if (const auto *e = find_extension(ext, "KHR_draco_mesh_compression")) {
                if (auto s = limits.budget.check_deadline("decoding Draco meshes"); !s) {
                    return s;
                }
                const tinygltf::Value copy = *e;
                if (auto s = decode_draco_primitive(m, mi, pi, copy, limits); !s) {
                    return s;
                }
            }
        }
    }
    // What was decoded, said where a written copy (dot3 tangents) keeps it: asset.extras.
    std::string decoded;
    for (const char *name : {"KHR_draco_mesh_compression", "EXT_meshopt_compression"}) {
        if (std::find(m.extensionsUsed.begin(), m.extensionsUsed.end(), name) !=
            m.extensionsUsed.end()) {
            decoded += (decoded.empty() ? "" : ", ") + std::string(name);
        }
        erase_extension_name(m.extensionsUsed, name);
        erase_extension_name(m.extensionsRequired, name);
    }
    if (!decoded.empty() &&
        (m.asset.extras.IsObject() || m.asset.extras.Type() == tinygltf::NULL_TYPE)) {
        tinygltf::Value::Object extras = m.asset.extras.IsObject()
                                             ? m.asset.extras.Get<tinygltf::Value::Object>()
                                             : tinygltf::Value::Object();
        extras["dot3_decoded"] = tinygltf::Value(decoded + " decoded by dot3: this copy is "
                                                           "uncompressed");
        m.asset.extras = tinygltf::Value(std::move(extras));
    }
    if (decoded_names) {
        *decoded_names = decoded;
    }
    // A KHR_texture_basisu texture without a fallback source would render untextured: refuse it.
    for (std::size_t t = 0; t < m.textures.size(); ++t) {
        if (texture_image(m.textures[t]) < 0 &&
            find_extension(m.textures[t].extensions, "KHR_texture_basisu") != nullptr) {
            return Error{ErrorCode::unusable,
                         "textures[" + std::to_string(t) +
                             "] is KHR_texture_basisu (KTX2) with no fallback source, and dot3 "
                             "has no Basis Universal transcoder (no Debian 12 package has one)"};
        }
    }
    return Ok{};
}

int texture_image(const tinygltf::Texture &t) {
    if (const auto *e = find_extension(t.extensions, "EXT_texture_webp");
        e != nullptr && e->Has("source") && e->Get("source").IsInt() &&
        e->Get("source").GetNumberAsInt() >= 0) {
        return e->Get("source").GetNumberAsInt();
    }
    return t.source;
}

} // namespace dot3::gltf
