// glTF 2.0 validation for lint (gltf_invalid): a pass over the raw JSON, independent of tinygltf,
// that reports what the glTF 2.0 specification makes an error, each at a JSON pointer. Scope
// (docs: README, lint): JSON types, required properties and enum values from one table per
// object kind; index references; buffer views inside their buffers; accessors inside their
// buffer views, their min/max against the data, non-finite floats; indices inside the vertex
// count; node loops and scene roots; the texture-space rules (TEXCOORD_n present for each
// texture a material samples, a tangent space for materials that need one).

#include "dot3/lint.hpp"

#include "dot3/render.hpp"
#include "dot3/uri.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <span>

namespace dot3 {

namespace {

enum class Type { any, object, array, string, number, uint, boolean, uint_map };

struct Schema;

/// One property of one kind of glTF object. Made with the helpers below, which read as the
/// specification's property tables do.
struct Prop {
    const char *name = nullptr;
    const char *ref = nullptr;      ///< uint, uint items, uint_map: the collection indexed
    const Schema *schema = nullptr; ///< object: its schema; array of objects: each element's
    std::size_t length = 0;         ///< array: exact length (0: any, but not empty)
    double min = -std::numeric_limits<double>::infinity(); ///< number, number items: range
    double max = std::numeric_limits<double>::infinity();
    std::span<const std::int64_t> ints = {};   ///< uint: allowed values (empty: any)
    std::span<const char *const> strings = {}; ///< string: allowed values (empty: any)
    Type type = Type::any;
    Type items = Type::any; ///< array: each element's type
    bool required = false;
    /// An enum value glTF does not list is a warning, not an error, where a reader can ignore
    /// the property (a sampler's filter, a material's alphaMode) rather than misread data; the
    /// Khronos validator has them so too.
    bool enum_warning = false;
};

struct Schema {
    std::span<const Prop> props;
};

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr bool kRequired = true;
constexpr bool kWarning = true;

constexpr Prop prop(const char *name, Type type, bool required = false) {
    Prop p;
    p.name = name;
    p.type = type;
    p.required = required;
    return p;
}
constexpr Prop any(const char *name) {
    return prop(name, Type::any);
}
constexpr Prop boolean(const char *name) {
    return prop(name, Type::boolean);
}
constexpr Prop string(const char *name, bool required = false) {
    return prop(name, Type::string, required);
}
constexpr Prop number(const char *name, double min = -kInf, double max = kInf,
                      bool required = false) {
    Prop p = prop(name, Type::number, required);
    p.min = min;
    p.max = max;
    return p;
}
constexpr Prop uint(const char *name, bool required = false) {
    return prop(name, Type::uint, required);
}
/// An index into the root's `collection`.
constexpr Prop ref(const char *name, const char *collection, bool required = false) {
    Prop p = prop(name, Type::uint, required);
    p.ref = collection;
    return p;
}
/// An object of string keys to indices into `collection` (a primitive's attributes).
constexpr Prop ref_map(const char *name, const char *collection, bool required = false) {
    Prop p = prop(name, Type::uint_map, required);
    p.ref = collection;
    return p;
}
constexpr Prop object(const char *name, const Schema *schema, bool required = false) {
    Prop p = prop(name, Type::object, required);
    p.schema = schema;
    return p;
}
/// An array of elements of type `items`.
constexpr Prop array(const char *name, Type items, bool required = false) {
    Prop p = prop(name, Type::array, required);
    p.items = items;
    return p;
}
/// An array of objects of `schema`.
constexpr Prop objects(const char *name, const Schema *schema, bool required = false) {
    Prop p = array(name, Type::object, required);
    p.schema = schema;
    return p;
}
/// An array of distinct indices into `collection` (or, with items uint_map, of ref_maps).
constexpr Prop refs(const char *name, const char *collection, bool required = false,
                    Type items = Type::uint) {
    Prop p = array(name, items, required);
    p.ref = collection;
    return p;
}
constexpr Prop numbers(const char *name, std::size_t length = 0, double min = -kInf,
                       double max = kInf) {
    Prop p = array(name, Type::number);
    p.length = length;
    p.min = min;
    p.max = max;
    return p;
}
constexpr Prop enum_uint(const char *name, std::span<const std::int64_t> values,
                         bool required = false, bool warning = false) {
    Prop p = prop(name, Type::uint, required);
    p.ints = values;
    p.enum_warning = warning;
    return p;
}
constexpr Prop enum_string(const char *name, std::span<const char *const> values,
                           bool required = false, bool warning = kWarning) {
    Prop p = prop(name, Type::string, required);
    p.strings = values;
    p.enum_warning = warning;
    return p;
}

constexpr std::int64_t kComponentTypes[] = {5120, 5121, 5122, 5123, 5125, 5126};
constexpr const char *kAccessorTypes[] = {"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"};
constexpr std::int64_t kModes[] = {0, 1, 2, 3, 4, 5, 6};
constexpr std::int64_t kTargets[] = {34962, 34963};
constexpr std::int64_t kMagFilters[] = {9728, 9729};
constexpr std::int64_t kMinFilters[] = {9728, 9729, 9984, 9985, 9986, 9987};
constexpr std::int64_t kWraps[] = {33071, 33648, 10497};
constexpr const char *kAlphaModes[] = {"OPAQUE", "MASK", "BLEND"};
constexpr const char *kMimeTypes[] = {"image/jpeg", "image/png"};
constexpr const char *kPaths[] = {"translation", "rotation", "scale", "weights"};
constexpr const char *kInterpolations[] = {"LINEAR", "STEP", "CUBICSPLINE"};
constexpr const char *kCameraTypes[] = {"perspective", "orthographic"};
// Properties every glTF object may carry (the extensions' contents are checked where a schema
// below knows them, and otherwise only for being objects).
#define DOT3_COMMON object("extensions", nullptr), any("extras")
#define DOT3_NAMED DOT3_COMMON, string("name")

constexpr Prop kTextureTransformProps[] = {DOT3_COMMON, numbers("offset", 2), number("rotation"),
                                           numbers("scale", 2), uint("texCoord")};
constexpr Schema kTextureTransform{kTextureTransformProps};
constexpr Prop kTextureInfoExtensionProps[] = {object("KHR_texture_transform", &kTextureTransform)};
constexpr Schema kTextureInfoExtensions{kTextureInfoExtensionProps};
#define DOT3_TEXTURE_INFO                                                                          \
    object("extensions", &kTextureInfoExtensions), any("extras"),                                  \
        ref("index", "textures", kRequired), uint("texCoord")
constexpr Prop kTextureInfoProps[] = {DOT3_TEXTURE_INFO};
constexpr Schema kTextureInfo{kTextureInfoProps};
constexpr Prop kNormalTextureInfoProps[] = {DOT3_TEXTURE_INFO, number("scale")};
constexpr Schema kNormalTextureInfo{kNormalTextureInfoProps};
constexpr Prop kOcclusionTextureInfoProps[] = {DOT3_TEXTURE_INFO, number("strength", 0, 1)};
constexpr Schema kOcclusionTextureInfo{kOcclusionTextureInfoProps};
constexpr Prop kPbrProps[] = {DOT3_COMMON,
                              numbers("baseColorFactor", 4, 0, 1),
                              object("baseColorTexture", &kTextureInfo),
                              number("metallicFactor", 0, 1),
                              number("roughnessFactor", 0, 1),
                              object("metallicRoughnessTexture", &kTextureInfo)};
constexpr Schema kPbr{kPbrProps};
constexpr Prop kClearcoatProps[] = {DOT3_COMMON,
                                    number("clearcoatFactor", 0, 1),
                                    object("clearcoatTexture", &kTextureInfo),
                                    number("clearcoatRoughnessFactor", 0, 1),
                                    object("clearcoatRoughnessTexture", &kTextureInfo),
                                    object("clearcoatNormalTexture", &kNormalTextureInfo)};
constexpr Schema kClearcoat{kClearcoatProps};
constexpr Prop kMaterialExtensionProps[] = {object("KHR_materials_clearcoat", &kClearcoat)};
constexpr Schema kMaterialExtensions{kMaterialExtensionProps};
constexpr Prop kMaterialProps[] = {object("extensions", &kMaterialExtensions),
                                   any("extras"),
                                   string("name"),
                                   object("pbrMetallicRoughness", &kPbr),
                                   object("normalTexture", &kNormalTextureInfo),
                                   object("occlusionTexture", &kOcclusionTextureInfo),
                                   object("emissiveTexture", &kTextureInfo),
                                   numbers("emissiveFactor", 3, 0, 1),
                                   enum_string("alphaMode", kAlphaModes),
                                   number("alphaCutoff", 0),
                                   boolean("doubleSided")};
constexpr Schema kMaterial{kMaterialProps};

constexpr Prop kSparseIndicesProps[] = {DOT3_COMMON, ref("bufferView", "bufferViews", kRequired),
                                        uint("byteOffset"),
                                        enum_uint("componentType", kComponentTypes, kRequired)};
constexpr Schema kSparseIndices{kSparseIndicesProps};
constexpr Prop kSparseValuesProps[] = {DOT3_COMMON, ref("bufferView", "bufferViews", kRequired),
                                       uint("byteOffset")};
constexpr Schema kSparseValues{kSparseValuesProps};
constexpr Prop kSparseProps[] = {DOT3_COMMON, uint("count", kRequired),
                                 object("indices", &kSparseIndices, kRequired),
                                 object("values", &kSparseValues, kRequired)};
constexpr Schema kSparse{kSparseProps};
constexpr Prop kAccessorProps[] = {DOT3_NAMED,
                                   ref("bufferView", "bufferViews"),
                                   uint("byteOffset"),
                                   enum_uint("componentType", kComponentTypes, kRequired),
                                   boolean("normalized"),
                                   uint("count", kRequired),
                                   enum_string("type", kAccessorTypes, kRequired, !kWarning),
                                   numbers("max"),
                                   numbers("min"),
                                   object("sparse", &kSparse)};
constexpr Schema kAccessor{kAccessorProps};

constexpr Prop kBufferProps[] = {DOT3_NAMED, string("uri"), uint("byteLength", kRequired)};
constexpr Schema kBuffer{kBufferProps};
constexpr Prop kBufferViewProps[] = {
    DOT3_NAMED,         ref("buffer", "buffers", kRequired),
    uint("byteOffset"), uint("byteLength", kRequired),
    uint("byteStride"), enum_uint("target", kTargets, false, kWarning)};
constexpr Schema kBufferView{kBufferViewProps};

constexpr Prop kPrimitiveProps[] = {DOT3_COMMON,
                                    ref_map("attributes", "accessors", kRequired),
                                    ref("indices", "accessors"),
                                    ref("material", "materials"),
                                    enum_uint("mode", kModes),
                                    refs("targets", "accessors", false, Type::uint_map)};
constexpr Schema kPrimitive{kPrimitiveProps};
constexpr Prop kMeshProps[] = {DOT3_NAMED, objects("primitives", &kPrimitive, kRequired),
                               numbers("weights")};
constexpr Schema kMesh{kMeshProps};

constexpr Prop kNodeProps[] = {DOT3_NAMED,
                               ref("camera", "cameras"),
                               refs("children", "nodes"),
                               ref("skin", "skins"),
                               numbers("matrix", 16),
                               ref("mesh", "meshes"),
                               numbers("rotation", 4, -1, 1),
                               numbers("scale", 3),
                               numbers("translation", 3),
                               numbers("weights")};
constexpr Schema kNode{kNodeProps};
constexpr Prop kSceneProps[] = {DOT3_NAMED, refs("nodes", "nodes")};
constexpr Schema kScene{kSceneProps};
constexpr Prop kSkinProps[] = {DOT3_NAMED, ref("inverseBindMatrices", "accessors"),
                               ref("skeleton", "nodes"), refs("joints", "nodes", kRequired)};
constexpr Schema kSkin{kSkinProps};

constexpr Prop kTextureProps[] = {DOT3_NAMED, ref("sampler", "samplers"), ref("source", "images")};
constexpr Schema kTexture{kTextureProps};
constexpr Prop kSamplerProps[] = {DOT3_NAMED, enum_uint("magFilter", kMagFilters, false, kWarning),
                                  enum_uint("minFilter", kMinFilters, false, kWarning),
                                  enum_uint("wrapS", kWraps, false, kWarning),
                                  enum_uint("wrapT", kWraps, false, kWarning)};
constexpr Schema kSampler{kSamplerProps};
constexpr Prop kImageProps[] = {DOT3_NAMED, string("uri"), enum_string("mimeType", kMimeTypes),
                                ref("bufferView", "bufferViews")};
constexpr Schema kImage{kImageProps};

constexpr Prop kPerspectiveProps[] = {DOT3_COMMON, number("aspectRatio", 0),
                                      number("yfov", 0, kInf, kRequired), number("zfar", 0),
                                      number("znear", 0, kInf, kRequired)};
constexpr Schema kPerspective{kPerspectiveProps};
constexpr Prop kOrthographicProps[] = {
    DOT3_COMMON, number("xmag", -kInf, kInf, kRequired), number("ymag", -kInf, kInf, kRequired),
    number("zfar", -kInf, kInf, kRequired), number("znear", -kInf, kInf, kRequired)};
constexpr Schema kOrthographic{kOrthographicProps};
constexpr Prop kCameraProps[] = {DOT3_NAMED, object("orthographic", &kOrthographic),
                                 object("perspective", &kPerspective),
                                 enum_string("type", kCameraTypes, kRequired)};
constexpr Schema kCamera{kCameraProps};

constexpr Prop kTargetProps[] = {DOT3_COMMON, ref("node", "nodes"),
                                 enum_string("path", kPaths, kRequired)};
constexpr Schema kTarget{kTargetProps};
constexpr Prop kChannelProps[] = {DOT3_COMMON, uint("sampler", kRequired),
                                  object("target", &kTarget, kRequired)};
constexpr Schema kChannel{kChannelProps};
constexpr Prop kAnimationSamplerProps[] = {DOT3_COMMON, ref("input", "accessors", kRequired),
                                           enum_string("interpolation", kInterpolations),
                                           ref("output", "accessors", kRequired)};
constexpr Schema kAnimationSampler{kAnimationSamplerProps};
constexpr Prop kAnimationProps[] = {DOT3_NAMED, objects("channels", &kChannel, kRequired),
                                    objects("samplers", &kAnimationSampler, kRequired)};
constexpr Schema kAnimation{kAnimationProps};

constexpr Prop kAssetProps[] = {DOT3_COMMON, string("copyright"), string("generator"),
                                string("version", kRequired), string("minVersion")};
constexpr Schema kAsset{kAssetProps};

constexpr Prop kRootProps[] = {DOT3_COMMON,
                               array("extensionsUsed", Type::string),
                               array("extensionsRequired", Type::string),
                               objects("accessors", &kAccessor),
                               objects("animations", &kAnimation),
                               object("asset", &kAsset, kRequired),
                               objects("buffers", &kBuffer),
                               objects("bufferViews", &kBufferView),
                               objects("cameras", &kCamera),
                               objects("images", &kImage),
                               objects("materials", &kMaterial),
                               objects("meshes", &kMesh),
                               objects("nodes", &kNode),
                               objects("samplers", &kSampler),
                               ref("scene", "scenes"),
                               objects("scenes", &kScene),
                               objects("skins", &kSkin),
                               objects("textures", &kTexture)};
constexpr Schema kRoot{kRootProps};

#undef DOT3_TEXTURE_INFO
#undef DOT3_NAMED
#undef DOT3_COMMON

std::string escape_token(std::string_view token) {
    std::string out;
    for (char c : token) {
        out += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
    }
    return out;
}

std::string child(const std::string &pointer, std::string_view token) {
    return pointer + "/" + escape_token(token);
}
std::string child(const std::string &pointer, std::size_t index) {
    return pointer + "/" + std::to_string(index);
}

// A value as JSON writes it, integers without a fraction.
std::string number_text(double v) {
    return v == std::floor(v) && std::fabs(v) < 1e15 ? std::to_string(std::int64_t(v))
                                                     : nlohmann::json(v).dump();
}

bool is_uint(const nlohmann::json &j) {
    return j.is_number_unsigned() || (j.is_number_integer() && j.get<std::int64_t>() >= 0);
}

std::uint64_t u64(const nlohmann::json &o, const char *key, std::uint64_t fallback = 0) {
    if (!o.is_object()) {
        return fallback;
    }
    const auto it = o.find(key);
    return it != o.end() && is_uint(*it) ? it->get<std::uint64_t>() : fallback;
}

const char *type_name(Type t) {
    switch (t) {
    case Type::object: return "an object";
    case Type::array: return "an array";
    case Type::string: return "a string";
    case Type::number: return "a number";
    case Type::uint: return "a non-negative integer";
    case Type::boolean: return "a boolean";
    case Type::uint_map: return "an object of non-negative integers";
    case Type::any: break;
    }
    return "a value";
}

bool has_type(const nlohmann::json &j, Type t) {
    switch (t) {
    case Type::any: return true;
    case Type::object:
    case Type::uint_map: return j.is_object();
    case Type::array: return j.is_array();
    case Type::string: return j.is_string();
    case Type::number: return j.is_number();
    case Type::uint: return is_uint(j);
    case Type::boolean: return j.is_boolean();
    }
    return false;
}

LintIssue finding(std::string pointer, std::string message, Severity severity = Severity::error) {
    LintIssue i;
    i.code = "gltf_invalid";
    i.severity = severity;
    i.count = 1;
    i.pointer = std::move(pointer);
    i.message = std::move(message);
    return i;
}

// A finding about the file as a whole (its container or its JSON text).
LintIssue container_error(std::string message) {
    return finding(std::string("/"), std::move(message));
}

class Validator {
  public:
    Validator(const nlohmann::json &root, std::span<const std::uint8_t> bin, bool has_bin,
              const FileMap &files)
        : root_(root), bin_(bin), has_bin_(has_bin), files_(files) {}

