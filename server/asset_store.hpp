#pragma once
// Stored assets (/v1/assets): models uploaded once and rendered, linted or given tangents by id
// many times. A per-replica cache, keyed by the SHA-256 of the canonical upload (asset_id) within
// a scope (the client's Authorization, as async jobs' Idempotency-Keys are scoped), bounded in
// bytes and entries with the least recently used out first; in memory, or in a directory that a
// restarted dot3d reads back. docs/http-api.md ("Stored assets") documents the protocol.

#include "asset_id.hpp"

#include "dot3/render.hpp"

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

namespace dot3::server {

/// What GET /v1/assets/{id} says of a stored asset.
struct AssetInfo {
    std::string id;
    std::string kind;      ///< "glb", "gltf", "scene" (a scene document) or "multipart"
    std::size_t bytes = 0; ///< of the canonical upload: what the store's byte bound counts
    std::string stored;    ///< when this replica stored it, ISO 8601 UTC
    /// Triangles of the loaded scene; none when the model does not load (an unusable model is
    /// kept, so that /v1/lint?asset= reports why).
    std::optional<std::size_t> triangles;
};

class AssetStore {
  public:
    struct Options {
        std::size_t max_bytes = 256u << 20; ///< canonical bytes held at most, all scopes together
        std::size_t max_entries = 1000;     ///< assets held at most
        std::string directory; ///< "" keeps assets in memory; else one file per asset in it
    };

    explicit AssetStore(Options options);

    /// A directory store reads back what a previous dot3d left there (the most recently stored
    /// first in, and so last out), dropping what is over the bounds. io_failed when the
    /// directory cannot be made or read. A memory store has nothing to open.
    Status open();

    /// The asset's metadata, marking it used; nothing when this scope holds no such asset.
    std::optional<AssetInfo> find(std::string_view scope, std::string_view id);

    /// The asset's model (held in memory, or read back from its file); nothing when this scope
    /// holds no such asset (or its file is gone). Marks it used.
    std::shared_ptr<const JobInput> input(std::string_view scope, std::string_view id);

    /// Stores an asset (params of `input` are ignored), evicting the least recently used until
    /// it fits. too_large naming --asset-store-mb or --asset-store-entries when it alone is over
    /// the budget; io_failed when its file cannot be written. Storing an id already held only
    /// marks it used.
    Status put(std::string_view scope, AssetInfo info, std::shared_ptr<const JobInput> input);

    /// too_large (as put() says it) when an asset of `bytes` could never be stored.
    Status check_fits(std::size_t bytes) const;

    /// Removes an asset; false when this scope holds no such asset.
    bool erase(std::string_view scope, std::string_view id);

    std::size_t bytes() const;
    std::size_t entries() const;

  private:
    struct Slot {
        AssetInfo info;
        std::shared_ptr<const JobInput> input; ///< null in a directory store: read from the file
        std::list<std::string>::iterator lru;
    };
    std::string path_of(const std::string &key) const;
    void evict_locked(std::size_t room_bytes);
    void drop_locked(std::unordered_map<std::string, Slot>::iterator it);

    Options options_;
    mutable std::mutex mutex_;
    std::list<std::string> lru_; ///< keys ("scope/id"), front: most recently used
    std::unordered_map<std::string, Slot> slots_;
    std::size_t bytes_ = 0;
};

} // namespace dot3::server
