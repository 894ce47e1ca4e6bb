#include "asset_store.hpp"

#include "random_id.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <utility>
#include <vector>

namespace dot3::server {

namespace {

namespace fs = std::filesystem;

// The key of an asset within its scope. Scopes are "public" or hex (service.cpp), ids hex: both
// safe as file names.
std::string key_of(std::string_view scope, std::string_view id) {
    return std::string(scope) + "/" + std::string(id);
}

// A directory store's file: one line of JSON (the metadata and the parts' names and lengths),
// then the parts' bytes one after another.
std::string encode_file(const AssetInfo &info, const JobInput &input) {
    nlohmann::json parts = nlohmann::json::array();
    std::string bytes;
    const auto add = [&](const std::string &name, std::string_view data) {
        parts.push_back({name, data.size()});
        bytes.append(data);
    };
    add("model",
        std::string_view(reinterpret_cast<const char *>(input.body.data()), input.body.size()));
    if (input.scene) {
        add("scene", *input.scene);
    }
    for (const auto &[name, data] : input.files) {
        add("files/" + name,
            std::string_view(reinterpret_cast<const char *>(data.data()), data.size()));
    }
    if (!input.environment.empty()) {
        add("environment",
            std::string_view(reinterpret_cast<const char *>(input.environment.data()),
                             input.environment.size()));
    }
    nlohmann::json head = {{"id", info.id},
                           {"kind", info.kind},
                           {"bytes", info.bytes},
                           {"stored", info.stored},
                           {"model", asset_model_kind(input.kind)},
                           {"parts", parts}};
    if (info.triangles) {
        head["triangles"] = *info.triangles;
    }
    return head.dump() + "\n" + bytes;
}

// The metadata line of a file (nullopt when it is not one this store wrote).
std::optional<nlohmann::json> read_head(std::istream &in) {
    std::string line;
    if (!std::getline(in, line)) {
        return std::nullopt;
    }
    auto head = nlohmann::json::parse(line, nullptr, false);
    if (head.is_discarded() || !head.is_object() || !head.contains("parts") ||
        !head["parts"].is_array() || !head.value("id", nlohmann::json()).is_string()) {
        return std::nullopt;
    }
    return head;
}

std::optional<AssetInfo> info_of(const nlohmann::json &head) {
    try {
        AssetInfo info;
        info.id = head.at("id").get<std::string>();
        info.kind = head.at("kind").get<std::string>();
        info.bytes = head.at("bytes").get<std::size_t>();
        info.stored = head.at("stored").get<std::string>();
        if (head.contains("triangles")) {
            info.triangles = head["triangles"].get<std::size_t>();
        }
        return info;
    } catch (const nlohmann::json::exception &) {
        return std::nullopt;
    }
}

std::shared_ptr<const JobInput> read_file(const fs::path &path) {
    std::ifstream in(path, std::ios::binary);
    auto head = read_head(in);
    if (!head) {
        return nullptr;
    }
    try {
        auto input = std::make_shared<JobInput>();
        const std::string model = head->at("model").get<std::string>();
        input->kind = model == "glb"    ? JobInput::Kind::glb
                      : model == "gltf" ? JobInput::Kind::gltf_json
                                        : JobInput::Kind::scene_document;
        for (const auto &part : head->at("parts")) {
            const std::string name = part.at(0).get<std::string>();
            const std::size_t size = part.at(1).get<std::size_t>();
            std::string data(size, '\0');
            if (!in.read(data.data(), std::streamsize(size))) {
                return nullptr;
            }
            if (name == "model") {
                input->body.assign(data.begin(), data.end());
            } else if (name == "scene") {
                input->scene = std::move(data);
            } else if (name.rfind("files/", 0) == 0) {
                input->files[name.substr(6)].assign(data.begin(), data.end());
            } else if (name == "environment") {
                input->environment.assign(data.begin(), data.end());
            } else {
                return nullptr;
            }
        }
        return input;
    } catch (const nlohmann::json::exception &) {
        return nullptr;
    }
}

} // namespace

AssetStore::AssetStore(Options options) : options_(std::move(options)) {}

std::string AssetStore::path_of(const std::string &key) const {
    return (fs::path(options_.directory) / (key + ".asset")).string();
}

Status AssetStore::open() {
    if (options_.directory.empty()) {
        return Ok{};
    }
    std::error_code ec;
    fs::create_directories(options_.directory, ec);
    if (ec) {
        return Error{ErrorCode::io_failed,
                     "--asset-store-dir " + options_.directory + ": " + ec.message()};
    }
    // Every SCOPE/ID.asset file whose metadata reads back; others are left alone.
    std::vector<std::pair<AssetInfo, std::string>> found; // info, scope
    for (const auto &scope_dir : fs::directory_iterator(options_.directory, ec)) {
        if (!scope_dir.is_directory()) {
            continue;
        }
        const std::string scope = scope_dir.path().filename().string();
        for (const auto &file : fs::directory_iterator(scope_dir.path(), ec)) {
            const fs::path &p = file.path();
            if (p.extension() != ".asset" || !is_asset_id(p.stem().string())) {
                continue;
            }
            std::ifstream in(p, std::ios::binary);
            auto head = read_head(in);
            auto info = head ? info_of(*head) : std::nullopt;
            if (info && info->id == p.stem().string()) {
                found.emplace_back(std::move(*info), scope);
            }
        }
    }
    if (ec) {
        return Error{ErrorCode::io_failed,
                     "--asset-store-dir " + options_.directory + ": " + ec.message()};
    }
    // Oldest first in, so the most recently stored end at the front.
    std::sort(found.begin(), found.end(),
              [](const auto &a, const auto &b) { return a.first.stored < b.first.stored; });
    std::lock_guard lock(mutex_);
    for (auto &[info, scope] : found) {
        const std::string key = key_of(scope, info.id);
        if (slots_.count(key) != 0 || info.bytes > options_.max_bytes) {
            continue;
        }
        evict_locked(info.bytes);
        lru_.push_front(key);
        bytes_ += info.bytes;
        slots_.emplace(key, Slot{std::move(info), nullptr, lru_.begin()});
    }
    return Ok{};
}

std::optional<AssetInfo> AssetStore::find(std::string_view scope, std::string_view id) {
    std::lock_guard lock(mutex_);
    auto it = slots_.find(key_of(scope, id));
    if (it == slots_.end()) {
        return std::nullopt;
    }
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    return it->second.info;
}

std::shared_ptr<const JobInput> AssetStore::input(std::string_view scope, std::string_view id) {
    const std::string key = key_of(scope, id);
    {
        std::lock_guard lock(mutex_);
        auto it = slots_.find(key);
        if (it == slots_.end()) {
            return nullptr;
        }
        lru_.splice(lru_.begin(), lru_, it->second.lru);
        if (it->second.input) {
            return it->second.input;
        }
    }
    auto input = read_file(path_of(key));
    if (!input || asset_id(*input) != id) {
        // Gone or damaged under us: no longer held.
        std::lock_guard lock(mutex_);
        if (auto it = slots_.find(key); it != slots_.end()) {
            drop_locked(it);
        }
        return nullptr;
    }
    return input;
}

Status AssetStore::check_fits(std::size_t bytes) const {
    if (bytes > options_.max_bytes) {
        return Error{ErrorCode::too_large, "the asset is " + std::to_string(bytes) +
                                               " bytes, over the asset store's budget of " +
                                               std::to_string(options_.max_bytes) +
                                               " bytes (--asset-store-mb) by " +
                                               std::to_string(bytes - options_.max_bytes)};
    }
    if (options_.max_entries == 0) {
        return Error{ErrorCode::too_large,
                     "the asset store holds no assets (--asset-store-entries 0)"};
    }
    return Ok{};
}

Status AssetStore::put(std::string_view scope, AssetInfo info,
                       std::shared_ptr<const JobInput> input) {
    if (auto fits = check_fits(info.bytes); !fits) {
        return fits;
    }
    const std::string key = key_of(scope, info.id);
    std::lock_guard lock(mutex_);
    if (auto it = slots_.find(key); it != slots_.end()) {
        lru_.splice(lru_.begin(), lru_, it->second.lru);
        return Ok{};
    }
    if (!options_.directory.empty()) {
        // Written whole under a temporary name, then renamed: a crash leaves no half file.
        const fs::path path = path_of(key);
        std::error_code ec;
        fs::create_directories(path.parent_path(), ec);
        const fs::path temp = path.string() + ".tmp-" + random_hex(8);
        {
            std::ofstream out(temp, std::ios::binary | std::ios::trunc);
            const std::string file = encode_file(info, *input);
            out.write(file.data(), std::streamsize(file.size()));
            if (!out.flush()) {
                fs::remove(temp, ec);
                return Error{ErrorCode::io_failed,
                             "cannot write the asset's file in --asset-store-dir"};
            }
        }
        fs::rename(temp, path, ec);
        if (ec) {
            fs::remove(temp, ec);
            return Error{ErrorCode::io_failed,
                         "cannot write the asset's file in --asset-store-dir: " + ec.message()};
        }
        input = nullptr; // read back from the file when used
    }
    evict_locked(info.bytes);
    lru_.push_front(key);
    bytes_ += info.bytes;
    slots_.emplace(key, Slot{std::move(info), std::move(input), lru_.begin()});
    return Ok{};
}

bool AssetStore::erase(std::string_view scope, std::string_view id) {
    std::lock_guard lock(mutex_);
    auto it = slots_.find(key_of(scope, id));
    if (it == slots_.end()) {
        return false;
    }
    drop_locked(it);
    return true;
}

void AssetStore::evict_locked(std::size_t room_bytes) {
    while (!lru_.empty() &&
           (slots_.size() + 1 > options_.max_entries || bytes_ + room_bytes > options_.max_bytes)) {
        drop_locked(slots_.find(lru_.back()));
    }
}

void AssetStore::drop_locked(std::unordered_map<std::string, Slot>::iterator it) {
    if (!options_.directory.empty()) {
        std::error_code ec;
        fs::remove(path_of(it->first), ec);
    }
    bytes_ -= it->second.info.bytes;
    lru_.erase(it->second.lru);
    slots_.erase(it);
}

std::size_t AssetStore::bytes() const {
    std::lock_guard lock(mutex_);
    return bytes_;
}

std::size_t AssetStore::entries() const {
    std::lock_guard lock(mutex_);
    return slots_.size();
}

} // namespace dot3::server