    std::vector<LintIssue> run() {
        check_object(root_, kRoot, "");
        if (!root_.is_object()) {
            return std::move(issues_);
        }
        check_required_extensions();
        load_buffers();
        check_buffer_views();
        check_accessors();
        check_meshes();
        check_nodes();
        check_animations();
        check_images();
        check_cameras();
        if (dropped_errors_ + dropped_others_ > 0) {
            // One finding stands for the rest, an error when any of them was.
            issues_.push_back(finding("/",
                                      std::to_string(dropped_errors_ + dropped_others_) +
                                          " more findings are not listed (the first " +
                                          std::to_string(kMaxFindings) + " are)",
                                      dropped_errors_ > 0 ? Severity::error : Severity::warning));
        }
        return std::move(issues_);
    }

  private:
    // A hostile file can break one rule per element; the report lists the first findings only.
    static constexpr std::size_t kMaxFindings = 1000;

    void error(const std::string &pointer, std::string message,
               Severity severity = Severity::error) {
        if (issues_.size() >= kMaxFindings) {
            ++(severity == Severity::error ? dropped_errors_ : dropped_others_);
            return;
        }
        issues_.push_back(
            finding(pointer.empty() ? std::string("/") : pointer, std::move(message), severity));
    }

    std::size_t collection_size(const char *name) const {
        const auto it = root_.find(name);
        return it != root_.end() && it->is_array() ? it->size() : 0;
    }

