#pragma once
// The CLI's HTTP client for --server: one request, with bounded retries on 429 and 503 that
// honour Retry-After (with jitter).

#include "dot3/render.hpp"

#include <string>

namespace dot3::client {

struct HttpReply {
    int status = 0;
    std::string body;
    std::string content_type;
};

/// POSTs the job to SERVER/PATH (e.g. "/v1/render") with its params as the query: a JSON body,
/// a GLB, or multipart for a glTF with files or a separate scene document. Retries 429/503 up to
/// `attempts` times. Errors: io_failed (network) with a message naming the server.
Result<HttpReply> post_job(const std::string &server, const std::string &path, const JobInput &job,
                           int attempts = 5);

} // namespace dot3::client
