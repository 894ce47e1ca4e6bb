#pragma once
// The on-disk cache of what a cold process would otherwise compute before its first pbr draw:
// the prefiltered environments (the built-in neutral studio, user images by content) and the
// DFG table. A file is an array of floats behind a header naming what it holds, for which build
// of dot3; anything that does not match exactly (size, header, key, checksum, a non-finite
// value) is ignored and recomputed. docs/shading.md, "The environment cache", is the user's
// side: where it lives and the variables that move or disable it.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string_view>
#include <vector>

namespace dot3::detail {

/// The cache's directory, made (mode 0700) if missing: $DOT3_CACHE_DIR, else
/// $XDG_CACHE_HOME/dot3, else $HOME/.cache/dot3 (relative values are ignored, as Mesa's shader
/// cache does). nullopt, and nothing is read or written, where DOT3_CACHE_DISABLE is 1, true or
/// yes, where no absolute place is named, where the directory cannot be made, or where it is
/// not a directory owned by this user that no one else may write to (a hostile cache could
/// otherwise feed a render).
std::optional<std::filesystem::path> cache_directory();

/// A 64-bit identity of the running dot3 build (its GNU build id, hashed), 0 where it has none:
/// a cache file written by another build is never read, since that build may compute
/// differently. Computed once.
std::uint64_t build_identity();

/// The floats stored under (`name`, `key`) in `dir`: exactly `count` of them, written by this
/// build, intact and finite; otherwise nullopt. `name` is a short [a-z-] word naming the kind.
std::optional<std::vector<float>> read_cached_floats(const std::filesystem::path &dir,
                                                     std::string_view name, std::uint64_t key,
                                                     std::size_t count);

/// Stores `values` under (`name`, `key`) in `dir`: written to a temporary file there and renamed
/// over the old one, so a reader sees a whole file or none and concurrent writers (of the same
/// bytes) do not interleave. Keeps at most 16 cache files in `dir`, removing the oldest. false
/// where it could not be written (the render goes on without it).
bool write_cached_floats(const std::filesystem::path &dir, std::string_view name, std::uint64_t key,
                         const std::vector<float> &values);

/// The floats stored under (`name`, `key`) where `dir` holds them (`count` of them), else
/// `compute()`'s, stored in `dir` for the next process; without `dir`, `compute()`'s alone.
template <class Compute>
std::vector<float> cached_floats(const std::optional<std::filesystem::path> &dir,
                                 std::string_view name, std::uint64_t key, std::size_t count,
                                 Compute compute) {
    if (!dir) {
        return compute();
    }
    if (auto values = read_cached_floats(*dir, name, key, count)) {
        return std::move(*values);
    }
    std::vector<float> values = compute();
    (void)write_cached_floats(*dir, name, key, values);
    return values;
}

/// The path (`name`, `key`) is stored at in `dir` (tests corrupt it).
std::filesystem::path cached_file(const std::filesystem::path &dir, std::string_view name,
                                  std::uint64_t key);

} // namespace dot3::detail