    const nlohmann::json *element(const char *collection, std::uint64_t index) const {
        const auto it = root_.find(collection);
        if (it == root_.end() || !it->is_array() || index >= it->size()) {
            return nullptr;
        }
        const nlohmann::json &e = (*it)[std::size_t(index)];
        return e.is_object() ? &e : nullptr;
    }

    void check_reference(const nlohmann::json &value, const char *ref, const std::string &ptr) {
        if (ref != nullptr && is_uint(value) &&
            value.get<std::uint64_t>() >= collection_size(ref)) {
            error(ptr, std::string("refers to ") + ref + "[" + value.dump() +
                           "], which does not exist (" + std::to_string(collection_size(ref)) +
                           " defined)");
        }
    }

    void check_number_range(const nlohmann::json &value, const Prop &p, const std::string &ptr) {
        if (value.is_number()) {
            const double v = value.get<double>();
            if (v < p.min || v > p.max) {
                error(ptr, p.name + std::string(" is ") + value.dump() + ", outside its range");
            }
        }
    }

    void check_value(const nlohmann::json &value, const Prop &p, const std::string &ptr) {
        if (!has_type(value, p.type)) {
            error(ptr, std::string(p.name) + " must be " + type_name(p.type) + ", not " +
                           (value.is_number() ? value.dump() : std::string(value.type_name())));
            return;
        }
        switch (p.type) {
        case Type::object:
            if (p.schema != nullptr) {
                check_object(value, *p.schema, ptr);
            }
            break;
        case Type::uint_map:
            for (const auto &[k, v] : value.items()) {
                if (!is_uint(v)) {
                    error(child(ptr, k), std::string(k) + " must be a non-negative integer");
                } else {
                    check_reference(v, p.ref, child(ptr, k));
                }
            }
            break;
        case Type::array: check_array(value, p, ptr); break;
        case Type::uint:
            if (!p.ints.empty() && std::find(p.ints.begin(), p.ints.end(),
                                             value.get<std::int64_t>()) == p.ints.end()) {
                error(ptr, std::string(p.name) + " " + value.dump() + " is not one of its values",
                      p.enum_warning ? Severity::warning : Severity::error);
            }
            check_reference(value, p.ref, ptr);
            break;
        case Type::string:
            if (!p.strings.empty() &&
                std::none_of(p.strings.begin(), p.strings.end(),
                             [&](const char *s) { return value.get<std::string>() == s; })) {
                error(ptr,
                      std::string(p.name) + " '" + value.get<std::string>() +
                          "' is not one of its values",
                      p.enum_warning ? Severity::warning : Severity::error);
            }
            break;
        case Type::number: check_number_range(value, p, ptr); break;
        default: break;
        }
    }

