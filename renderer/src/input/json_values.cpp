#include "input/json_values.hpp"

#include <cmath>
#include <sstream>

namespace dot3 {

using nlohmann::json;

Error bad(const std::string &path, const std::string &what) {
    return Error{ErrorCode::invalid_scene, path + ": " + what};
}

Status only_keys(const json &j, const std::string &path, std::span<const std::string_view> keys) {
    if (!j.is_object()) {
        return bad(path, "must be an object");
    }
    for (const auto &[k, v] : j.items()) {
        bool known = false;
        for (std::string_view key : keys) {
            known = known || k == key;
        }
        if (!known) {
            return bad(path + "." + k, "unknown key");
        }
    }
    return Ok{};
}

Status only_keys(const json &j, const std::string &path,
                 std::initializer_list<std::string_view> keys) {
    return only_keys(j, path, std::span<const std::string_view>(keys.begin(), keys.size()));
}

Result<float> number(const json &j, const std::string &path, double lo, double hi) {
    if (!j.is_number()) {
        return bad(path, "must be a number");
    }
    const double v = j.get<double>();
    if (!std::isfinite(v) || v < lo || v > hi) {
        std::ostringstream s;
        s << "must be from " << lo << " to " << hi;
        return bad(path, s.str());
    }
    return float(v);
}

Result<int> integer(const json &j, const std::string &path, long lo, long hi) {
    if (!j.is_number_integer()) {
        return bad(path, "must be an integer");
    }
    const long v = j.get<long>();
    if (v < lo || v > hi) {
        return bad(path, "must be from " + std::to_string(lo) + " to " + std::to_string(hi));
    }
    return int(v);
}

Result<std::vector<float>> numbers(const json &j, const std::string &path, std::size_t count,
                                   double lo, double hi) {
    if (!j.is_array() || j.size() != count) {
        return bad(path, "must be an array of " + std::to_string(count) + " numbers");
    }
    std::vector<float> out(count);
    for (std::size_t i = 0; i < count; ++i) {
        DOT3_TRY(v, number(j[i], path + "[" + std::to_string(i) + "]", lo, hi));
        out[i] = *v;
    }
    return out;
}

Result<std::vector<float>> floats(const json &j, const std::string &path, std::size_t multiple) {
    if (!j.is_array()) {
        return bad(path, "must be an array of numbers");
    }
    if (j.size() % multiple != 0) {
        return bad(path, "must hold a multiple of " + std::to_string(multiple) + " numbers");
    }
    std::vector<float> out(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
        if (!j[i].is_number()) {
            return bad(path + "[" + std::to_string(i) + "]", "must be a number");
        }
        const double v = j[i].get<double>();
        if (!std::isfinite(v) || std::fabs(v) > 3.0e38) {
            return Error{ErrorCode::unusable, "nonfinite: " + path + "[" + std::to_string(i) +
                                                  "] is not a finite number"};
        }
        out[i] = float(v);
    }
    return out;
}

Result<std::string> string(const json &j, const std::string &path,
                           std::span<const std::string_view> allowed) {
    if (!j.is_string()) {
        return bad(path, "must be a string");
    }
    std::string s = j.get<std::string>();
    if (allowed.empty()) {
        return s;
    }
    std::string list;
    for (std::string_view a : allowed) {
        if (s == a) {
            return s;
        }
        list += (list.empty() ? "\"" : ", \"") + std::string(a) + "\"";
    }
    return bad(path, "must be one of " + list);
}

} // namespace dot3
