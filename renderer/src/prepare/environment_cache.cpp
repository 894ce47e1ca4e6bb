// The on-disk cache of prefiltered environments and the DFG table (environment_cache.hpp).

#include "prepare/environment_cache.hpp"

#include <fcntl.h>
#include <link.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>

namespace dot3::detail {

namespace {

// Bumped when the file layout changes (the build identity covers changes in what is computed).
constexpr std::uint32_t kFormatVersion = 1;
constexpr std::array<char, 8> kMagic{'D', 'O', 'T', '3', 'C', 'A', 'C', 'H'};
constexpr std::size_t kMaxFiles = 16;

struct Header {
    std::array<char, 8> magic;
    std::uint32_t version;
    std::uint32_t reserved;
    std::uint64_t key;      // the caller's key mixed with the build identity
    std::uint64_t count;    // floats after the header
    std::uint64_t checksum; // of those floats' bytes
};
static_assert(sizeof(Header) == 40);

// SplitMix64's finalizer: a cheap full-avalanche mix of one word.
std::uint64_t mix64(std::uint64_t x) {
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

// A checksum of `n` bytes, four independent lanes of 64-bit words so that a 2 MB file is hashed
// in well under a millisecond (it catches truncation and corruption; the directory's ownership
// is what keeps out a hostile writer).
std::uint64_t checksum(const void *data, std::size_t n) {
    const auto *p = static_cast<const unsigned char *>(data);
    std::array<std::uint64_t, 4> lane{1, 2, 3, 4};
    std::size_t i = 0;
    for (; i + 32 <= n; i += 32) {
        for (std::size_t k = 0; k < 4; ++k) {
            std::uint64_t w;
            std::memcpy(&w, p + i + k * 8, 8);
            lane[k] = (lane[k] ^ w) * 0x9e3779b97f4a7c15ull;
            lane[k] = (lane[k] << 31) | (lane[k] >> 33);
        }
    }
    std::uint64_t h = mix64(n);
    for (; i < n; ++i) {
        h = (h ^ p[i]) * 0x100000001b3ull;
    }
    for (const std::uint64_t l : lane) {
        h = mix64(h ^ l);
    }
    return h;
}

std::uint64_t file_key(std::uint64_t key) {
    return mix64(key ^ mix64(build_identity() ^ kFormatVersion));
}

// The GNU build id note of the loaded object holding `address`, hashed; 0 where there is none.
std::uint64_t build_id_of(const void *address) {
    struct Search {
        std::uintptr_t address;
        std::uint64_t id;
    } search{reinterpret_cast<std::uintptr_t>(address), 0};
    dl_iterate_phdr(
        [](dl_phdr_info *info, std::size_t, void *data) {
            auto &s = *static_cast<Search *>(data);
            bool holds = false;
            for (int i = 0; i < info->dlpi_phnum; ++i) {
                const ElfW(Phdr) &ph = info->dlpi_phdr[i];
                const std::uintptr_t start = info->dlpi_addr + ph.p_vaddr;
                holds = holds || (ph.p_type == PT_LOAD && s.address >= start &&
                                  s.address < start + ph.p_memsz);
            }
            if (!holds) {
                return 0;
            }
            for (int i = 0; i < info->dlpi_phnum; ++i) {
                const ElfW(Phdr) &ph = info->dlpi_phdr[i];
                if (ph.p_type != PT_NOTE) {
                    continue;
                }
                // The loader hands out the object's base as an integer; the note is mapped there.
                const std::uintptr_t note_at = info->dlpi_addr + ph.p_vaddr;
                const auto *at = reinterpret_cast<const unsigned char *>(note_at); // NOLINT
                const unsigned char *end = at + ph.p_memsz;
                while (at + sizeof(ElfW(Nhdr)) <= end) {
                    ElfW(Nhdr) note;
                    std::memcpy(&note, at, sizeof note);
                    const unsigned char *name = at + sizeof note;
                    const unsigned char *desc = name + ((note.n_namesz + 3) & ~3u);
                    if (desc + note.n_descsz > end) {
                        break;
                    }
                    if (note.n_type == NT_GNU_BUILD_ID && note.n_namesz == 4 &&
                        std::memcmp(name, "GNU", 4) == 0) {
                        s.id = checksum(desc, note.n_descsz) | 1;
                        return 1;
                    }
                    at = desc + ((note.n_descsz + 3) & ~3u);
                }
            }
            return 1;
        },
        &search);
    return search.id;
}

bool truthy(const char *value) {
    if (value == nullptr) {
        return false;
    }
    const std::string v(value);
    return v == "1" || v == "true" || v == "yes";
}

// Reads exactly n bytes (false at an early end or an error).
bool read_all(int fd, void *data, std::size_t n) {
    auto *p = static_cast<unsigned char *>(data);
    while (n > 0) {
        const ssize_t got = ::read(fd, p, n);
        if (got <= 0) {
            if (got < 0 && errno == EINTR) {
                continue;
            }
            return false;
        }
        p += got;
        n -= std::size_t(got);
    }
    return true;
}

bool write_all(int fd, const void *data, std::size_t n) {
    const auto *p = static_cast<const unsigned char *>(data);
    while (n > 0) {
        const ssize_t put = ::write(fd, p, n);
        if (put < 0) {
            if (errno == EINTR) {
                continue;
            }
            return false;
        }
        p += put;
        n -= std::size_t(put);
    }
    return true;
}

// Keeps the newest kMaxFiles cache files, and removes temporary files a killed writer left
// more than an hour ago.
void prune(const std::filesystem::path &dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    std::vector<std::pair<fs::file_time_type, fs::path>> files;
    const auto now = fs::file_time_type::clock::now();
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const fs::path &p = it->path();
        const std::string name = p.filename().string();
        if (!it->is_regular_file(ec)) {
            continue;
        }
        const auto when = it->last_write_time(ec);
        if (ec) {
            continue;
        }
        if (name.rfind(".tmp-", 0) == 0) {
            if (now - when > std::chrono::hours(1)) {
                fs::remove(p, ec);
            }
        } else if (p.extension() == ".bin") {
            files.emplace_back(when, p);
        }
    }
    if (files.size() <= kMaxFiles) {
        return;
    }
    std::sort(files.begin(), files.end());
    for (std::size_t i = 0; i + kMaxFiles < files.size(); ++i) {
        fs::remove(files[i].second, ec);
    }
}

} // namespace

std::uint64_t build_identity() {
    static const std::uint64_t kId = build_id_of(reinterpret_cast<const void *>(&build_id_of));
    return kId;
}

std::optional<std::filesystem::path> cache_directory() {
    if (truthy(std::getenv("DOT3_CACHE_DISABLE"))) {
        return std::nullopt;
    }
    std::filesystem::path dir;
    if (const char *d = std::getenv("DOT3_CACHE_DIR"); d != nullptr && d[0] == '/') {
        dir = d;
    } else if (const char *x = std::getenv("XDG_CACHE_HOME"); x != nullptr && x[0] == '/') {
        dir = std::filesystem::path(x) / "dot3";
    } else if (const char *h = std::getenv("HOME"); h != nullptr && h[0] == '/') {
        dir = std::filesystem::path(h) / ".cache" / "dot3";
    } else {
        return std::nullopt;
    }
    if (::mkdir(dir.c_str(), 0700) != 0 && errno == ENOENT) {
        // Its parents (~/.cache) may be missing too; they get the default mode, the cache 0700.
        std::error_code ec;
        std::filesystem::create_directories(dir.parent_path(), ec);
        ::mkdir(dir.c_str(), 0700);
    }
    struct stat st {};
    if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != ::geteuid() ||
        (st.st_mode & (S_IWGRP | S_IWOTH)) != 0) {
        return std::nullopt;
    }
    return dir;
}