    void check_array(const nlohmann::json &value, const Prop &p, const std::string &ptr) {
        if (p.length != 0 && value.size() != p.length) {
            error(ptr, std::string(p.name) + " must have " + std::to_string(p.length) +
                           " elements, not " + std::to_string(value.size()));
        } else if (value.empty()) {
            error(ptr, std::string(p.name) + " must not be empty");
        }
        std::set<std::uint64_t> seen;
        for (std::size_t i = 0; i < value.size(); ++i) {
            const auto &e = value[i];
            const std::string at = child(ptr, i);
            if (!has_type(e, p.items)) {
                error(at, std::string(p.name) + " elements must be " + type_name(p.items));
                continue;
            }
            if (p.items == Type::object && p.schema != nullptr) {
                check_object(e, *p.schema, at);
            } else if (p.items == Type::uint_map) {
                Prop map = p;
                map.type = Type::uint_map;
                check_value(e, map, at);
            } else if (p.items == Type::uint) {
                check_reference(e, p.ref, at);
                if (p.ref != nullptr && !seen.insert(e.get<std::uint64_t>()).second) {
                    error(at, std::string(p.name) + " lists " + e.dump() + " twice");
                }
            } else if (p.items == Type::number) {
                check_number_range(e, p, at);
            } else if (p.items == Type::string) {
                if (!seen.insert(std::hash<std::string>{}(e.get<std::string>())).second) {
                    error(at, std::string(p.name) + " lists '" + e.get<std::string>() + "' twice");
                }
            }
        }
    }

    void check_object(const nlohmann::json &value, const Schema &schema, const std::string &ptr) {
        if (!value.is_object()) {
            error(ptr, "must be an object");
            return;
        }
        for (const Prop &p : schema.props) {
            const auto it = value.find(p.name);
            if (it == value.end()) {
                if (p.required) {
                    error(ptr, std::string("the required property '") + p.name + "' is missing");
                }
                continue;
            }
            check_value(*it, p, child(ptr, p.name));
        }
        if (const auto ext = value.find("extensions"); ext != value.end() && ext->is_object()) {
            const Schema *known = nullptr;
            for (const Prop &p : schema.props) {
                known = std::string_view(p.name) == "extensions" ? p.schema : known;
            }
            check_extensions(*ext, known, child(ptr, "extensions"));
        }
    }

    // Every extension object is an object (those the table knows were checked with their
    // schema), and is declared in extensionsUsed.
    void check_extensions(const nlohmann::json &extensions, const Schema *known,
                          const std::string &ptr) {
        const auto used = root_.find("extensionsUsed");
        for (const auto &item : extensions.items()) {
            const std::string &name = item.key();
            const nlohmann::json &value = item.value();
            const bool in_table =
                known != nullptr && std::any_of(known->props.begin(), known->props.end(),
                                                [&](const Prop &p) { return name == p.name; });
            if (!value.is_object() && !in_table) {
                error(child(ptr, name), "the extension " + name + " must be an object");
            }
            const bool declared = used != root_.end() && used->is_array() &&
                                  std::find(used->begin(), used->end(), name) != used->end();
            if (!declared) {
                error(child(ptr, name), "the extension " + name + " is not in extensionsUsed");
            }
        }
    }

    void check_required_extensions() {
        const auto required = root_.find("extensionsRequired");
        const auto used = root_.find("extensionsUsed");
        if (required == root_.end() || !required->is_array()) {
            return;
        }
        for (std::size_t i = 0; i < required->size(); ++i) {
            const auto &name = (*required)[i];
            if (name.is_string() && (used == root_.end() || !used->is_array() ||
                                     std::find(used->begin(), used->end(), name) == used->end())) {
                error(child("/extensionsRequired", i), "the required extension " +
                                                           name.get<std::string>() +
                                                           " is not in extensionsUsed");
            }
        }
    }

