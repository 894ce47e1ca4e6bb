#include "inputs.hpp"

#include "dot3/uri.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace dot3::client {

namespace fs = std::filesystem;

Result<std::vector<std::uint8_t>> read_file(const std::string &path) {
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    if (ec) {
        return Error{ErrorCode::io_failed, "cannot read '" + path + "': " + ec.message()};
    }
    if (size > (std::uintmax_t(1) << 31)) {
        return Error{ErrorCode::too_large, "'" + path + "' is too large"};
    }
    std::ifstream in(path, std::ios::binary);
    std::vector<std::uint8_t> bytes(size);
    if (!in.read(reinterpret_cast<char *>(bytes.data()), std::streamsize(size))) {
        return Error{ErrorCode::io_failed, "cannot read '" + path + "'"};
    }
    return bytes;
}

Status write_file(const std::string &path, const std::vector<std::uint8_t> &bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out ||
        !out.write(reinterpret_cast<const char *>(bytes.data()), std::streamsize(bytes.size()))) {
        return Error{ErrorCode::io_failed, "cannot write '" + path + "'"};
    }
    return Ok{};
}

Result<JobInput> read_input(const std::string &path, const std::string &scene_file) {
    JobInput job;
    auto body = read_file(path);
    if (!body) {
        return body.error();
    }
    job.body = std::move(body.value());
    std::string ext = fs::path(path).extension().string();
    for (auto &c : ext) {
        c = char(std::tolower(static_cast<unsigned char>(c)));
    }
    if (ext == ".glb") {
        job.kind = JobInput::Kind::glb;
    } else if (ext == ".gltf") {
        job.kind = JobInput::Kind::gltf_json;
        // The files its buffers and images name, from beside it.
        auto j = nlohmann::json::parse(job.body.begin(), job.body.end(), nullptr, false, true);
        const fs::path dir = fs::path(path).parent_path();
        for (const char *list : {"buffers", "images"}) {
            if (j.is_discarded() || !j.is_object() || !j.contains(list) || !j[list].is_array()) {
                continue;
            }
            for (const auto &item : j[list]) {
                if (!item.is_object() || !item.contains("uri") || !item["uri"].is_string()) {
                    continue;
                }
                std::string uri = item["uri"].get<std::string>();
                if (uri.rfind("data:", 0) == 0) {
                    continue;
                }
                // Percent-decode as the loader does (which reports a bad escape by name).
                auto decoded = percent_decode(uri);
                if (!decoded) {
                    continue;
                }
                const std::string name = std::move(decoded.value());
                const fs::path rel(name);
                if (rel.is_absolute() || name.find("..") != std::string::npos ||
                    name.find(':') != std::string::npos) {
                    continue; // the loader reports it by name
                }
                auto file = read_file((dir / rel).string());
                if (file) {
                    job.files.emplace(name, std::move(file.value()));
                }
            }
        }
    } else if (ext == ".json") {
        job.kind = JobInput::Kind::scene_document;
    } else {
        return Error{ErrorCode::unsupported_format,
                     "'" + path + "' is not a .glb, .gltf or scene .json"};
    }
    if (!scene_file.empty()) {
        auto scene = read_file(scene_file);
        if (!scene) {
            return scene.error();
        }
        job.scene = std::string(scene->begin(), scene->end());
    }
    return job;
}

} // namespace dot3::client
