#include "scene_cache.hpp"

#include <cstring>

namespace dot3::server {

namespace {

std::uint64_t mix_bytes(std::uint64_t h, const void *data, std::size_t n) {
    const auto *p = static_cast<const unsigned char *>(data);
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        std::uint64_t w;
        std::memcpy(&w, p + i, 8);
        h = (h ^ w) * 0x9E3779B97F4A7C15ull;
        h ^= h >> 32;
    }
    std::uint64_t tail = 0;
    if (n > i) { // an empty body (a stored asset's request) may have no data pointer at all
        std::memcpy(&tail, p + i, n - i);
    }
    h = (h ^ tail ^ (std::uint64_t(n) << 56)) * 0x9E3779B97F4A7C15ull;
    return h ^ (h >> 29);
}

// The variant parameter: it chooses the scene's materials when the scene loads.
std::string_view variant_param(const JobInput &job) {
    auto it = job.params.find("variant");
    return it == job.params.end() ? std::string_view("\n") : std::string_view(it->second);
}

bool same_identity(const JobInput &a, const JobInput &b) {
    return a.kind == b.kind && a.body == b.body && a.scene == b.scene && a.files == b.files &&
           variant_param(a) == variant_param(b);
}

std::size_t scene_bytes(const SceneDocument &d, const JobInput &key) {
    std::size_t n = key.body.size() + (key.scene ? key.scene->size() : 0);
    for (const auto &[name, data] : key.files) {
        n += name.size() + data.size();
    }
    for (const auto &t : d.scene.textures) {
        n += t.image.rgba.size();
    }
    if (d.options.environment_image) {
        n += d.options.environment_image->rgb.size() * sizeof(float);
    }
    for (const auto &p : d.scene.primitives) {
        n += (p.positions.size() + p.normals.size() + p.tangents.size()) * 4 + p.indices.size() * 4;
        for (const auto &uv : p.uvs) {
            n += uv.size() * 4;
        }
    }
    return n;
}

} // namespace

std::uint64_t job_hash(const JobInput &job) {
    std::uint64_t h = 0xcbf29ce484222325ull ^ std::uint64_t(job.kind);
    h = mix_bytes(h, job.body.data(), job.body.size());
    const std::string_view variant = variant_param(job);
    h = mix_bytes(h ^ 0x7a, reinterpret_cast<const std::uint8_t *>(variant.data()), variant.size());
    if (job.scene) {
        h = mix_bytes(h ^ 0x5c, job.scene->data(), job.scene->size());
    }
    for (const auto &[name, data] : job.files) {
        h = mix_bytes(h ^ 0xf1, name.data(), name.size());
        h = mix_bytes(h, data.data(), data.size());
    }
    return h;
}

std::shared_ptr<SceneCache::Entry>
SceneCache::lookup(std::uint64_t hash, const std::function<bool(const Entry &)> &same) {
    std::lock_guard lock(mutex_);
    for (auto it = lru_.begin(); it != lru_.end(); ++it) {
        if (it->first == hash && same(*it->second)) {
            lru_.splice(lru_.begin(), lru_, it);
            ++hits_;
            return lru_.front().second;
        }
    }
    ++misses_;
    return nullptr;
}

Result<std::shared_ptr<SceneCache::Entry>> SceneCache::scene(const JobInput &job,
                                                             const LoadLimits &limits) {
    const std::uint64_t hash = job_hash(job);
    if (auto hit = lookup(
            hash, [&](const Entry &e) { return e.asset.empty() && same_identity(e.key, job); })) {
        return hit;
    }
    auto doc = load_job_scene(job, limits);
    if (!doc) {
        return doc.error();
    }
    auto entry = std::make_shared<Entry>();
    entry->key.kind = job.kind;
    entry->key.body = job.body;
    entry->key.scene = job.scene;
    entry->key.files = job.files;
    if (auto v = job.params.find("variant"); v != job.params.end()) {
        entry->key.params.insert(*v);
    }
    entry->document = std::move(doc.value());
    entry->bytes = scene_bytes(entry->document, entry->key);
    std::lock_guard lock(mutex_);
    insert_locked(hash, entry);
    return entry;
}

Result<std::shared_ptr<SceneCache::Entry>>
SceneCache::asset_scene(const std::string &id,
                        const std::function<std::shared_ptr<const JobInput>()> &input,
                        const LoadLimits &limits) {
    const std::uint64_t hash = mix_bytes(0xa55e7ull, id.data(), id.size());
    if (auto hit = lookup(hash, [&](const Entry &e) { return e.asset == id; })) {
        return hit;
    }
    const std::shared_ptr<const JobInput> job = input();
    if (!job) {
        return Error{ErrorCode::invalid_argument, "the asset is no longer stored"};
    }
    auto doc = load_job_scene(*job, limits);
    if (!doc) {
        return doc.error();
    }
    // An environment stored with the model is part of the asset (and of its id): decoded once,
    // it lights every render of it unless a request sends its own.
    if (auto s = apply_job_environment(doc->options, *job, limits); !s) {
        return s.error();
    }
    auto entry = std::make_shared<Entry>();
    entry->asset = id;
    entry->document = std::move(doc.value());
    entry->bytes = scene_bytes(entry->document, entry->key);
    std::lock_guard lock(mutex_);
    insert_locked(hash, entry);
    return entry;
}

void SceneCache::insert_locked(std::uint64_t hash, const std::shared_ptr<Entry> &entry) {
    if (max_bytes_ == 0 || max_entries_ == 0 || entry->bytes > max_bytes_) {
        return; // used for this request only
    }
    entry->in_cache = true;
    lru_.emplace_front(hash, entry);
    bytes_ += entry->bytes;
    evict_locked();
}

void SceneCache::evict_locked() {
    while (!lru_.empty() && (lru_.size() > max_entries_ || bytes_ > max_bytes_)) {
        bytes_ -= lru_.back().second->bytes;
        lru_.back().second->in_cache = false;
        lru_.pop_back();
    }
}

Result<std::shared_ptr<const PreparedGeometry>>
SceneCache::geometry(Entry &entry, BasisChoice basis, bool anisotropic, const Budget &budget) {
    const auto key = std::make_pair(int(basis), anisotropic);
    {
        std::lock_guard lock(entry.mutex);
        if (auto it = entry.geometries.find(key); it != entry.geometries.end()) {
            return it->second;
        }
    }
    auto g = prepare_geometry(entry.document.scene, basis, anisotropic, nullptr, budget);
    if (!g) {
        return g.error();
    }
    std::lock_guard lock(entry.mutex);
    if (!entry.geometries.emplace(key, *g).second) {
        return entry.geometries.at(key); // another worker got there first
    }
    std::lock_guard cache_lock(mutex_);
    entry.bytes += geometry_bytes(**g);
    if (entry.in_cache) {
        bytes_ += geometry_bytes(**g);
        evict_locked();
    }
    return g.value();
}

} // namespace dot3::server