    // Buffers' bytes where they are at hand: the GLB's BIN chunk, a data: URI, a supplied file.
    void load_buffers() {
        const auto &buffers = root_.find("buffers");
        if (buffers == root_.end() || !buffers->is_array()) {
            return;
        }
        for (std::size_t i = 0; i < buffers->size(); ++i) {
            const auto &b = (*buffers)[i];
            std::optional<std::vector<std::uint8_t>> bytes;
            const std::string ptr = child("/buffers", i);
            if (!b.is_object()) {
                data_.push_back(std::nullopt);
                continue;
            }
            const auto uri = b.find("uri");
            if (uri != b.end() && uri->is_string()) {
                bytes = read_uri(uri->get<std::string>(), child(ptr, "uri"));
            } else if (i == 0 && has_bin_) {
                bytes = std::vector<std::uint8_t>(bin_.begin(), bin_.end());
            } else if (!is_meshopt_fallback(b)) {
                error(ptr, "the buffer has no uri and is not the GLB's BIN chunk");
            }
            if (bytes && b.contains("byteLength") && is_uint(b["byteLength"]) &&
                bytes->size() < b["byteLength"].get<std::uint64_t>()) {
                error(child(ptr, "byteLength"), "byteLength is " + b["byteLength"].dump() +
                                                    " but the data holds " +
                                                    std::to_string(bytes->size()) + " bytes");
                bytes.reset();
            }
            data_.push_back(std::move(bytes));
        }
    }

    static bool is_meshopt_fallback(const nlohmann::json &buffer) {
        const auto e = buffer.find("extensions");
        return e != buffer.end() && e->is_object() && e->contains("EXT_meshopt_compression");
    }

    std::optional<std::vector<std::uint8_t>> read_uri(const std::string &uri,
                                                      const std::string &ptr) {
        if (uri.rfind("data:", 0) == 0) {
            auto d = decode_data_uri(uri);
            if (!d) {
                error(ptr, "the data: URI does not decode: " + d.error().message);
                return std::nullopt;
            }
            return std::move(d.value());
        }
        auto decoded = percent_decode(uri, PlusMeans::plus, ptr);
        std::string key = decoded ? decoded.value() : uri;
        while (key.rfind("./", 0) == 0) {
            key = key.substr(2);
        }
        const auto f = files_.find(key);
        if (f == files_.end()) {
            error(ptr, "the file '" + uri + "' it names was not found");
            return std::nullopt;
        }
        return f->second;
    }

    void check_buffer_views() {
        for (std::size_t i = 0; i < collection_size("bufferViews"); ++i) {
            const nlohmann::json *v = element("bufferViews", i);
            const nlohmann::json *b = v ? element("buffers", u64(*v, "buffer", ~0ull)) : nullptr;
            if (b == nullptr || !is_uint(b->value("byteLength", nlohmann::json()))) {
                continue;
            }
            const std::string ptr = child("/bufferViews", i);
            const std::uint64_t offset = u64(*v, "byteOffset"), length = u64(*v, "byteLength"),
                                size = u64(*b, "byteLength");
            if (offset > size || length > size - offset) {
                error(child(ptr, "byteLength"),
                      "the view (bytes " + std::to_string(offset) + " + " + std::to_string(length) +
                          ") does not fit its buffer's " + std::to_string(size) + " bytes");
            }
            if (v->contains("byteStride")) {
                const std::uint64_t stride = u64(*v, "byteStride");
                if (stride < 4 || stride > 252 || stride % 4 != 0) {
                    error(child(ptr, "byteStride"),
                          "byteStride must be a multiple of 4 from 4 to 252");
                }
            }
        }
    }

