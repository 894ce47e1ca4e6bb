#pragma once
// A stored asset's id (/v1/assets): the SHA-256 of the canonical upload. dot3d's asset store
// and the dot3 CLI (which asks whether dot3d holds an asset before sending it) both name assets
// with these functions, so the two always agree.

#include "dot3/render.hpp"

#include <string>
#include <string_view>

namespace dot3::server {

/// The canonical form of an upload, whose SHA-256 is its id. A model or document alone (a GLB,
/// a glTF JSON, a scene document, or multipart with only a model part) is its own bytes, so the
/// id of `model.glb` is what `sha256sum model.glb` prints. With a scene part, files or an
/// environment beside the model, it is "dot3 asset\n" followed, for each part in bytewise order
/// of its canonical name ("environment", "files/" + filename for each file, "model", "scene"),
/// by the name, "\n", the part's length in decimal, "\n", its bytes and "\n": the same files
/// give the same id in whatever order a multipart body sent them.
std::string asset_canonical(const JobInput &input);

/// The id of an upload: SHA-256 of asset_canonical(input), 64 lowercase hex digits.
std::string asset_id(const JobInput &input);

/// Whether `id` has the form of an asset id (64 lowercase hex digits).
bool is_asset_id(std::string_view id);

/// The `kind` of an upload as GET /v1/assets/{id} names it: "glb", "gltf", "scene" or "multipart".
std::string asset_kind(const JobInput &input);

/// The model's kind as a word: "glb", "gltf" or "scene" (a scene document).
const char *asset_model_kind(JobInput::Kind kind);

} // namespace dot3::server
