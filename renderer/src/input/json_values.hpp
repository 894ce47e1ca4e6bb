#pragma once
// Typed values out of a parsed JSON document: each reader checks one value's type and range and
// names its JSON path in the error ("$.output.width: must be from 1 to 4096", invalid_scene). The
// scene document and the request parameters' document keys (input/parameters.cpp) read with them.

#include "dot3/result.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cstddef>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <vector>

/// Evaluates a Result-returning expression into `var`, returning its error from the enclosing
/// function when it failed. (`var` is the name being declared: it cannot be parenthesized.)
// NOLINTBEGIN(bugprone-macro-parentheses)
#define DOT3_TRY(var, expr)                                                                        \
    auto var = (expr);                                                                             \
    if (!var) {                                                                                    \
        return var.error();                                                                        \
    }
// NOLINTEND(bugprone-macro-parentheses)

namespace dot3 {

/// invalid_scene: "PATH: WHAT".
Error bad(const std::string &path, const std::string &what);

/// `j` is an object whose keys are all among `keys`; else names the first other key.
Status only_keys(const nlohmann::json &j, const std::string &path,
                 std::span<const std::string_view> keys);
Status only_keys(const nlohmann::json &j, const std::string &path,
                 std::initializer_list<std::string_view> keys);

/// A finite number in [lo, hi].
Result<float> number(const nlohmann::json &j, const std::string &path, double lo, double hi);

/// An integer in [lo, hi].
Result<int> integer(const nlohmann::json &j, const std::string &path, long lo, long hi);

/// An array of exactly `count` numbers, each in [lo, hi] (errors name the element, "PATH[1]").
Result<std::vector<float>> numbers(const nlohmann::json &j, const std::string &path,
                                   std::size_t count, double lo, double hi);

/// The same into a fixed-size array.
template <std::size_t N>
Result<std::array<float, N>> vec(const nlohmann::json &j, const std::string &path, double lo,
                                 double hi) {
    DOT3_TRY(v, numbers(j, path, N, lo, hi));
    std::array<float, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
        out[i] = (*v)[i];
    }
    return out;
}

/// An array of finite numbers, a multiple of `multiple` of them (mesh attributes: a non-finite
/// element is unusable "nonfinite").
Result<std::vector<float>> floats(const nlohmann::json &j, const std::string &path,
                                  std::size_t multiple);

/// A string; with `allowed` not empty, one of those.
Result<std::string> string(const nlohmann::json &j, const std::string &path,
                           std::span<const std::string_view> allowed = {});

} // namespace dot3