    static std::size_t components(const std::string &type) {
        static const std::pair<const char *, std::size_t> kCounts[] = {
            {"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4},
            {"MAT2", 4},   {"MAT3", 9}, {"MAT4", 16}};
        for (const auto &[name, n] : kCounts) {
            if (type == name) {
                return n;
            }
        }
        return 0;
    }

    static std::size_t component_size(std::uint64_t type) {
        switch (type) {
        case 5120:
        case 5121: return 1;
        case 5122:
        case 5123: return 2;
        case 5125:
        case 5126: return 4;
        default: return 0;
        }
    }

    // An accessor's shape when it is well-formed enough to reason about (else nullopt).
    struct Shape {
        std::uint64_t count, component_type;
        std::size_t components, component_bytes;
        bool normalized;
    };
    std::optional<Shape> shape(std::uint64_t accessor) const {
        const nlohmann::json *a = element("accessors", accessor);
        if (a == nullptr || !a->contains("type") || !(*a)["type"].is_string()) {
            return std::nullopt;
        }
        Shape s{u64(*a, "count"), u64(*a, "componentType"),
                components((*a)["type"].get<std::string>()),
                component_size(u64(*a, "componentType")),
                a->value("normalized", nlohmann::json()) == true};
        if (s.components == 0 || s.component_bytes == 0) {
            return std::nullopt;
        }
        return s;
    }

    // The bytes of an accessor's elements, with their stride, when its data is at hand and
    // inside its view (else empty).
    struct Data {
        const std::uint8_t *first = nullptr;
        std::size_t stride = 0;
    };
    Data data(std::uint64_t accessor, const Shape &s) const {
        const nlohmann::json *a = element("accessors", accessor);
        const std::uint64_t view_index = u64(*a, "bufferView", ~0ull);
        const nlohmann::json *v = element("bufferViews", view_index);
        if (v == nullptr || a->contains("sparse") || s.count == 0) {
            return {};
        }
        if (const auto e = v->find("extensions");
            e != v->end() && e->is_object() && e->contains("EXT_meshopt_compression")) {
            return {};
        }
        const std::uint64_t buffer = u64(*v, "buffer", ~0ull);
        if (buffer >= data_.size() || !data_[std::size_t(buffer)]) {
            return {};
        }
        const auto &bytes = *data_[std::size_t(buffer)];
        const std::uint64_t elem = s.components * s.component_bytes;
        const std::uint64_t stride = v->contains("byteStride") ? u64(*v, "byteStride") : elem;
        const std::uint64_t view_offset = u64(*v, "byteOffset"),
                            view_length = u64(*v, "byteLength");
        const std::uint64_t offset = u64(*a, "byteOffset");
        if (stride < elem || view_offset > bytes.size() ||
            view_length > bytes.size() - view_offset || offset > view_length ||
            (s.count - 1) > (view_length - offset) / std::max<std::uint64_t>(stride, 1) ||
            (s.count - 1) * stride + elem > view_length - offset) {
            return {};
        }
        return {bytes.data() + view_offset + offset, std::size_t(stride)};
    }

    static double component(const std::uint8_t *p, std::uint64_t type) {
        switch (type) {
        case 5120: return double(std::int8_t(p[0]));
        case 5121: return double(p[0]);
        case 5122: {
            std::int16_t v;
            std::memcpy(&v, p, 2);
            return double(v);
        }
        case 5123: {
            std::uint16_t v;
            std::memcpy(&v, p, 2);
            return double(v);
        }
        case 5125: {
            std::uint32_t v;
            std::memcpy(&v, p, 4);
            return double(v);
        }
        default: {
            float v;
            std::memcpy(&v, p, 4);
            return double(v);
        }
        }
    }

    void check_accessors() {
        for (std::size_t i = 0; i < collection_size("accessors"); ++i) {
            const nlohmann::json *a = element("accessors", i);
            const auto s = a ? shape(i) : std::nullopt;
            if (!s) {
                continue;
            }
            const std::string ptr = child("/accessors", i);
            if (s->count == 0) {
                error(child(ptr, "count"), "count must be at least 1");
            }
            check_accessor_view(*a, *s, ptr);
            for (const char *bound : {"min", "max"}) {
                if (a->contains(bound) && (*a)[bound].is_array() &&
                    (*a)[bound].size() != s->components) {
                    error(child(ptr, bound), std::string(bound) + " must have " +
                                                 std::to_string(s->components) + " elements");
                }
            }
            check_accessor_data(i, *a, *s, ptr);
        }
    }

    void check_accessor_view(const nlohmann::json &a, const Shape &s, const std::string &ptr) {
        const nlohmann::json *v = element("bufferViews", u64(a, "bufferView", ~0ull));
        if (v == nullptr || s.count == 0) {
            return;
        }
        const std::uint64_t elem = s.components * s.component_bytes;
        const std::uint64_t stride = v->contains("byteStride") ? u64(*v, "byteStride") : elem;
        const std::uint64_t offset = u64(a, "byteOffset"), length = u64(*v, "byteLength");
        if (offset % s.component_bytes != 0) {
            error(child(ptr, "byteOffset"), "byteOffset must be a multiple of the component size");
        }
        if (v->contains("byteStride") && stride < elem) {
            error(child(ptr, "bufferView"), "the view's byteStride is smaller than one element");
        }
        if (offset > length ||
            (s.count - 1) > (length - offset) / std::max<std::uint64_t>(stride, 1) ||
            (s.count - 1) * stride + elem > length - offset) {
            error(child(ptr, "count"), "the accessor (" + std::to_string(s.count) +
                                           " elements from byte " + std::to_string(offset) +
                                           ") does not fit its buffer view's " +
                                           std::to_string(length) + " bytes");
        }
    }

    void check_accessor_data(std::size_t index, const nlohmann::json &a, const Shape &s,
                             const std::string &ptr) {
        const Data d = data(index, s);
        if (d.first == nullptr) {
            return;
        }
        std::vector<double> lo(s.components, kInf), hi(s.components, -kInf);
        bool nonfinite = false;
        for (std::uint64_t e = 0; e < s.count; ++e) {
            for (std::size_t c = 0; c < s.components; ++c) {
                const double v =
                    component(d.first + e * d.stride + c * s.component_bytes, s.component_type);
                if (!std::isfinite(v)) {
                    nonfinite = true;
                    continue;
                }
                lo[c] = std::min(lo[c], v);
                hi[c] = std::max(hi[c], v);
            }
        }
        if (nonfinite) {
            error(ptr, "the accessor's data holds NaN or infinite values");
        }
        const auto compare = [&](const char *bound, const std::vector<double> &actual) {
            const auto it = a.find(bound);
            if (it == a.end() || !it->is_array() || it->size() != s.components) {
                return;
            }
            for (std::size_t c = 0; c < s.components; ++c) {
                if (!(*it)[c].is_number()) {
                    continue;
                }
                double declared = (*it)[c].get<double>();
                if (s.component_type == 5126) {
                    declared = double(float(declared));
                }
                if (std::isfinite(actual[c]) && declared != actual[c]) {
                    error(child(child(ptr, bound), c), std::string(bound) + " says " +
                                                           (*it)[c].dump() + " but the data's " +
                                                           bound + " is " + number_text(actual[c]));
                }
            }
        };
        compare("min", lo);
        compare("max", hi);
    }

    // A component as the value it stands for: normalized integers as glTF maps them to [-1, 1]
    // or [0, 1].
    static double value(const std::uint8_t *p, const Shape &s) {
        const double v = component(p, s.component_type);
        if (!s.normalized) {
            return v;
        }
        switch (s.component_type) {
        case 5120: return std::max(v / 127.0, -1.0);
        case 5121: return v / 255.0;
        case 5122: return std::max(v / 32767.0, -1.0);
        case 5123: return v / 65535.0;
        default: return v;
        }
    }

    // NORMAL and TANGENT xyz are unit vectors, TANGENT w is +1 or -1.
    void check_unit(std::uint64_t accessor, const Shape &s, bool tangent, const std::string &ptr) {
        // 0.5% of unit length: quantized and float-rounded normals pass, unnormalized ones fail.
        constexpr double kUnitTolerance = 0.005;
        const Data d = data(accessor, s);
        if (d.first == nullptr || s.components != (tangent ? 4u : 3u)) {
            return;
        }
        std::uint64_t not_unit = 0, bad_sign = 0;
        for (std::uint64_t e = 0; e < s.count; ++e) {
            double xyzw[4] = {0, 0, 0, 1};
            for (std::size_t c = 0; c < s.components; ++c) {
                xyzw[c] = value(d.first + e * d.stride + c * s.component_bytes, s);
            }
            const double length =
                std::sqrt(xyzw[0] * xyzw[0] + xyzw[1] * xyzw[1] + xyzw[2] * xyzw[2]);
            not_unit += std::fabs(length - 1) > kUnitTolerance ? 1 : 0;
            bad_sign += xyzw[3] != 1 && xyzw[3] != -1 ? 1 : 0;
        }
        if (not_unit > 0) {
            error(ptr, std::to_string(not_unit) + " of its vectors are not unit length");
        }
        if (bad_sign > 0) {
            error(ptr, std::to_string(bad_sign) + " of its w values are not +1 or -1");
        }
    }

    std::uint64_t max_index_value(const Shape &s) const {
        return s.component_type == 5121 ? 0xFFu : s.component_type == 5123 ? 0xFFFFu : 0xFFFFFFFFu;
    }

    void check_primitive(const nlohmann::json &p, const std::string &ptr) {
        const auto attrs = p.find("attributes");
        if (attrs == p.end() || !attrs->is_object()) {
            return;
        }
        std::optional<std::uint64_t> vertex_count;
        std::set<std::string> names;
        for (const auto &[name, accessor] : attrs->items()) {
            names.insert(name);
            const auto s = is_uint(accessor) ? shape(accessor.get<std::uint64_t>()) : std::nullopt;
            if (!s) {
                continue;
            }
            const std::string at = child(child(ptr, "attributes"), name);
            if (vertex_count && *vertex_count != s->count) {
                error(at, "all attributes of a primitive must have the same count");
            }
            vertex_count = vertex_count.value_or(s->count);
            if (name == "NORMAL" || name == "TANGENT") {
                check_unit(accessor.get<std::uint64_t>(), *s, name == "TANGENT", at);
            }
            if (name == "POSITION") {
                const nlohmann::json *a = element("accessors", accessor.get<std::uint64_t>());
                if (!a->contains("min") || !a->contains("max")) {
                    error(at, "the POSITION accessor must define min and max");
                }
            }
        }
        for (const std::string semantic : {"TEXCOORD_", "COLOR_", "JOINTS_", "WEIGHTS_"}) {
            std::size_t continuous = 0, total = 0;
            while (names.count(semantic + std::to_string(continuous)) != 0) {
                ++continuous;
            }
            for (const auto &name : names) {
                total += name.rfind(semantic, 0) == 0 ? 1 : 0;
            }
            if (total != continuous) {
                error(child(ptr, "attributes"),
                      "indexed attributes must start at " + semantic +
                          "0 and be continuous: " + std::to_string(total) + " given, " +
                          std::to_string(continuous) + " of them in sequence");
            }
        }
        check_indices(p, ptr, vertex_count);
        check_material_fit(p, ptr, names);
    }

    void check_indices(const nlohmann::json &p, const std::string &ptr,
                       std::optional<std::uint64_t> vertex_count) {
        const auto it = p.find("indices");
        if (it == p.end() || !is_uint(*it)) {
            return;
        }
        const std::uint64_t index = it->get<std::uint64_t>();
        const auto s = shape(index);
        if (!s) {
            return;
        }
        if (s->components != 1 ||
            (s->component_type != 5121 && s->component_type != 5123 && s->component_type != 5125)) {
            error(child(ptr, "indices"),
                  "an index accessor must be SCALAR of unsigned byte, short or int");
            return;
        }
        const Data d = data(index, *s);
        if (d.first == nullptr || !vertex_count) {
            return;
        }
        std::uint64_t bad = 0, first_bad = 0;
        for (std::uint64_t e = 0; e < s->count; ++e) {
            const auto v = std::uint64_t(component(d.first + e * d.stride, s->component_type));
            if (v >= *vertex_count || v == max_index_value(*s)) {
                first_bad = bad == 0 ? v : first_bad;
                ++bad;
            }
        }
        if (bad > 0) {
            error(child(ptr, "indices"),
                  std::to_string(bad) + " indices are not below the vertex count " +
                      std::to_string(*vertex_count) +
                      " (or are the primitive restart value), e.g. " + std::to_string(first_bad));
        }
    }

    // Each texture the material samples needs its TEXCOORD_n; a material that needs a tangent
    // space (a clearcoat normal map without a normal map to derive one from) needs TANGENT.
    void check_material_fit(const nlohmann::json &p, const std::string &ptr,
                            const std::set<std::string> &names) {
        const std::uint64_t m = u64(p, "material", ~0ull);
        const nlohmann::json *material = element("materials", m);
        if (material == nullptr) {
            return;
        }
        const std::string mptr = child("/materials", m);
        std::vector<std::pair<const nlohmann::json *, std::string>> infos;
        const auto add = [&](const nlohmann::json &owner, const char *key, const std::string &at) {
            const auto it = owner.find(key);
            if (it != owner.end() && it->is_object()) {
                infos.emplace_back(&*it, child(at, key));
            }
        };
        for (const char *key : {"normalTexture", "occlusionTexture", "emissiveTexture"}) {
            add(*material, key, mptr);
        }
        const nlohmann::json *clearcoat = nullptr;
        if (const auto pbr = material->find("pbrMetallicRoughness");
            pbr != material->end() && pbr->is_object()) {
            add(*pbr, "baseColorTexture", child(mptr, "pbrMetallicRoughness"));
            add(*pbr, "metallicRoughnessTexture", child(mptr, "pbrMetallicRoughness"));
        }
        if (const auto ext = material->find("extensions");
            ext != material->end() && ext->is_object()) {
            if (const auto cc = ext->find("KHR_materials_clearcoat");
                cc != ext->end() && cc->is_object()) {
                clearcoat = &*cc;
                const std::string at = child(child(mptr, "extensions"), "KHR_materials_clearcoat");
                for (const char *key :
                     {"clearcoatTexture", "clearcoatRoughnessTexture", "clearcoatNormalTexture"}) {
                    add(*cc, key, at);
                }
            }
        }
        for (const auto &[info, at] : infos) {
            std::uint64_t set = u64(*info, "texCoord");
            if (const auto ext = info->find("extensions"); ext != info->end() && ext->is_object()) {
                if (const auto tt = ext->find("KHR_texture_transform"); tt != ext->end()) {
                    set = u64(*tt, "texCoord", set);
                }
            }
            if (names.count("TEXCOORD_" + std::to_string(set)) == 0) {
                error(child(ptr, "material"), "the texture at " + at + " needs TEXCOORD_" +
                                                  std::to_string(set) +
                                                  ", which the primitive does not have");
            }
        }
        if (clearcoat != nullptr && clearcoat->contains("clearcoatNormalTexture") &&
            !material->contains("normalTexture") && names.count("TANGENT") == 0) {
            error(child(ptr, "material"),
                  "the material needs a tangent space (a clearcoat normal map) but the primitive "
                  "has no TANGENT and the material no normal map to derive one from");
        }
    }

    void check_meshes() {
        for (std::size_t i = 0; i < collection_size("meshes"); ++i) {
            const nlohmann::json *mesh = element("meshes", i);
            const auto prims = mesh ? mesh->find("primitives") : nlohmann::json::const_iterator();
            if (mesh == nullptr || prims == mesh->end() || !prims->is_array()) {
                continue;
            }
            for (std::size_t k = 0; k < prims->size(); ++k) {
                if ((*prims)[k].is_object()) {
                    check_primitive((*prims)[k],
                                    child(child(child("/meshes", i), "primitives"), k));
                }
            }
        }
    }

    void check_nodes() {
        const std::size_t n = collection_size("nodes");
        std::vector<std::int64_t> parent(n, -1);
        for (std::size_t i = 0; i < n; ++i) {
            const nlohmann::json *node = element("nodes", i);
            if (node == nullptr) {
                continue;
            }
            const std::string ptr = child("/nodes", i);
            if (node->contains("matrix") &&
                (node->contains("translation") || node->contains("rotation") ||
                 node->contains("scale"))) {
                error(child(ptr, "matrix"),
                      "a node has a matrix or translation/rotation/scale, not both");
            }
            const auto children = node->find("children");
            if (children == node->end() || !children->is_array()) {
                continue;
            }
            for (std::size_t k = 0; k < children->size(); ++k) {
                const auto &c = (*children)[k];
                if (!is_uint(c) || c.get<std::uint64_t>() >= n) {
                    continue;
                }
                auto &p = parent[std::size_t(c.get<std::uint64_t>())];
                if (p >= 0 && p != std::int64_t(i)) {
                    error(child(child(ptr, "children"), k),
                          "node " + c.dump() + " already has parent " + std::to_string(p));
                } else {
                    p = std::int64_t(i);
                }
            }
        }
        // A loop: walking up the parents from a node comes back to a node of the same walk.
        // Each node has at most one parent here, so every node is walked once (linear in the
        // node count, whatever the hierarchy's depth).
        std::vector<std::size_t> walk(n, 0); // 0: not walked, else the walk (i + 1) that did
        std::vector<bool> in_loop(n, false);
        for (std::size_t i = 0; i < n; ++i) {
            std::int64_t at = std::int64_t(i);
            while (at >= 0 && walk[std::size_t(at)] == 0) {
                walk[std::size_t(at)] = i + 1;
                at = parent[std::size_t(at)];
            }
            if (at >= 0 && walk[std::size_t(at)] == i + 1) { // came back within this walk
                std::int64_t k = at;
                do {
                    in_loop[std::size_t(k)] = true;
                    k = parent[std::size_t(k)];
                } while (k != at);
            }
        }
        for (std::size_t i = 0; i < n; ++i) {
            if (in_loop[i]) {
                error(child("/nodes", i), "the node is part of a loop of children");
            }
        }
        for (std::size_t s = 0; s < collection_size("scenes"); ++s) {
            const nlohmann::json *scene = element("scenes", s);
            const auto nodes = scene ? scene->find("nodes") : nlohmann::json::const_iterator();
            if (scene == nullptr || nodes == scene->end() || !nodes->is_array()) {
                continue;
            }
            for (std::size_t k = 0; k < nodes->size(); ++k) {
                const auto &c = (*nodes)[k];
                if (is_uint(c) && c.get<std::uint64_t>() < n && parent[c.get<std::size_t>()] >= 0) {
                    error(child(child(child("/scenes", s), "nodes"), k),
                          "node " + c.dump() + " is not a root node (it has a parent)");
                }
            }
        }
    }

    void check_animations() {
        for (std::size_t i = 0; i < collection_size("animations"); ++i) {
            const nlohmann::json *anim = element("animations", i);
            if (anim == nullptr) {
                continue;
            }
            const auto samplers = anim->find("samplers");
            const auto channels = anim->find("channels");
            const std::size_t count =
                samplers != anim->end() && samplers->is_array() ? samplers->size() : 0;
            if (channels == anim->end() || !channels->is_array()) {
                continue;
            }
            for (std::size_t k = 0; k < channels->size(); ++k) {
                const auto &c = (*channels)[k];
                if (c.is_object() && c.contains("sampler") && is_uint(c["sampler"]) &&
                    c["sampler"].get<std::uint64_t>() >= count) {
                    error(child(child(child(child("/animations", i), "channels"), k), "sampler"),
                          "refers to sampler " + c["sampler"].dump() +
                              ", which the animation does not have");
                }
            }
        }
    }

    void check_images() {
        for (std::size_t i = 0; i < collection_size("images"); ++i) {
            const nlohmann::json *image = element("images", i);
            if (image == nullptr) {
                continue;
            }
            const std::string ptr = child("/images", i);
            const bool uri = image->contains("uri"), view = image->contains("bufferView");
            if (uri == view) {
                error(ptr, "an image has exactly one of uri and bufferView");
            } else if (view && !image->contains("mimeType")) {
                error(ptr, "an image in a bufferView needs a mimeType");
            } else if (uri && (*image)["uri"].is_string()) {
                read_uri((*image)["uri"].get<std::string>(), child(ptr, "uri"));
            }
        }
    }

    void check_cameras() {
        for (std::size_t i = 0; i < collection_size("cameras"); ++i) {
            const nlohmann::json *camera = element("cameras", i);
            if (camera == nullptr || !camera->contains("type") || !(*camera)["type"].is_string()) {
                continue;
            }
            const std::string type = (*camera)["type"].get<std::string>();
            if ((type == "perspective" || type == "orthographic") && !camera->contains(type)) {
                error(child("/cameras", i),
                      "a " + type + " camera needs its '" + type + "' object");
            }
        }
    }

    const nlohmann::json &root_;
    std::span<const std::uint8_t> bin_;
    bool has_bin_;
    const FileMap &files_;
    std::vector<std::optional<std::vector<std::uint8_t>>> data_;
    std::vector<LintIssue> issues_;
    std::size_t dropped_errors_ = 0, dropped_others_ = 0;
};

std::uint32_t le32(const std::uint8_t *p) {
    return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
           std::uint32_t(p[3]) << 24;
}

} // namespace

std::vector<LintIssue> validate_gltf(std::span<const std::uint8_t> bytes, const FileMap &files,
                                     const LoadLimits &limits) {
    constexpr std::uint32_t kGlbMagic = 0x46546C67, kChunkJson = 0x4E4F534A, kChunkBin = 0x004E4942;
    std::string_view json;
    std::span<const std::uint8_t> bin;
    bool has_bin = false;
    if (bytes.size() >= 4 && le32(bytes.data()) == kGlbMagic) {
        if (bytes.size() < 20 || le32(bytes.data() + 16) != kChunkJson ||
            le32(bytes.data() + 12) > bytes.size() - 20) {
            return {container_error("the GLB has no JSON chunk inside the file")};
        }
        const std::uint64_t json_length = le32(bytes.data() + 12);
        json = std::string_view(reinterpret_cast<const char *>(bytes.data() + 20), json_length);
        const std::uint64_t next = 20 + ((json_length + 3) & ~std::uint64_t(3));
        if (next + 8 <= bytes.size() && le32(bytes.data() + next + 4) == kChunkBin) {
            const std::uint64_t length = le32(bytes.data() + next);
            if (length > bytes.size() - next - 8) {
                return {container_error("the GLB's BIN chunk runs past the end of the file")};
            }
            bin = bytes.subspan(std::size_t(next + 8), std::size_t(length));
            has_bin = true;
        }
    } else {
        json = std::string_view(reinterpret_cast<const char *>(bytes.data()), bytes.size());
    }
    // The same shape limits as the loader: no tree is built of an over-deep or oversized text.
    if (auto s = check_json_shape(json, limits); !s) {
        return {container_error("the glTF JSON is not usable: " + s.error().message)};
    }
    const nlohmann::json root = nlohmann::json::parse(json, nullptr, false);
    if (root.is_discarded()) {
        return {container_error("the glTF JSON does not parse")};
    }
    return Validator(root, bin, has_bin, files).run();
}

} // namespace dot3
