// libFuzzer target: the request body decoder (server/body.cpp), multipart/form-data above all,
// and the query string parser. The input's first line is the Content-Type header value, the
// rest the body. A crash, a sanitizer report or a broken invariant (trap) is a bug; errors are
// expected.

#include "body.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    const std::string_view in(reinterpret_cast<const char *>(data), size);
    const auto eol = in.find('\n');
    const std::string_view type =
        eol == std::string_view::npos ? "multipart/form-data; boundary=XyZ" : in.substr(0, eol);
    const std::string body(eol == std::string_view::npos ? in : in.substr(eol + 1));
    auto job = dot3::server::decode_body(type, body);
    if (job) {
        // Every part is a piece of the body: nothing decoded is larger than what came in.
        std::size_t total = job->body.size() + (job->scene ? job->scene->size() : 0);
        for (const auto &[name, bytes] : job->files) {
            total += bytes.size();
        }
        if (total > body.size())
            __builtin_trap();
    }
    // The same bytes as a query string.
    (void)dot3::server::parse_query(in.substr(0, 512));
    return 0;
}
