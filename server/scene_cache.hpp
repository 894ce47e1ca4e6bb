#pragma once
// Loaded scenes and their prepared geometry, kept between requests for the same asset: a preview
// re-rendered with another light, camera or size, or thumbnails of one asset at several sizes,
// skip parsing, image decoding and the texture-space bases. Results are the same bytes as an
// uncached render (the same functions, on the same inputs). Bounded in entries and bytes; least
// recently used first out.

#include "dot3/render.hpp"

#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>

namespace dot3::server {

class SceneCache {
  public:
    struct Entry {
        JobInput key;           ///< everything but params, compared in full on a hit
        std::string asset;      ///< a stored asset's id (key empty): found by this alone
        SceneDocument document; ///< the scene and the document's options (no overrides)
        std::size_t bytes = 0;
        bool in_cache = false; ///< guarded by the cache's mutex
        std::mutex mutex;      ///< guards geometries
        std::map<std::pair<int, bool>, std::shared_ptr<const PreparedGeometry>> geometries;
    };

    SceneCache(std::size_t max_entries, std::size_t max_bytes)
        : max_entries_(max_entries), max_bytes_(max_bytes) {}

    /// The job's scene, loaded now (within `limits`, its budget and deadline) or earlier. With
    /// max_bytes 0 nothing is kept; failures are never kept.
    Result<std::shared_ptr<Entry>> scene(const JobInput &job, const LoadLimits &limits);
    /// The scene of stored asset `id` (asset_store.hpp), found by its id alone: a warm render by
    /// id neither reads nor hashes the model. On a miss `input` gives the model (nullptr: the
    /// asset is gone, nothing is returned and nothing kept) and its scene is loaded as scene()
    /// does. The id is a hash of the content, so entries may serve every scope holding it.
    Result<std::shared_ptr<Entry>>
    asset_scene(const std::string &id,
                const std::function<std::shared_ptr<const JobInput>()> &input,
                const LoadLimits &limits);
    /// The entry's geometry for a basis choice, computed once (stopping at budget.deadline).
    Result<std::shared_ptr<const PreparedGeometry>>
    geometry(Entry &entry, BasisChoice basis, bool anisotropic, const Budget &budget);

    std::size_t hits() const { return hits_; }
    std::size_t misses() const { return misses_; }

  private:
    /// The cached entry with this hash that `same` accepts, moved to the front; counts the hit
    /// or miss.
    std::shared_ptr<Entry> lookup(std::uint64_t hash,
                                  const std::function<bool(const Entry &)> &same);
    void insert_locked(std::uint64_t hash, const std::shared_ptr<Entry> &entry);
    void evict_locked();
    std::size_t max_entries_, max_bytes_;
    std::mutex mutex_;
    std::list<std::pair<std::uint64_t, std::shared_ptr<Entry>>> lru_; ///< front: most recent
    std::size_t bytes_ = 0;
    std::size_t hits_ = 0, misses_ = 0;
};

/// A fast 64-bit hash of a job's identity (kind, body, scene part, files), 8 bytes a step.
std::uint64_t job_hash(const JobInput &job);

} // namespace dot3::server
