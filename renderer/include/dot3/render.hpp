#pragma once
// What a render is asked to do, the scene document that carries it, and the render itself.

#include "dot3/basis.hpp"
#include "dot3/encode.hpp"
#include "dot3/image.hpp"
#include "dot3/render_context.hpp"
#include "dot3/scene.hpp"

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace dot3 {

/// output.view: the shaded image or a debug view (docs/scene-document.md).
enum class View { shaded, normal, tangent, bitangent, handedness, uv, lint };

/// Named views of the orbit camera (view_preset), each a yaw and pitch (kViewPresetAngles):
/// front from +Z, back from -Z, left from -X, right from +X, top from +Y (front at the image's
/// bottom), bottom from -Y (front at the top), iso from yaw 45, pitch 35.264 (atan(1/sqrt 2): the
/// cube's diagonal).
enum class ViewPreset { front, back, left, right, top, bottom, iso };
/// The presets' names, indexed by ViewPreset.
inline constexpr std::string_view kViewPresetNames[] = {"front", "back",   "left", "right",
                                                        "top",   "bottom", "iso"};
/// The presets' yaw and pitch in degrees, indexed by ViewPreset.
inline constexpr float kViewPresetAngles[][2] = {{0, 0},  {180, 0}, {-90, 0},       {90, 0},
                                                 {0, 90}, {0, -90}, {45, 35.26439f}};
/// The views' stable names, indexed by View: the one list the parameters, the scene document,
/// the CLI and the OpenAPI document take them from.
inline constexpr std::string_view kViewNames[] = {"shaded",     "normal", "tangent", "bitangent",
                                                  "handedness", "uv",     "lint"};

/// basis.method: where per-vertex bases come from.
enum class BasisChoice { automatic, provided, mikktspace, seed };
/// The basis methods' names, indexed by BasisChoice ("auto" is BasisChoice::automatic).
inline constexpr std::string_view kBasisChoiceNames[] = {"auto", "provided", "mikktspace", "seed"};

/// shading: the deck's Blinn-Phong DOT3 equation, or glTF 2.0's metallic-roughness BRDF
/// (docs/shading.md).
enum class Shading { dot3, pbr };
/// The shading models' names, indexed by Shading.
inline constexpr std::string_view kShadingNames[] = {"dot3", "pbr"};
/// environment: the light that surrounds a pbr-shaded model (image-based lighting).
enum class EnvironmentChoice { neutral, none };
/// The environments' names, indexed by EnvironmentChoice.
inline constexpr std::string_view kEnvironmentNames[] = {"neutral", "none"};
/// tone_mapping: how linear radiance becomes displayable colour (docs/shading.md).
enum class ToneMapping { neutral, aces, none };
/// The tone mappers' names, indexed by ToneMapping.
inline constexpr std::string_view kToneMappingNames[] = {"neutral", "aces", "none"};

/// An equirectangular environment (longitude along x from -Z through +X, latitude down y from
/// +Y), linear RGB radiance, 3 floats a texel, top row first.
struct EnvironmentImage {
    int width = 0, height = 0;
    std::vector<float> rgb;
};

struct RenderOptions {
    int width = 512, height = 512;               ///< 1..4096
    std::array<float, 4> background{0, 0, 0, 0}; ///< linear RGB + alpha; alpha 0: transparent
    int msaa = 4;                                ///< 1, 2 or 4
    View view = View::shaded;
    /// The orbit camera (yaw/pitch/fov, framed to fit: docs/scene-document.md), or an exact
    /// look-at camera (position).
    Camera camera;
    /// camera=asset (0) or asset:N: render through the asset's N-th camera node
    /// (Scene::cameras; unusable when it has fewer); -1: `camera` above. The asset's cameras are
    /// used only when asked.
    int asset_camera = -1;
    /// view_preset: replaces camera.yaw and camera.pitch (the orbit camera only).
    std::optional<ViewPreset> view_preset;
    std::vector<Light> lights; ///< empty and !lights_given: the asset's, else a key light
    bool lights_given = false;
    std::optional<Vec3f> light_color;     ///< replaces every used light's colour (linear)
    std::optional<float> light_intensity; ///< replaces every used light's intensity
    std::optional<bool> normal_y_down;    ///< overrides every material's normal_y
    Vec3f ambient{0.03f, 0.03f, 0.03f};
    BasisChoice basis = BasisChoice::automatic;
    bool anisotropic = false;
    // Animation (assets with skins, morph targets or animations; a static asset ignores them and
    // renders its one pose).
    enum class Animate { skin, recompute };
    Animate animate = Animate::skin; ///< basis.animate: skin the rest bases, or recompute per frame
    std::optional<std::string> animation; ///< index or name; default the first
    std::optional<float> time;            ///< seconds; none (and no frames): the rest pose
    int frames = 0;                       ///< > 0: a frame sheet of this many frames (1..256)
    int columns = 0;                      ///< the sheet's columns; 0: ceil(sqrt(cells))
    // Sheets of several cameras (dot3/sheet.hpp): one single render a cell.
    std::vector<ViewPreset> views; ///< non-empty: a contact sheet, one cell a view (1..64)
    int turntable = 0;             ///< > 0: N frames about +Y, yaw steps of 360/N (1..256)
    /// turntable: the lights turn with the camera (every frame lit as the first) or stay put.
    enum class LightFollows { camera, world };
    LightFollows light_follows = LightFollows::camera;
    int gap = -1;          ///< pixels between a sheet's cells; -1: 4 for views, else 0
    int labels = -1;       ///< a caption under each cell: 1 or 0; -1: 1 for views, else 0
    bool animated = false; ///< frames or turntable as an animated WebP or APNG, not a sheet
    int fps = 10;          ///< the animation's frames a second (1..60)
    // The answer's encoding (dot3/encode.hpp).
    std::optional<ImageFormat> format; ///< none: PNG (dot3d sets it from Accept)
    int quality = 0;                   ///< 1..100; 0: default_quality(format)
    int bit_depth = 8;                 ///< 8 or 16 (PNG only)
    // PBR shading, image-based lighting and tone mapping (docs/shading.md).
    /// dot3 here and in a scene document; a bare glTF/GLB job starts from default_options() (pbr).
    Shading shading = Shading::dot3;
    EnvironmentChoice environment = EnvironmentChoice::neutral; ///< pbr: the surrounding light
    /// pbr: replaces the built-in environment when set (environment none still turns it off).
    std::shared_ptr<const EnvironmentImage> environment_image;
    float environment_intensity = 1; ///< scales the environment's radiance
    float environment_rotation = 0;  ///< degrees about +Y, counter-clockwise seen from above
    /// None: neutral for pbr; dot3 shading is not tone mapped unless this or exposure is given.
    std::optional<ToneMapping> tone_mapping;
    float exposure = 0; ///< stops: linear radiance is scaled by 2^exposure before tone mapping
    bool exposure_given = false;
    std::optional<std::string> variant; ///< KHR_materials_variants: by name or index
    /// Texture anisotropic filtering (GL_EXT_texture_filter_anisotropic; not the basis's
    /// `anisotropic` above): 1..16 samples along a pixel's footprint; 0: 16 under shading pbr,
    /// 1 (plain trilinear) under dot3. Clamped to what the GL offers.
    int anisotropy = 0;
    /// The request's memory and time budget (not a request parameter: the server's and the
    /// CLI's configuration set it).
    Budget budget;
};

/// A parsed scene document: the scene (from `mesh` or `gltf`, with `textures` and `material`
/// applied) and the options.
struct SceneDocument {
    Scene scene;
    RenderOptions options;
};

/// Parses dot3's JSON scene document (docs/scene-document.md) strictly: unknown keys, wrong types
/// and out of range values are invalid_scene errors naming the JSON path (e.g. "$.output.msaa").
Result<SceneDocument> parse_scene_document(std::string_view json, const FileMap &files = {},
                                           const LoadLimits &limits = {});

/// The same for a document that comes apart from its model (a multipart `scene` part, the CLI's
/// --scene): the document must then have neither `mesh` nor `gltf`; `model` is a GLB or glTF.
Result<SceneDocument> parse_scene_document_for_model(std::string_view json,
                                                     std::span<const std::uint8_t> model,
                                                     const FileMap &files = {},
                                                     const LoadLimits &limits = {});

/// What a render, tangents or lint request carries, however it arrived (HTTP body, multipart,
/// CLI files): the server and the CLI build the same JobInput, so their results are identical.
struct JobInput {
    enum class Kind { scene_document, glb, gltf_json };
    Kind kind = Kind::scene_document;
    std::vector<std::uint8_t> body;   ///< the document or the model
    std::optional<std::string> scene; ///< a separate scene document (multipart, --scene)
    FileMap files;                    ///< files the glTF names
    std::map<std::string, std::string, std::less<>> params; ///< overrides (query / flags)
    /// A user environment, an equirectangular .hdr or .exr (the multipart part `environment`,
    /// `--environment FILE`); empty: none given. It replaces the document's environment image.
    std::vector<std::uint8_t> environment;
};

/// Loads a job: the scene and the options with the overrides applied, and limits.budget as the
/// options' budget.
Result<SceneDocument> load_job(const JobInput &input, const LoadLimits &limits = {});

/// The same without applying input.params: what stays equal between requests for one asset
/// (a server caches it and applies each request's overrides to a copy of the options).
Result<SceneDocument> load_job_scene(const JobInput &input, const LoadLimits &limits = {});

/// Decodes an equirectangular environment image into linear RGB radiance, by its first bytes:
/// - a Radiance .hdr (RGBE, FORMAT=32-bit_rle_rgbe, flat or new-style run-length scanlines, the
///   -Y H +X W orientation): the mantissas times 2^(exponent - 136), as Radiance's rgbe.c;
/// - a single-part OpenEXR image (OpenEXR 3.1, decoded from memory): R, G and B channels, HALF,
///   FLOAT or UINT, scanline or tiled (level 0 of a mipmap), any of the format's compressions;
///   other channels (A included) are ignored; negative and NaN values read as 0, infinities as
///   the largest float.
/// Checked from the header before a pixel is decoded: each side against limits.image.max_side,
/// width * height against limits.image.max_pixels, the floats against
/// limits.max_decoded_image_bytes and, with what the decoder allocates beside them,
/// limits.budget. Errors: unsupported_format (neither format; another .hdr FORMAT or
/// orientation; a multi-part, deep or subsampled EXR, or one without R, G and B), too_large,
/// malformed (a broken header, a run past its scanline, a file that ends early, anything OpenEXR
/// refuses), unusable (narrower than 2), render_deadline (limits.image.deadline).
Result<EnvironmentImage> decode_environment(std::span<const std::uint8_t> bytes,
                                            const LoadLimits &limits = {});

/// Sets options.environment_image from input.environment (decode_environment) when it is not
/// empty; its errors otherwise. load_job calls it after the overrides; a server that applies the
/// overrides itself calls it after them too.
Status apply_job_environment(RenderOptions &options, const JobInput &input,
                             const LoadLimits &limits = {});

/// Default options for a bare model (GLB or glTF without a document): RenderOptions{} with pbr
/// shading. RenderOptions{} itself (and so the scene document) shades with dot3.
RenderOptions default_options();

/// Applies request overrides (the HTTP query parameters and CLI flags), each named and checked as
/// dot3/parameters.hpp's table says, in the map's order. Unknown names and values the table does
/// not accept are invalid_argument naming the parameter.
Status apply_overrides(RenderOptions &options,
                       const std::map<std::string, std::string, std::less<>> &params);

/// How a render with `options` is encoded: options.format, else `fallback`, else PNG; quality,
/// bit depth and the background as given.
/// invalid_argument when bit_depth 16 is asked of a format other than PNG.
Result<EncodeOptions> encode_options(const RenderOptions &options,
                                     std::optional<ImageFormat> fallback = std::nullopt);

/// Decodes a data: URI (base64 or plain); malformed if it is not one.
Result<std::vector<std::uint8_t>> decode_data_uri(std::string_view uri);

/// The stable name of a view, e.g. "handedness".
std::string_view to_string(View view);

} // namespace dot3

