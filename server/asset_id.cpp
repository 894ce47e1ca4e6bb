#include "asset_id.hpp"

#include "sha256.hpp"

#include <algorithm>
#include <utility>
#include <vector>

namespace dot3::server {

namespace {

// The parts of an upload under their canonical names, in bytewise order of the names.
std::vector<std::pair<std::string, std::string_view>> canonical_parts(const JobInput &input) {
    std::vector<std::pair<std::string, std::string_view>> parts;
    for (const auto &[name, data] : input.files) {
        parts.emplace_back(
            "files/" + name,
            std::string_view(reinterpret_cast<const char *>(data.data()), data.size()));
    }
    parts.emplace_back("model", std::string_view(reinterpret_cast<const char *>(input.body.data()),
                                                 input.body.size()));
    if (input.scene) {
        parts.emplace_back("scene", *input.scene);
    }
    if (!input.environment.empty()) {
        parts.emplace_back("environment", std::string_view(reinterpret_cast<const char *>(
                                                               input.environment.data()),
                                                           input.environment.size()));
    }
    std::sort(parts.begin(), parts.end());
    return parts;
}

bool single_part(const JobInput &input) {
    return !input.scene && input.files.empty() && input.environment.empty();
}

} // namespace

std::string asset_canonical(const JobInput &input) {
    if (single_part(input)) {
        return std::string(input.body.begin(), input.body.end());
    }
    std::string out = "dot3 asset\n";
    for (const auto &[name, data] : canonical_parts(input)) {
        out += name;
        out += '\n';
        out += std::to_string(data.size());
        out += '\n';
        out.append(data);
        out += '\n';
    }
    return out;
}

std::string asset_id(const JobInput &input) {
    if (single_part(input)) {
        // The common case without a copy of the body.
        return sha256_hex(
            std::string_view(reinterpret_cast<const char *>(input.body.data()), input.body.size()));
    }
    return sha256_hex(asset_canonical(input));
}

bool is_asset_id(std::string_view id) {
    return id.size() == 64 && id.find_first_not_of("0123456789abcdef") == std::string_view::npos;
}

const char *asset_model_kind(JobInput::Kind kind) {
    switch (kind) {
    case JobInput::Kind::glb: return "glb";
    case JobInput::Kind::gltf_json: return "gltf";
    case JobInput::Kind::scene_document: return "scene";
    }
    return "scene";
}

std::string asset_kind(const JobInput &input) {
    return single_part(input) ? asset_model_kind(input.kind) : "multipart";
}

} // namespace dot3::server
