#include "inputs.hpp"

#include "dot3/uri.hpp"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>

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

Status write_pieces(const std::string &path, GlbPieces pieces) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) {
        return Error{ErrorCode::io_failed, "cannot write '" + path + "': " + std::strerror(errno)};
    }
    std::vector<iovec> pending;
    for (const auto &piece : pieces) {
        if (!piece.empty()) {
            // writev only reads the bytes; iovec's pointer is not const.
            pending.push_back({const_cast<std::uint8_t *>(piece.data()), piece.size()});
        }
    }
    std::size_t next = 0;
    while (next < pending.size()) {
        const int count = int(std::min<std::size_t>(pending.size() - next, IOV_MAX));
        const ssize_t n = ::writev(fd, &pending[next], count);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n <= 0) {
            const std::string why = n < 0 ? std::strerror(errno) : "nothing written";
            ::close(fd);
            return Error{ErrorCode::io_failed, "cannot write '" + path + "': " + why};
        }
        // Skip what was written, which may end inside a piece.
        auto left = std::size_t(n);
        while (next < pending.size() && left >= pending[next].iov_len) {
            left -= pending[next].iov_len;
            ++next;
        }
        if (left > 0) {
            pending[next].iov_base = static_cast<std::uint8_t *>(pending[next].iov_base) + left;
            pending[next].iov_len -= left;
        }
    }
    if (::close(fd) != 0) {
        return Error{ErrorCode::io_failed, "cannot write '" + path + "': " + std::strerror(errno)};
    }
    return Ok{};
}

Result<MappedFile> MappedFile::open(const std::string &path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        return Error{ErrorCode::io_failed, "cannot read '" + path + "': " + std::strerror(errno)};
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        return Error{ErrorCode::io_failed, "cannot read '" + path + "': not a regular file"};
    }
    if (std::uintmax_t(st.st_size) > (std::uintmax_t(1) << 31)) {
        ::close(fd);
        return Error{ErrorCode::too_large, "'" + path + "' is too large"};
    }
    MappedFile f;
    f.size_ = std::size_t(st.st_size);
    if (f.size_ > 0) {
        void *p = ::mmap(nullptr, f.size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
        if (p == MAP_FAILED) {
            const std::string why = std::strerror(errno);
            ::close(fd);
            return Error{ErrorCode::io_failed, "cannot read '" + path + "': " + why};
        }
        f.data_ = static_cast<const std::uint8_t *>(p);
    }
    ::close(fd); // the mapping keeps the file
    return f;
}

void MappedFile::release_pages() const {
    if (data_ != nullptr) {
        // A read-only private mapping of an unchanged file: its pages come back from the file.
        ::madvise(const_cast<std::uint8_t *>(data_), size_, MADV_DONTNEED);
    }
}

MappedFile::MappedFile(MappedFile &&other) noexcept
    : data_(std::exchange(other.data_, nullptr)), size_(std::exchange(other.size_, 0)) {}

MappedFile &MappedFile::operator=(MappedFile &&other) noexcept {
    if (this != &other) {
        if (data_ != nullptr) {
            ::munmap(const_cast<std::uint8_t *>(data_), size_);
        }
        data_ = std::exchange(other.data_, nullptr);
        size_ = std::exchange(other.size_, 0);
    }
    return *this;
}

MappedFile::~MappedFile() {
    if (data_ != nullptr) {
        ::munmap(const_cast<std::uint8_t *>(data_), size_);
    }
}

bool same_file(const std::string &a, const std::string &b) {
    struct stat sa {
    }, sb{};
    return ::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0 && sa.st_dev == sb.st_dev &&
           sa.st_ino == sb.st_ino;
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
