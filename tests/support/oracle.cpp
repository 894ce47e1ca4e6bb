#include "oracle.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace dot3::test {

std::vector<float> reference_mikktspace(const TestMesh &m, std::string &error, double *millis) {
    char in_path[] = "/tmp/dot3-mikk-in-XXXXXX";
    char out_path[] = "/tmp/dot3-mikk-out-XXXXXX";
    close(mkstemp(in_path));
    close(mkstemp(out_path));
    {
        std::ofstream out(in_path, std::ios::binary);
        const std::uint32_t n = std::uint32_t(m.indices.size());
        out.write(reinterpret_cast<const char *>(&n), 4);
        for (std::uint32_t i : m.indices) {
            out.write(reinterpret_cast<const char *>(&m.positions[i * 3]), 12);
        }
        for (std::uint32_t i : m.indices) {
            out.write(reinterpret_cast<const char *>(&m.normals[i * 3]), 12);
        }
        for (std::uint32_t i : m.indices) {
            const float st[2] = {m.uvs[i * 2], 1.0f - m.uvs[i * 2 + 1]};
            out.write(reinterpret_cast<const char *>(st), 8);
        }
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

} // namespace dot3::test
