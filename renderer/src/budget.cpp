#include "dot3/budget.hpp"

#include <cstdio>
#include <limits>
#include <string>

namespace dot3 {

namespace {

std::string mebibytes(std::size_t bytes) {
    if (bytes == std::numeric_limits<std::size_t>::max()) {
        return "more than 16 EiB";
    }
    const double mib = double(bytes) / double(1u << 20);
    char out[48];
    std::snprintf(out, sizeof out, mib < 10 ? "%.2f MiB" : "%.0f MiB", mib);
    return out;
}

} // namespace

Status Budget::check_bytes(std::size_t bytes, std::string_view what) const {
    if (bytes <= max_bytes) {
        return Ok{};
    }
    return Error{ErrorCode::too_large,
                 std::string(what) + " would take " + mebibytes(bytes) + " (" +
                     std::to_string(bytes) + " bytes), over the request memory budget of " +
                     mebibytes(max_bytes) + " (" + std::to_string(max_bytes) + " bytes)"};
}

Status Budget::check_deadline(std::string_view stage) const {
    if (deadline == Clock::time_point::max() || Clock::now() <= deadline) {
        return Ok{};
    }
    return Error{ErrorCode::render_deadline,
                 "the request ran past its deadline (stopped at: " + std::string(stage) + ")"};
}

std::size_t saturating_mul_add(std::size_t a, std::size_t b, std::size_t c) noexcept {
    constexpr std::size_t kMax = std::numeric_limits<std::size_t>::max();
    if (a != 0 && b > kMax / a) {
        return kMax;
    }
    const std::size_t ab = a * b;
    return c > kMax - ab ? kMax : ab + c;
}

} // namespace dot3
