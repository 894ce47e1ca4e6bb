#pragma once
// Request bodies and query strings into dot3's JobInput: JSON scene documents, GLB, glTF with
// data: URIs, and multipart/form-data with a scene part, a model part and the model's files.

#include "dot3/render.hpp"

#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace dot3::server {

/// Parses a query string ("a=1&b=2", percent-decoded). Names other than the query parameters
/// of dot3/parameters.hpp are invalid_argument naming them; values are checked when applied.
/// `also`: names a route takes besides the render parameters (/v1/lint's thresholds).
Result<std::map<std::string, std::string, std::less<>>>
parse_query(std::string_view query, std::span<const std::string_view> also = {});

/// A query split into its `asset` parameter (a stored asset's id, /v1/assets; not a render
/// parameter, so not in dot3/parameters.hpp) and the rest, which parse_query() reads.
struct AssetQuery {
    std::optional<std::string> asset; ///< the last asset=VALUE, as sent
    std::string rest;                 ///< the other name=value pairs, in their order
};
AssetQuery split_asset(std::string_view query);

/// Whether decode_body() takes a body of this Content-Type (its whole header value, parameters
/// included): unsupported_format (415) for another type, malformed (400) for multipart/form-data
/// without a boundary (or one over 200 bytes). Needs no body, so dot3d checks it before reading
/// one.
Status check_content_type(std::string_view content_type);

/// Builds the job from the Content-Type and body. unsupported_format (415) for other types.
Result<JobInput> decode_body(std::string_view content_type, std::string body);

} // namespace dot3::server