std::filesystem::path cached_file(const std::filesystem::path &dir, std::string_view name,
                                  std::uint64_t key) {
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(file_key(key)));
    return dir / (std::string(name) + "-" + hex + ".bin");
}

std::optional<std::vector<float>> read_cached_floats(const std::filesystem::path &dir,
                                                     std::string_view name, std::uint64_t key,
                                                     std::size_t count) {
    if (build_identity() == 0) {
        return std::nullopt; // no way to tell this build's files from another's
    }
    const std::filesystem::path path = cached_file(dir, name, key);
    // O_NOFOLLOW: a link planted in the directory is not followed; O_NONBLOCK: a FIFO does not
    // hang the open (fstat then refuses it).
    const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) {
        return std::nullopt;
    }
    std::optional<std::vector<float>> out;
    struct stat st {};
    Header header{};
    std::vector<float> values(count);
    const std::size_t bytes = count * sizeof(float);
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_uid == ::geteuid() &&
        std::uint64_t(st.st_size) == sizeof header + bytes &&
        read_all(fd, &header, sizeof header) && header.magic == kMagic &&
        header.version == kFormatVersion && header.key == file_key(key) && header.count == count &&
        read_all(fd, values.data(), bytes) && header.checksum == checksum(values.data(), bytes) &&
        std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); })) {
        out = std::move(values);
    }
    ::close(fd);
    return out;
}

bool write_cached_floats(const std::filesystem::path &dir, std::string_view name, std::uint64_t key,
                         const std::vector<float> &values) {
    if (build_identity() == 0) {
        return false;
    }
    const std::filesystem::path path = cached_file(dir, name, key);
    std::string temporary = (dir / (".tmp-" + path.filename().string() + "-XXXXXX")).string();
    const int fd = ::mkstemp(temporary.data()); // mode 0600, a name no one else holds
    if (fd < 0) {
        return false;
    }
    const std::size_t bytes = values.size() * sizeof(float);
    const Header header{kMagic,        kFormatVersion, 0,
                        file_key(key), values.size(),  checksum(values.data(), bytes)};
    bool written = write_all(fd, &header, sizeof header) && write_all(fd, values.data(), bytes);
    written = ::close(fd) == 0 && written;
    if (!written || ::rename(temporary.c_str(), path.c_str()) != 0) {
        ::unlink(temporary.c_str());
        return false;
    }
    prune(dir);
    return true;
}

} // namespace dot3::detail
