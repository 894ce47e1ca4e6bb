#include "oracle.hpp"

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace dot3::test {

namespace {

// The soup the oracle reads (mikktspace_oracle.js): corner count, then positions, normals and
// MikkTSpace texture coordinates (u, 1 - v), each in index order.
std::vector<char> soup_record(const TestMesh &m) {
    const std::uint32_t n = std::uint32_t(m.indices.size());
    std::vector<char> bytes(4 + std::size_t(n) * 32);
    char *out = bytes.data();
    std::memcpy(out, &n, 4);
    out += 4;
    for (std::uint32_t i : m.indices) {
        std::memcpy(out, &m.positions[i * 3], 12);
        out += 12;
    }
    for (std::uint32_t i : m.indices) {
        std::memcpy(out, &m.normals[i * 3], 12);
        out += 12;
    }
    for (std::uint32_t i : m.indices) {
        const float st[2] = {m.uvs[i * 2], 1.0f - m.uvs[i * 2 + 1]};
        std::memcpy(out, st, 8);
        out += 8;
    }
    return bytes;
}

} // namespace

std::vector<float> reference_mikktspace(const TestMesh &m, std::string &error, double *millis) {
    char in_path[] = "/tmp/dot3-mikk-in-XXXXXX";
    char out_path[] = "/tmp/dot3-mikk-out-XXXXXX";
    close(mkstemp(in_path));
    close(mkstemp(out_path));
    {
        const std::vector<char> record = soup_record(m);
        std::ofstream out(in_path, std::ios::binary);
        out.write(record.data(), std::streamsize(record.size()));
    }
    const std::string log_path = std::string(out_path) + ".log";
    const std::string command = std::string("node ") +
                                DOT3_SOURCE_DIR "/tests/tools/mikktspace_oracle.js " + in_path +
                                " " + out_path + " 2>" + log_path;
    const int rc = std::system(command.c_str());
    std::vector<float> tangents;
    std::ifstream log(log_path);
    std::stringstream log_text;
    log_text << log.rdbuf();
    if (rc != 0) {
        error = "node mikktspace_oracle.js failed: " + log_text.str();
    } else {
        std::ifstream in(out_path, std::ios::binary);
        tangents.resize(m.indices.size() * 4);
        in.read(reinterpret_cast<char *>(tangents.data()), std::streamsize(tangents.size() * 4));
        if (!in) {
            error = "the oracle wrote too little";
            tangents.clear();
        }
        if (millis != nullptr) {
            const std::string s = log_text.str();
            const auto at = s.find(" in ");
            *millis = at == std::string::npos ? 0 : std::atof(s.c_str() + at + 4);
        }
    }
    unlink(in_path);
    unlink(out_path);
    unlink(log_path.c_str());
    return tangents;
}

ReferenceServer::ReferenceServer() {
    // A write to a node that has died must fail with EPIPE, not end the test binary.
    std::signal(SIGPIPE, SIG_IGN);
    int down[2], up[2];
    if (pipe(down) != 0) {
        return;
    }
    if (pipe(up) != 0) {
        close(down[0]);
        close(down[1]);
        return;
    }
    pid_ = fork();
    if (pid_ == 0) {
        dup2(down[0], 0);
        dup2(up[1], 1);
        close(down[0]);
        close(down[1]);
        close(up[0]);
        close(up[1]);
        execlp("node", "node", DOT3_SOURCE_DIR "/tests/tools/mikktspace_oracle.js", "--serve",
               static_cast<char *>(nullptr));
        _exit(127);
    }
    close(down[0]);
    close(up[1]);
    to_node_ = down[1];
    from_node_ = up[0];
    if (pid_ < 0) {
        close_pipes();
    }
}

ReferenceServer::~ReferenceServer() {
    close_pipes();
}

void ReferenceServer::close_pipes() {
    if (to_node_ >= 0) {
        close(to_node_); // node ends when its stdin closes
        to_node_ = -1;
    }
    if (from_node_ >= 0) {
        close(from_node_);
        from_node_ = -1;
    }
    if (pid_ > 0) {
        int status = 0;
        waitpid(pid_, &status, 0);
        pid_ = -1;
    }
}

std::vector<float> ReferenceServer::tangents(const TestMesh &m, std::string &error) {
    if (to_node_ < 0) {
        error = "the reference server is not running (node mikktspace_oracle.js --serve)";
        return {};
    }
    const std::vector<char> record = soup_record(m);
    for (std::size_t done = 0; done < record.size();) {
        const ssize_t n = write(to_node_, record.data() + done, record.size() - done);
        if (n <= 0) {
            error = "writing to node mikktspace_oracle.js --serve failed";
            close_pipes();
            return {};
        }
        done += std::size_t(n);
    }
    std::vector<float> tangents(m.indices.size() * 4);
    char *in = reinterpret_cast<char *>(tangents.data());
    const std::size_t want = tangents.size() * 4;
    for (std::size_t got = 0; got < want;) {
        const ssize_t n = read(from_node_, in + got, want - got);
        if (n <= 0) {
            error = "node mikktspace_oracle.js --serve answered short (it died?)";
            close_pipes();
            return {};
        }
        got += std::size_t(n);
    }
    return tangents;
}

nlohmann::json khronos_report(const std::vector<std::uint8_t> &glb) {
    char path[] = "/tmp/dot3-validate-XXXXXX";
    const int fd = mkstemp(path);
    (void)!write(fd, glb.data(), glb.size());
    close(fd);
    const std::string command =
        std::string("node ") + DOT3_SOURCE_DIR "/tests/tools/validate_gltf.js " + path;
    std::string out;
    if (FILE *p = popen(command.c_str(), "r")) {
        char buf[4096];
        while (std::size_t n = fread(buf, 1, sizeof buf, p)) {
            out.append(buf, n);
        }
        pclose(p);
    }
    std::remove(path);
    return nlohmann::json::parse(out, nullptr, false);
}

} // namespace dot3::test
