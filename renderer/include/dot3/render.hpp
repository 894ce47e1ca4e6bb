#pragma once
// What a render is asked to do, the scene document that carries it, and the render itself.

#include "dot3/basis.hpp"
#include "dot3/image.hpp"
#include "dot3/render_context.hpp"
#include "dot3/scene.hpp"

#include <map>
#include <string>
#include <string_view>

namespace dot3 {

/// output.view: the shaded image or a debug view (CONTRACT.md).
enum class View { shaded, normal, tangent, bitangent, handedness, uv, lint };

/// basis.method: where per-vertex bases come from.
enum class BasisChoice { automatic, provided, mikktspace, seed };

struct RenderOptions {
    int width = 512, height = 512;            ///< 1..4096
    std::array<float, 4> background{0, 0, 0, 0}; ///< linear RGB + alpha; alpha 0: transparent
    int msaa = 4;                             ///< 1, 2 or 4
    View view = View::shaded;
    Camera camera;                            ///< yaw/pitch/fov, or an exact look-at camera
    bool camera_given = false;                ///< false: the asset's camera if it has one
    std::vector<Light> lights;                ///< empty and !lights_given: the asset's, else a key light
    bool lights_given = false;
    Vec3f ambient{0.03f, 0.03f, 0.03f};
    BasisChoice basis = BasisChoice::automatic;
    bool anisotropic = false;
};

/// A parsed scene document: the scene (from `mesh` or `gltf`, with `textures` and `material`
/// applied) and the options.
struct SceneDocument {
    Scene scene;
    RenderOptions options;
};

/// Parses dot3's JSON scene document (CONTRACT.md) strictly: unknown keys, wrong types and out of
/// range values are invalid_scene errors naming the JSON path (e.g. "$.output.msaa").
Result<SceneDocument> parse_scene_document(std::string_view json, const FileMap &files = {},
                                           const LoadLimits &limits = {});

/// Default options for a bare model (GLB or glTF without a document).
RenderOptions default_options();

/// Applies request overrides (the HTTP query parameters and CLI flags): width, height, size,
/// yaw, pitch, fov, light (x,y,z direction), view, basis, background (RRGGBB or RRGGBBAA hex),
/// msaa, camera (px,py,pz,tx,ty,tz). Unknown names are invalid_argument.
Status apply_overrides(RenderOptions &options, const std::map<std::string, std::string, std::less<>> &params);

/// Decodes a data: URI (base64 or plain); malformed if it is not one.
Result<std::vector<std::uint8_t>> decode_data_uri(std::string_view uri);

/// The stable name of a view, e.g. "handedness".
std::string_view to_string(View view);

} // namespace dot3
