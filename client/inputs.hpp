#pragma once
// Turns the CLI's INPUT (a .glb, a .gltf with its files beside it, or a scene .json) into the
// same JobInput the server builds from a request.

#include "dot3/render.hpp"
#include "dot3/tangents.hpp"

#include <span>
#include <string>

namespace dot3::client {

/// Reads INPUT and, for a .gltf, the files its URIs name from its folder (only relative names
/// inside that folder; the loader checks every URI again). `scene_file` is --scene's document.
Result<JobInput> read_input(const std::string &path, const std::string &scene_file);

/// Reads a whole file (io_failed naming it).
Result<std::vector<std::uint8_t>> read_file(const std::string &path);

/// Writes a whole file (io_failed naming it).
Status write_file(const std::string &path, const std::vector<std::uint8_t> &bytes);

/// Writes `pieces` back to back as the whole file, in one pass (writev), replacing it.
Status write_pieces(const std::string &path, GlbPieces pieces);

/// A file mapped read-only for as long as this lives, so a large input is read where the page
/// cache holds it instead of copied. Move-only.
class MappedFile {
  public:
    /// Maps `path` (io_failed naming it; too_large past 2 GiB, as read_file).
    static Result<MappedFile> open(const std::string &path);
    MappedFile(MappedFile &&other) noexcept;
    MappedFile &operator=(MappedFile &&other) noexcept;
    MappedFile(const MappedFile &) = delete;
    MappedFile &operator=(const MappedFile &) = delete;
    ~MappedFile();
    std::span<const std::uint8_t> bytes() const { return {data_, size_}; }
    /// Drops the mapped pages from this process's memory (the page cache keeps the file); a
    /// later read of bytes() maps them in again from the file.
    void release_pages() const;

  private:
    MappedFile() = default;
    const std::uint8_t *data_ = nullptr;
    std::size_t size_ = 0;
};

/// Whether two paths name one existing file (the same device and inode).
bool same_file(const std::string &a, const std::string &b);

} // namespace dot3::client
