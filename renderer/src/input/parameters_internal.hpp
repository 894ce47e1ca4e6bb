#pragma once
// The request vocabulary's document side (input/parameters.cpp), for the scene document parser:
// the option keys a document may hold, read through the same table as the query.

#include "dot3/render.hpp"

#include <nlohmann/json.hpp>

#include <optional>

#include <string>
#include <string_view>
#include <vector>

namespace dot3 {

/// The document keys the parameters own: section "" gives the top-level keys (and the objects
/// such as "camera" that hold parameters); a section gives that object's keys.
std::vector<std::string_view> document_keys(std::string_view section);

/// Reads every parameter with a document key from `document` (an object) into `options`, in
/// the table's order, each object's keys checked as it is reached: invalid_scene naming the
/// path ("$.output.width: must be from 1 to 4096").
Status read_document_options(const nlohmann::json &document, RenderOptions &options);

/// `word` or `word:N` (N a non-negative integer): 0 or N; nullopt otherwise (camera=asset).
std::optional<int> read_word_index(std::string_view word, std::string_view text);

/// $.material.normal_y, with the normal_y parameter's values: true for "down".
Result<bool> read_normal_y_down(const nlohmann::json &value, const std::string &path);

/// A light's direction: 3 numbers in [lo, hi], not all zero, made unit length.
Result<Vec3f> read_direction(const nlohmann::json &value, const std::string &path, double lo,
                             double hi);

} // namespace dot3