namespace dot3 {

/// Time spent in each stage of a render, in milliseconds (for metrics and benchmarks).
struct RenderStats {
    double prepare_ms = 0; ///< bases, vertex arrays, camera (CPU)
    double upload_ms = 0;  ///< buffers, textures and mip chains
    double draw_ms = 0;    ///< draw, resolve and read back
    std::size_t triangles = 0;
    std::size_t fallback_vertices = 0; ///< vertices whose frame came from the normal alone
    std::size_t frames = 1;            ///< frames drawn (a frame sheet draws several)
    double pose_ms = 0;      ///< animation: poses, bone matrices, framing (CPU; in prepare_ms)
    double recompute_ms = 0; ///< animate=recompute: deforming and re-basing every frame
    std::vector<std::string>
        notes; ///< e.g. "basis provided requested but no TANGENT: mikktspace used"
};

/// Bases, vertex arrays and bounds of a scene for one basis choice: the expensive CPU half of a
/// render, which depends on nothing else, so renders of the same scene with other cameras,
/// lights, sizes or views can share it. Refers to the scene's materials: keep the scene alive.
struct PreparedGeometry;
/// Stops with render_deadline between primitives once `budget.deadline` passes.
Result<std::shared_ptr<const PreparedGeometry>>
prepare_geometry(const Scene &scene, BasisChoice basis, bool anisotropic,
                 RenderStats *stats = nullptr, const Budget &budget = {});
/// Bytes a render of `scene` with `options` will hold, estimated before any of it exists: the
/// scene's arrays, the prepared geometry (`geometry` when given, else an estimate from the
/// vertex and index counts, with flat-normal expansion and a working copy; once a frame for
/// animate=recompute), its GPU copy, the textures' mips and GPU copies, the multisampled
/// framebuffer, the read-back image and its PNG. too_large over options.budget.max_bytes.
Status check_render_budget(const Scene &scene, const RenderOptions &options,
                           const PreparedGeometry *geometry = nullptr);

/// Memory a prepared geometry holds, in bytes (for cache bounds).
std::size_t geometry_bytes(const PreparedGeometry &geometry);

/// Renders a scene with the context (on the context's thread), reusing `geometry` (prepared from
/// this scene with options.basis and options.anisotropic) when given: the image is the same
/// either way. Errors: unusable (a normal map without UVs: "uv_missing"), invalid_argument
/// (options out of range), too_large (over options.budget, checked before anything is
/// allocated), render_deadline (options.budget.deadline passed: checked between stages,
/// primitives and frames), gl_failed.
Result<Image> render(RenderContext &context, const Scene &scene, const RenderOptions &options,
                     RenderStats *stats = nullptr, const PreparedGeometry *geometry = nullptr);

/// Starts prefiltering the built-in neutral environment (shading pbr's default light) on a
/// thread of its own, where it is not made or under way yet, and returns at once: a server calls
/// it at start-up so that its first pbr render does not pay for it. A render that needs it
/// sooner waits for that one computation (up to its deadline); it is never made twice.
void warm_neutral_environment();

/// Colours of the handedness view (raw RGB, not sRGB-encoded): w = +1 and w = -1.
inline constexpr std::uint8_t kHandednessPositive[3] = {64, 160, 255};
inline constexpr std::uint8_t kHandednessNegative[3] = {255, 96, 32};
/// Colours of the lint view: a clean triangle, then one colour per finding (highest first).
inline constexpr std::uint8_t kLintClean[3] = {128, 128, 128};
inline constexpr std::uint8_t kLintDegenerate[3] = {255, 0, 255}; ///< zero geometric or UV area
inline constexpr std::uint8_t kLintMirrored[3] = {255, 96, 32};   ///< w = -1
inline constexpr std::uint8_t kLintStretched[3] = {255, 224, 0};  ///< |S| / |T| past the threshold
inline constexpr std::uint8_t kLintSkewed[3] = {0, 224, 224};     ///< S and T far from orthogonal
inline constexpr std::uint8_t kLintSeam[3] = {64, 96, 255}; ///< beside a seam_visible UV seam edge

} // namespace dot3
