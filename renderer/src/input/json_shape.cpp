// A SAX pre-pass over untrusted JSON: nesting depth, string and array sizes, before any parser
// builds a tree (tinygltf recurses without bound and crashes at about 30,000 levels).

#include "dot3/scene.hpp"

#include <nlohmann/json.hpp>

#include <vector>

namespace dot3 {

namespace {

class ShapeChecker : public nlohmann::json_sax<nlohmann::json> {
  public:
    explicit ShapeChecker(const LoadLimits &limits) : limits_(limits) {}

    bool null() override { return value(); }
    bool boolean(bool) override { return value(); }
    bool number_integer(number_integer_t) override { return value(); }
    bool number_unsigned(number_unsigned_t) override { return value(); }
    bool number_float(number_float_t, const string_t &) override { return value(); }
    bool string(string_t &s) override {
        if (s.size() > limits_.max_string) {
            return fail(ErrorCode::too_large, "a JSON string of " + std::to_string(s.size()) +
                                                  " bytes is over the limit");
        }
        return value();
    }
    bool binary(binary_t &) override { return value(); }
    bool start_object(std::size_t) override { return open(); }
    bool key(string_t &s) override {
        if (s.size() > limits_.max_string) {
            return fail(ErrorCode::too_large, "a JSON key is over the length limit");
        }
        return true;
    }
    bool end_object() override { return close(); }
    bool start_array(std::size_t) override { return open(); }
    bool end_array() override { return close(); }
    bool parse_error(std::size_t position, const std::string &,
                     const nlohmann::detail::exception &e) override {
        return fail(ErrorCode::malformed,
                    "invalid JSON at byte " + std::to_string(position) + ": " + e.what());
    }

    Error error{ErrorCode::internal, ""};
    bool failed = false;

  private:
    bool value() {
        if (!counts_.empty() && ++counts_.back() > limits_.max_array) {
            return fail(ErrorCode::too_large, "a JSON array has more than " +
                                                  std::to_string(limits_.max_array) + " elements");
        }
        return true;
    }
    bool open() {
        if (!value()) {
            return false;
        }
        if (int(counts_.size()) >= limits_.max_json_depth) {
            return fail(ErrorCode::too_large, "JSON nesting is deeper than the limit of " +
                                                  std::to_string(limits_.max_json_depth));
        }
        counts_.push_back(0);
        return true;
    }
    bool close() {
        counts_.pop_back();
        return true;
    }
    bool fail(ErrorCode code, std::string message) {
        if (!failed) {
            failed = true;
            error = Error{code, std::move(message)};
        }
        return false;
    }

    const LoadLimits &limits_;
    std::vector<std::size_t> counts_; // values seen in each open container (objects count members)
};

} // namespace

Status check_json_shape(std::string_view json, const LoadLimits &limits) {
    if (json.size() > limits.max_bytes) {
        return Error{ErrorCode::too_large, "the JSON document is over the limit of " +
                                               std::to_string(limits.max_bytes) + " bytes"};
    }
    ShapeChecker checker(limits);
    const bool ok = nlohmann::json::sax_parse(json.begin(), json.end(), &checker,
                                              nlohmann::json::input_format_t::json, true, false);
    if (checker.failed) {
        return checker.error;
    }
    if (!ok) {
        return Error{ErrorCode::malformed, "invalid JSON"};
    }
    return Ok{};
}

} // namespace dot3
