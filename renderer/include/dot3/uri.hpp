#pragma once
// Percent-decoding (RFC 3986 §2.1), the one decoder every URI and query string goes through.

#include "dot3/result.hpp"

#include <string>
#include <string_view>

namespace dot3 {

/// How a '+' reads: itself in a URI path, a space in an application/x-www-form-urlencoded query.
enum class PlusMeans { plus, space };

/// Decodes every "%XX" (two hex digits) into its byte. A '%' not followed by two hex digits is
/// malformed, naming `what` and the offset, e.g. "buffers[0].uri: '%zz' at byte 1 is not a
/// percent-escape".
Result<std::string> percent_decode(std::string_view text, PlusMeans plus = PlusMeans::plus,
                                   std::string_view what = "the URI");

} // namespace dot3
