#pragma once
// The CLI's HTTP client for --server: one request, with bounded retries on 429 and 503 that
// honour Retry-After (with jitter).

#include "dot3/render.hpp"

#include <string>
#include <vector>

namespace dot3::client {

struct HttpReply {
    int status = 0;
    std::string body;
    std::string content_type;
    std::vector<std::string> notes; ///< the X-Dot3-Notes header's strings
};

/// POSTs the job to SERVER/PATH (e.g. "/v1/render") with its params as the query: a JSON body,
/// a GLB, or multipart for a glTF with files or a separate scene document. Retries 429/503 up to
/// `attempts` times. Errors: io_failed (network) with a message naming the server.
Result<HttpReply> post_job(const std::string &server, const std::string &path, const JobInput &job,
                           int attempts = 5);

/// What post_job_by_asset() did, for its tests and callers that report it.
struct StoredAssetTrace {
    int uploads = 0; ///< times the model was sent (PUT /v1/assets/{id})
};

/// The job through dot3d's asset store (docs/http-api.md, "Stored assets"): asks whether the
/// server holds the model's id (HEAD /v1/assets/{id}), uploads it once when not (PUT), then
/// POSTs SERVER/PATH?asset=ID with the params and no body; on 404 asset_unknown (the replica
/// lost it) uploads once more and retries. A server that answers the HEAD with something other
/// than 200 or 404 (one without the store) gets the model in the POST, as post_job() sends it.
Result<HttpReply> post_job_by_asset(const std::string &server, const std::string &path,
                                    const JobInput &job, StoredAssetTrace *trace = nullptr,
                                    int attempts = 5);

} // namespace dot3::client
