#include "dot3/uri.hpp"

namespace dot3 {

namespace {

int hex_value(char c) {
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    return -1;
}

} // namespace

Result<std::string> percent_decode(std::string_view text, PlusMeans plus, std::string_view what) {
    std::string out;
    out.reserve(text.size());
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (c == '+' && plus == PlusMeans::space) {
            out += ' ';
        } else if (c == '%') {
            const int hi = i + 1 < text.size() ? hex_value(text[i + 1]) : -1;
            const int lo = i + 2 < text.size() ? hex_value(text[i + 2]) : -1;
            if (hi < 0 || lo < 0) {
                return Error{
                    ErrorCode::malformed,
                    std::string(what) + ": '" +
                        std::string(text.substr(i, std::min<std::size_t>(3, text.size() - i))) +
                        "' at byte " + std::to_string(i) + " is not a percent-escape"};
            }
            out += char(hi * 16 + lo);
            i += 2;
        } else {
            out += c;
        }
    }
    return out;
}

} // namespace dot3
