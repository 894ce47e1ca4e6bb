#include "dot3/result.hpp"

namespace dot3 {

std::string_view to_string(ErrorCode code) noexcept {
    switch (code) {
#define DOT3_ERROR_NAME(name, status_code, exit_code, meaning)                                     \
    case ErrorCode::name: return #name;
        DOT3_ERROR_CODES(DOT3_ERROR_NAME)
#undef DOT3_ERROR_NAME
    }
    return "internal";
}

} // namespace dot3
