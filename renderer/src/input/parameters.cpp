// The request vocabulary (dot3/parameters.hpp): the table, a reader for each way a value is
// written (text in the query and on the command line, JSON in the scene document) and one
// setter a parameter, which the query overrides and the document keys share.

#include "dot3/parameters.hpp"

#include "dot3/render.hpp"
#include "input/json_values.hpp"
#include "input/parameters_internal.hpp"
#include "math.hpp"
#include "srgb.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <sstream>

namespace dot3 {

namespace {

using nlohmann::json;
using T = ParameterType;

/// A parameter's value once read, whichever way it came.
struct Value {
    double number = 0;                ///< integer, number
    std::vector<float> numbers;       ///< numbers, direction (unit), colour (linear, alpha last)
    std::size_t index = 0;            ///< choice: the index into values; boolean: 1 for true
    std::vector<std::size_t> indices; ///< choices: indices into values
    std::string text;                 ///< name
};

Vec3f vec3(const Value &v) {
    return {v.numbers[0], v.numbers[1], v.numbers[2]};
}

/// A parameter and where its value goes.
struct Row {
    Parameter parameter;
    void (*set)(const Value &, RenderOptions &);
};

constexpr std::string_view kProjections[] = {"perspective", "orthographic"};
constexpr std::string_view kNormalY[] = {"up", "down"};
constexpr std::string_view kAnimate[] = {"skin", "recompute"}; // indexed by RenderOptions::Animate
constexpr std::string_view kMsaa[] = {"1", "2", "4"};
constexpr std::string_view kBitDepths[] = {"8", "16"};
constexpr std::string_view kOffOn[] = {"0", "1"};
constexpr std::string_view kLightFollows[] = {"camera", "world"}; // by RenderOptions::LightFollows

static_assert(std::size(kViewNames) == std::size_t(View::lint) + 1);
static_assert(std::size(kViewPresetNames) == std::size_t(ViewPreset::iso) + 1);
static_assert(std::size(kViewPresetAngles) == std::size(kViewPresetNames));
static_assert(std::size(kBasisChoiceNames) == std::size_t(BasisChoice::seed) + 1);
static_assert(std::size(kShadingNames) == std::size_t(Shading::pbr) + 1);
static_assert(std::size(kEnvironmentNames) == std::size_t(EnvironmentChoice::none) + 1);
static_assert(std::size(kToneMappingNames) == std::size_t(ToneMapping::none) + 1);
static_assert(std::size(kAnimate) == std::size_t(RenderOptions::Animate::recompute) + 1);

// Rows with a document key come in the order the document has always been read (ambient, the
// camera, basis, animation, output), so a document's first error stays the one reported.
// One row a parameter reads better than one line a field.
// clang-format off
constexpr Row kRows[] = {
    {{.document = "ambient", .type = T::numbers, .count = 3, .min = 0, .max = 1e6, .fallback = "0.03,0.03,0.03",
      .example = "0.1,0.1,0.1", .help = "ambient light, linear RGB"},
     [](const Value &v, RenderOptions &o) { o.ambient = vec3(v); }},
    // The camera.
    {{.name = "yaw", .flag = "--yaw", .document = "camera.yaw", .type = T::number, .min = -36000, .max = 36000,
      .metavar = "D", .fallback = "0", .example = "30",
      .help = "orbit the camera about +Y around the model's centre, degrees"},
     [](const Value &v, RenderOptions &o) {
         o.camera.yaw = float(v.number);
     }},
    {{.name = "pitch", .flag = "--pitch", .document = "camera.pitch", .type = T::number, .min = -90, .max = 90,
      .metavar = "D", .fallback = "15", .example = "30", .help = "raise the orbiting camera, degrees"},
     [](const Value &v, RenderOptions &o) {
         o.camera.pitch = float(v.number);
     }},
    {{.name = "view_preset", .flag = "--view-preset", .document = "camera.view_preset", .type = T::choice,
      .values = kViewPresetNames, .metavar = "P", .fallback = "yaw and pitch", .example = "iso",
      .help = "a named view of the orbit camera in place of yaw and pitch: front (+Z), back, left (-X), right, top (+Y), bottom, iso (yaw 45, pitch 35.264)"},
     [](const Value &v, RenderOptions &o) { o.view_preset = ViewPreset(v.index); }},
    {{.name = "fov", .flag = "--fov", .document = "camera.fov", .type = T::number, .min = 1, .max = 179,
      .metavar = "D", .fallback = "45", .example = "40", .help = "vertical field of view, degrees"},
     [](const Value &v, RenderOptions &o) {
         o.camera.yfov_degrees = float(v.number);
     }},
    {{.document = "camera.projection", .type = T::choice, .values = kProjections, .fallback = "perspective",
      .example = "orthographic", .help = "the camera's projection"},
     [](const Value &v, RenderOptions &o) { o.camera.orthographic = v.index == 1; }},
    {{.document = "camera.position", .type = T::numbers, .count = 3, .min = -1e9, .max = 1e9, .example = "0,0,3",
      .help = "an exact look-at camera's eye; nothing is fitted"},
     [](const Value &v, RenderOptions &o) { o.camera.position = vec3(v); }},
    {{.document = "camera.target", .type = T::numbers, .count = 3, .min = -1e9, .max = 1e9,
      .fallback = "the model's centre", .example = "0,0,0", .help = "the point the look-at camera looks at",
      .needs = "camera.position"},
     [](const Value &v, RenderOptions &o) { o.camera.target = vec3(v); }},
    {{.document = "camera.up", .type = T::numbers, .count = 3, .min = -1e9, .max = 1e9, .fallback = "0,1,0",
      .example = "0,0,1", .help = "the look-at camera's up"},
     [](const Value &v, RenderOptions &o) { o.camera.up = vec3(v); }},
    {{.name = "camera", .flag = "--camera", .type = T::numbers, .count = 6, .metavar = "PX,PY,PZ,TX,TY,TZ",
      .fallback = "the orbit camera", .example = "0,0,3,0,0,0",
      .help = "an exact look-at camera: eye position, then target; or asset (the asset's first camera), asset:N (its N-th)",
      .word = "asset"},
     [](const Value &v, RenderOptions &o) {
         if (v.numbers.empty()) {
             o.asset_camera = int(v.index);
             return;
         }
         o.camera.position = Vec3f{v.numbers[0], v.numbers[1], v.numbers[2]};
         o.camera.target = Vec3f{v.numbers[3], v.numbers[4], v.numbers[5]};
         o.asset_camera = -1;
     }},
    // Lights (the document's come as a list: scene_document.cpp reads them).
    {{.name = "light", .flag = "--light", .type = T::direction, .metavar = "X,Y,Z", .example = "0,0,-1",
      .help = "one directional light travelling along X,Y,Z, in place of the lights"},
     [](const Value &v, RenderOptions &o) {
         Light l;
         l.direction = vec3(v);
         if (o.lights_given && o.lights.size() == 1 &&
             o.lights[0].type == Light::Type::directional) {
             l.color = o.lights[0].color; // a light given by the document keeps its colour
             l.intensity = o.lights[0].intensity;
         }
         o.lights = {l};
         o.lights_given = true;
     }},
    {{.name = "light_color", .flag = "--light-color", .type = T::colour, .count = 3, .min = 0, .max = 1,
      .metavar = "HEX", .example = "ffe0c0", .help = "the colour of every light used: hex RRGGBB, sRGB"},
     [](const Value &v, RenderOptions &o) { o.light_color = vec3(v); }},
    {{.name = "intensity", .flag = "--intensity", .type = T::number, .min = 0, .max = 1e4, .metavar = "I",
      .example = "2", .help = "the intensity of every light used"},
     [](const Value &v, RenderOptions &o) { o.light_intensity = float(v.number); }},
    {{.name = "normal_y", .flag = "--normal-y", .type = T::choice, .values = kNormalY, .metavar = "Y",
      .example = "down", .help = "how every normal map's green reads: OpenGL-style (as glTF) or DirectX-style"},
     [](const Value &v, RenderOptions &o) { o.normal_y_down = v.index == 1; }},
    // Bases.
    {{.name = "basis", .flag = "--basis", .document = "basis.method", .type = T::choice, .values = kBasisChoiceNames,
      .metavar = "M", .fallback = "auto", .example = "mikktspace",
      .help = "where per-vertex bases come from; auto: provided where the asset has tangents, else mikktspace"},
     [](const Value &v, RenderOptions &o) { o.basis = BasisChoice(v.index); }},
    {{.document = "basis.anisotropic", .type = T::boolean, .fallback = "false", .example = "true",
      .help = "seed: keep the average gradient magnitudes"},
     [](const Value &v, RenderOptions &o) { o.anisotropic = v.index == 1; }},
    {{.name = "animate", .flag = "--animate", .document = "basis.animate", .type = T::choice, .values = kAnimate,
      .metavar = "M", .fallback = "skin", .example = "recompute",
      .help = "animated assets: skin the rest bases through the bones, or recompute them each frame"},
     [](const Value &v, RenderOptions &o) { o.animate = RenderOptions::Animate(v.index); }},
    // Animation.
    {{.name = "animation", .flag = "--animation", .document = "animation", .type = T::name, .metavar = "A",
      .fallback = "the first", .example = "0", .help = "animated assets: the animation, by index or name"},
     [](const Value &v, RenderOptions &o) { o.animation = v.text; }},
    {{.name = "time", .flag = "--time", .document = "time", .type = T::number, .min = -1e6, .max = 1e6,
      .metavar = "T", .fallback = "the rest pose", .example = "0.5",
      .help = "animated assets: seconds on the animation's timeline"},
     [](const Value &v, RenderOptions &o) { o.time = float(v.number); }},
    {{.name = "frames", .flag = "--frames", .document = "frames", .type = T::integer, .min = 1, .max = 256,
      .metavar = "N", .example = "4",
      .help = "animated assets: a frame sheet of N frames evenly spaced over the animation"},
     [](const Value &v, RenderOptions &o) { o.frames = int(v.number); }},
    {{.name = "columns", .flag = "--columns", .document = "columns", .type = T::integer, .min = 1, .max = 256,
      .metavar = "C", .fallback = "ceil(sqrt(frames))", .example = "2",
      .help = "a sheet's columns (frames, views, turntable), filled row by row"},
     [](const Value &v, RenderOptions &o) { o.columns = int(v.number); }},
    // Sheets of several cameras (dot3/sheet.hpp).
    {{.name = "views", .flag = "--views", .document = "views", .type = T::choices, .count = 64,
      .values = kViewPresetNames, .metavar = "P,P,...", .example = "front,iso",
      .help = "a contact sheet: one cell a view preset, each framed as its single render"},
     [](const Value &v, RenderOptions &o) {
         o.views.clear();
         for (std::size_t i : v.indices) {
             o.views.push_back(ViewPreset(i));
         }
     }},
    {{.name = "turntable", .flag = "--turntable", .document = "turntable", .type = T::integer, .min = 1,
      .max = 256, .metavar = "N", .example = "8",
      .help = "N frames about +Y from the request's yaw, 360/N degrees apart, as a sheet or an animation"},
     [](const Value &v, RenderOptions &o) { o.turntable = int(v.number); }},
    {{.name = "light_follows", .flag = "--light-follows", .document = "light_follows", .type = T::choice,
      .values = kLightFollows, .metavar = "L", .fallback = "camera", .example = "world",
      .help = "turntable: the lights turn with the camera (each frame lit as the first) or stay fixed to the world"},
     [](const Value &v, RenderOptions &o) { o.light_follows = RenderOptions::LightFollows(v.index); }},
    {{.name = "gap", .flag = "--gap", .document = "gap", .type = T::integer, .min = 0, .max = 256, .metavar = "PX",
      .fallback = "4 for views, else 0", .example = "2", .help = "pixels between a sheet's cells"},
     [](const Value &v, RenderOptions &o) { o.gap = int(v.number); }},
    {{.name = "labels", .flag = "--labels", .document = "labels", .type = T::integer, .min = 0, .max = 1,
      .values = kOffOn, .metavar = "0|1", .fallback = "1 for views, else 0", .example = "0",
      .help = "a caption under each sheet cell (its view, yaw or frame), in a 5x7 pixel font"},
     [](const Value &v, RenderOptions &o) { o.labels = int(v.number); }},
    // Materials.
    {{.name = "variant", .flag = "--variant", .document = "variant", .type = T::name, .metavar = "NAME",
      .fallback = "the default materials", .example = "0",
      .help = "KHR_materials_variants: the material variant, by name or index"},
     [](const Value &v, RenderOptions &o) { o.variant = v.text; }},
    // The image.
    {{.name = "width", .flag = "--width", .document = "output.width", .type = T::integer, .min = 1, .max = 4096,
      .metavar = "W", .fallback = "512", .example = "64", .help = "image width in pixels"},
     [](const Value &v, RenderOptions &o) { o.width = int(v.number); }},
    {{.name = "height", .flag = "--height", .document = "output.height", .type = T::integer, .min = 1, .max = 4096,
      .metavar = "H", .fallback = "512", .example = "64", .help = "image height in pixels"},
     [](const Value &v, RenderOptions &o) { o.height = int(v.number); }},
    {{.name = "size", .flag = "--size", .type = T::integer, .min = 1, .max = 4096, .metavar = "N", .example = "64",
      .help = "width and height at once: an N x N image"},
     [](const Value &v, RenderOptions &o) { o.width = o.height = int(v.number); }},
    {{.name = "background", .flag = "--background", .document = "output.background", .type = T::colour, .count = 4,
      .min = 0, .max = 1, .metavar = "HEX", .fallback = "transparent", .example = "202020",
      .help = "the background colour: hex RRGGBB or RRGGBBAA, sRGB; in the document [r, g, b, a], linear"},
     [](const Value &v, RenderOptions &o) {
         o.background = {v.numbers[0], v.numbers[1], v.numbers[2], v.numbers[3]};
     }},
    {{.name = "msaa", .flag = "--msaa", .document = "output.msaa", .type = T::integer, .min = 1, .max = 4,
      .values = kMsaa, .metavar = "N", .fallback = "4", .example = "1", .help = "samples per pixel"},
     [](const Value &v, RenderOptions &o) { o.msaa = int(v.number); }},
    {{.name = "view", .flag = "--view", .document = "output.view", .type = T::choice, .values = kViewNames,
      .metavar = "V", .fallback = "shaded", .example = "handedness", .help = "the shaded image or a debug view"},
     [](const Value &v, RenderOptions &o) { o.view = View(v.index); }},
    // The answer's encoding (dot3/encode.hpp).
    {{.name = "format", .flag = "--format", .document = "output.format", .type = T::choice, .values = kImageFormatNames,
      .metavar = "F", .fallback = "png, or what Accept asks; the CLI: -o's extension", .example = "webp",
      .help = "the image's format; jpeg has no alpha (composited over the background, white where transparent)"},
     [](const Value &v, RenderOptions &o) { o.format = ImageFormat(v.index); }},
    {{.name = "quality", .flag = "--quality", .document = "output.quality", .type = T::integer, .min = 1, .max = 100,
      .metavar = "Q", .fallback = "jpeg 90, webp 80", .example = "75",
      .help = "jpeg and webp quality; webp 100 is lossless (exact RGBA); png ignores it"},
     [](const Value &v, RenderOptions &o) { o.quality = int(v.number); }},
    {{.name = "bit_depth", .flag = "--bit-depth", .document = "output.bit_depth", .type = T::integer, .min = 8,
      .max = 16, .values = kBitDepths, .metavar = "B", .fallback = "8", .example = "16",
      .help = "png only: bits a channel; 16 reads the raw views (normal, tangent, ...) back at 16 bits, the shaded view's 8-bit levels v as v * 257"},
     [](const Value &v, RenderOptions &o) { o.bit_depth = int(v.number); }},
    {{.name = "animated", .flag = "--animated", .document = "output.animated", .type = T::integer, .min = 0,
      .max = 1, .values = kOffOn, .metavar = "0|1", .fallback = "0", .example = "1",
      .help = "frames, turntable or views as one animated image, a cell a frame: webp (animated WebP) or png (APNG)"},
     [](const Value &v, RenderOptions &o) { o.animated = v.number == 1; }},
    {{.name = "fps", .flag = "--fps", .document = "output.fps", .type = T::integer, .min = 1, .max = 60,
      .metavar = "N", .fallback = "10", .example = "24", .help = "animated: frames a second"},
     [](const Value &v, RenderOptions &o) { o.fps = int(v.number); }},
    // PBR shading, the environment and tone mapping (docs/shading.md).
    {{.name = "shading", .flag = "--shading", .document = "shading", .type = T::choice, .values = kShadingNames,
      .metavar = "S", .fallback = "pbr for a glTF/GLB, dot3 for a scene document", .example = "pbr",
      .help = "the deck's Blinn-Phong DOT3 equation, or glTF's metallic-roughness BRDF with image-based light"},
     [](const Value &v, RenderOptions &o) { o.shading = Shading(v.index); }},
    {{.name = "environment", .flag = "--environment", .document = "environment", .type = T::choice,
      .values = kEnvironmentNames, .metavar = "E", .fallback = "neutral", .example = "none",
      .help = "pbr: the light around the model, dot3's built-in studio or none; a user .hdr or .exr comes as the multipart part environment (CLI: --environment FILE.hdr or FILE.exr)"},
     [](const Value &v, RenderOptions &o) { o.environment = EnvironmentChoice(v.index); }},
    {{.name = "environment_intensity", .flag = "--environment-intensity", .document = "environment_intensity",
      .type = T::number, .min = 0, .max = 1e4, .metavar = "I", .fallback = "1", .example = "0.5",
      .help = "pbr: scales the environment's radiance"},
     [](const Value &v, RenderOptions &o) { o.environment_intensity = float(v.number); }},
    {{.name = "environment_rotation", .flag = "--environment-rotation", .document = "environment_rotation",
      .type = T::number, .min = -36000, .max = 36000, .metavar = "D", .fallback = "0", .example = "90",
      .help = "pbr: turns the environment about +Y, degrees"},
     [](const Value &v, RenderOptions &o) { o.environment_rotation = float(v.number); }},
    {{.name = "tone_mapping", .flag = "--tone-mapping", .document = "tone_mapping", .type = T::choice,
      .values = kToneMappingNames, .metavar = "T", .fallback = "neutral for pbr, none for dot3", .example = "aces",
      .help = "linear radiance to display colour: Khronos PBR Neutral, ACES (Hill's fit) or a clamp"},
     [](const Value &v, RenderOptions &o) { o.tone_mapping = ToneMapping(v.index); }},
    {{.name = "anisotropy", .flag = "--anisotropy", .document = "anisotropy", .type = T::integer, .min = 1,
      .max = 16, .metavar = "N", .fallback = "16 for pbr, 1 for dot3", .example = "4",
      .help = "texture anisotropic filtering: up to N samples along an oblique pixel's footprint (1: trilinear)"},
     [](const Value &v, RenderOptions &o) { o.anisotropy = int(v.number); }},
    {{.name = "exposure", .flag = "--exposure", .document = "exposure", .type = T::number, .min = -32, .max = 32,
      .metavar = "EV", .fallback = "0", .example = "1", .help = "scales linear radiance by 2^EV before tone mapping"},
     [](const Value &v, RenderOptions &o) {
         o.exposure = float(v.number);
         o.exposure_given = true;
     }},
};
// clang-format on

constexpr auto kParameters = [] {
    std::array<Parameter, std::size(kRows)> out{};
    for (std::size_t i = 0; i < out.size(); ++i) {
        out[i] = kRows[i].parameter;
    }
    return out;
}();

const Row &row_of(const Parameter &p) {
    return kRows[std::size_t(&p - kParameters.data())];
}

/// "a, b or c".
std::string or_list(std::span<const std::string_view> values) {
    std::string out;
    for (std::size_t i = 0; i < values.size(); ++i) {
        out += (i == 0 ? "" : i + 1 == values.size() ? " or " : ", ") + std::string(values[i]);
    }
    return out;
}

std::size_t index_of(std::span<const std::string_view> values, std::string_view value) {
    std::size_t i = 0;
    while (i < values.size() && values[i] != value) {
        ++i;
    }
    return i;
}

/// A number as people write it: 4096, -36000, 0.5.
std::string format(double v) {
    std::ostringstream s;
    s.precision(15);
    s << v;
    return s.str();
}

/// The values or the range a parameter takes, for describe().
std::string domain(const Parameter &p) {
    const bool bounded = std::isfinite(p.min) && std::isfinite(p.max);
    switch (p.type) {
    case T::integer:
        return p.values.empty() ? format(p.min) + ".." + format(p.max) : or_list(p.values);
    case T::number:
    case T::numbers: return bounded ? format(p.min) + ".." + format(p.max) : "";
    case T::direction: return "not all zero";
    case T::choice:
    case T::choices: {
        std::string out;
        for (std::string_view v : p.values) {
            out += (out.empty() ? "" : " | ") + std::string(v);
        }
        return out;
    }
    case T::colour: // its help says how: hex in text, numbers in the document
    case T::name:
    case T::boolean: return "";
    }
    return "";
}

// --- text: query values and CLI flags --------------------------------------------------------

Error text_error(const Parameter &p, const std::string &what) {
    return Error{ErrorCode::invalid_argument, std::string(p.name) + " " + what};
}

/// `count` comma-separated finite numbers.
Result<std::vector<float>> text_numbers(const Parameter &p, std::string_view text,
                                        std::size_t count) {
    std::vector<float> out;
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t end = text.find(',', start);
        if (end == std::string_view::npos) {
            end = text.size();
        }
        const std::string_view item = text.substr(start, end - start);
        float v = 0;
        const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
        if (ec != std::errc() || ptr != item.data() + item.size() || !std::isfinite(v)) {
            return text_error(p, "must be " + std::to_string(count) +
                                     " comma-separated numbers, not '" + std::string(text) + "'");
        }
        out.push_back(v);
        start = end + 1;
    }
    if (out.size() != count) {
        return text_error(p, "must be " + std::to_string(count) + " comma-separated numbers");
    }
    return out;
}

/// Hex RRGGBB (or RRGGBBAA with 4 channels), '#' optional, sRGB: linear channels, alpha 1 unless
/// given.
Result<std::vector<float>> text_colour(const Parameter &p, std::string_view text) {
    std::string_view hex = text.substr(!text.empty() && text[0] == '#' ? 1 : 0);
    if ((hex.size() != 6 && (p.count != 4 || hex.size() != 8)) ||
        hex.find_first_not_of("0123456789abcdefABCDEF") != std::string_view::npos) {
        return text_error(p,
                          p.count == 4 ? "must be hex RRGGBB or RRGGBBAA" : "must be hex RRGGBB");
    }
    std::vector<float> c(std::size_t(p.count), 1.0f);
    for (std::size_t i = 0; i < hex.size() / 2; ++i) {
        int byte = 0;
        std::from_chars(hex.data() + i * 2, hex.data() + i * 2 + 2, byte, 16);
        c[i] = float(byte) / 255.0f;
    }
    // Hex colours are sRGB, as on the web; alpha is linear.
    for (std::size_t i = 0; i < 3; ++i) {
        c[i] = detail::srgb_to_linear(c[i]);
    }
    return c;
}

/// The scalar types' text readers: integer, number.
Result<Value> text_scalar(const Parameter &p, std::string_view text) {
    Value v;
    if (p.type == T::integer && !p.values.empty()) {
        if (index_of(p.values, text) == p.values.size()) {
            return text_error(p, "must be " + or_list(p.values));
        }
        std::from_chars(text.data(), text.data() + text.size(), v.number);
        return v;
    }
    auto n = text_numbers(p, text, 1);
    if (p.type == T::integer) {
        if (!n || (*n)[0] < p.min || (*n)[0] > p.max || (*n)[0] != std::floor((*n)[0])) {
            return text_error(p, "must be an integer from " + std::to_string(long(p.min)) + " to " +
                                     std::to_string(long(p.max)));
        }
    } else if (!n) {
        return n.error();
    } else if ((*n)[0] < p.min || (*n)[0] > p.max) {
        std::ostringstream s;
        s << "must be from " << p.min << " to " << p.max;
        return text_error(p, s.str());
    }
    v.number = (*n)[0];
    return v;
}

Result<Value> read_text(const Parameter &p, std::string_view text) {
    Value v;
    if (!p.word.empty() && text.substr(0, p.word.size()) == p.word) {
        const std::optional<int> index = read_word_index(p.word, text);
        if (!index) {
            return text_error(p, "must be " + std::string(p.word) + ", " + std::string(p.word) +
                                     ":N (N from 0) or " + std::to_string(p.count) +
                                     " comma-separated numbers, not '" + std::string(text) + "'");
        }
        v.index = std::size_t(*index);
        return v;
    }
    switch (p.type) {
    case T::integer:
    case T::number: return text_scalar(p, text);
    case T::numbers:
    case T::direction: {
        DOT3_TRY(n, text_numbers(p, text, p.type == T::direction ? 3 : std::size_t(p.count)));
        v.numbers = std::move(n.value());
        if (p.type == T::direction) {
            const Vec3f d{v.numbers[0], v.numbers[1], v.numbers[2]};
            if (!(detail::dotf(d, d) > 0)) {
                return text_error(p, "must not be zero");
            }
            const Vec3f unit = detail::normalizef(d);
            v.numbers.assign(unit.begin(), unit.end());
        }
        return v;
    }
    case T::choice:
        if ((v.index = index_of(p.values, text)) == p.values.size()) {
            return text_error(p, "must be " + or_list(p.values));
        }
        return v;
    case T::choices: {
        std::size_t start = 0;
        while (start <= text.size()) {
            const std::size_t comma = std::min(text.find(',', start), text.size());
            const std::string_view item = text.substr(start, comma - start);
            const std::size_t i = index_of(p.values, item);
            if (i == p.values.size()) {
                return text_error(p,
                                  "'" + std::string(item) + "' is not one of " + or_list(p.values));
            }
            if (v.indices.size() == std::size_t(p.count)) {
                return text_error(p, "takes at most " + std::to_string(p.count) + " items");
            }
            v.indices.push_back(i);
            start = comma + 1;
        }
        return v;
    }
    case T::colour: {
        DOT3_TRY(c, text_colour(p, text));
        v.numbers = std::move(c.value());
        return v;
    }
    case T::name:
        if (text.empty()) {
            return text_error(p, "must be an index or a name");
        }
        v.text = text;
        return v;
    case T::boolean:
        if (text != "true" && text != "false") {
            return text_error(p, "must be true or false");
        }
        v.index = text == "true";
        return v;
    }
    return text_error(p, "has no reader"); // not reached: every type is above
}

// --- JSON: scene document keys ---------------------------------------------------------------

Result<Value> read_json(const Parameter &p, const json &j, const std::string &path) {
    Value v;
    switch (p.type) {
    case T::integer: {
        DOT3_TRY(n, integer(j, path, long(p.min), long(p.max)));
        if (!p.values.empty() && index_of(p.values, std::to_string(*n)) == p.values.size()) {
            return bad(path, "must be " + or_list(p.values));
        }
        v.number = *n;
        return v;
    }
    case T::number: {
        DOT3_TRY(n, number(j, path, p.min, p.max));
        v.number = *n;
        return v;
    }
    case T::numbers:
    case T::colour: {
        DOT3_TRY(n, numbers(j, path, std::size_t(p.count), p.min, p.max));
        v.numbers = std::move(n.value());
        return v;
    }
    case T::direction: {
        DOT3_TRY(d, read_direction(j, path, p.min, p.max));
        v.numbers.assign(d->begin(), d->end());
        return v;
    }
    case T::choice: {
        DOT3_TRY(s, string(j, path, p.values));
        v.index = index_of(p.values, *s);
        return v;
    }
    case T::choices: {
        if (!j.is_array() || j.empty() || j.size() > std::size_t(p.count)) {
            return bad(path, "must be an array of 1 to " + std::to_string(p.count) + " of " +
                                 or_list(p.values));
        }
        for (std::size_t k = 0; k < j.size(); ++k) {
            DOT3_TRY(s, string(j[k], path + "[" + std::to_string(k) + "]", p.values));
            v.indices.push_back(index_of(p.values, *s));
        }
        return v;
    }
    case T::name:
        if (j.is_number_unsigned()) {
            v.text = std::to_string(j.get<std::uint64_t>());
        } else if (j.is_string() && !j.get<std::string>().empty()) {
            v.text = j.get<std::string>();
        } else {
            return bad(path, "must be an animation's index or name");
        }
        return v;
    case T::boolean:
        if (!j.is_boolean()) {
            return bad(path, "must be true or false");
        }
        v.index = j.get<bool>();
        return v;
    }
    return bad(path, "has no reader"); // not reached: every type is above
}

/// "output.width" -> {"output", "width"}; "time" -> {"", "time"}.
std::pair<std::string_view, std::string_view> split_key(std::string_view path) {
    const auto dot = path.find('.');
    return dot == std::string_view::npos ? std::pair{std::string_view(), path}
                                         : std::pair{path.substr(0, dot), path.substr(dot + 1)};
}

bool has_key(const json &document, std::string_view path) {
    const auto [section, key] = split_key(path);
    const auto it = document.find(std::string(section));
    return it != document.end() && it->contains(std::string(key));
}

} // namespace

std::span<const Parameter> parameters() {
    return kParameters;
}

const Parameter *find_parameter(std::string_view name) {
    for (const Parameter &p : kParameters) {
        if (!name.empty() && p.name == name) {
            return &p;
        }
    }
    return nullptr;
}

std::string describe(const Parameter &p) {
    std::string details = domain(p);
    if (!p.fallback.empty()) {
        details += (details.empty() ? "default " : ", default ") + std::string(p.fallback);
    }
    return std::string(p.help) + (details.empty() ? "" : " (" + details + ")");
}

Status apply_overrides(RenderOptions &o,
                       const std::map<std::string, std::string, std::less<>> &params) {
    for (const auto &[key, text] : params) {
        const Parameter *p = find_parameter(key);
        if (p == nullptr) {
            return Error{ErrorCode::invalid_argument, "unknown parameter '" + key + "'"};
        }
        DOT3_TRY(v, read_text(*p, text));
        row_of(*p).set(*v, o);
    }
    return Ok{};
}

std::vector<std::string_view> document_keys(std::string_view section) {
    std::vector<std::string_view> keys;
    for (const Parameter &p : kParameters) {
        const auto [s, key] = split_key(p.document);
        const std::string_view name = section.empty() && !s.empty() ? s : key;
        if (!p.document.empty() && (section.empty() || s == section) &&
            std::find(keys.begin(), keys.end(), name) == keys.end()) {
            keys.push_back(name);
        }
    }
    return keys;
}

Status read_document_options(const json &document, RenderOptions &o) {
    std::string_view checked; // the last object whose keys were checked
    for (const Row &row : kRows) {
        const Parameter &p = row.parameter;
        if (p.document.empty()) {
            continue;
        }
        const auto [section, key] = split_key(p.document);
        const json *holder = &document;
        if (!section.empty()) {
            const auto it = document.find(std::string(section));
            if (it == document.end()) {
                continue;
            }
            if (section != checked) {
                checked = section;
                if (auto s = only_keys(*it, "$." + std::string(section), document_keys(section));
                    !s) {
                    return s;
                }
            }
            holder = &*it;
        }
        const auto it = holder->find(std::string(key));
        if (it == holder->end()) {
            continue;
        }
        const std::string path = "$." + std::string(p.document);
        if (!p.needs.empty() && !has_key(document, p.needs)) {
            return bad(path, "needs " + std::string(p.needs));
        }
        DOT3_TRY(v, read_json(p, *it, path));
        row.set(*v, o);
    }
    return Ok{};
}

std::optional<int> read_word_index(std::string_view word, std::string_view text) {
    const std::string_view rest = text.substr(std::min(word.size(), text.size()));
    int index = 0;
    if (text.substr(0, word.size()) == word && (rest.empty() || rest[0] == ':')) {
        const char *begin = rest.data() + (rest.empty() ? 0 : 1), *end = rest.data() + rest.size();
        const auto [ptr, ec] = std::from_chars(begin, end, index);
        if (rest.empty() || (begin != end && ec == std::errc() && ptr == end && index >= 0)) {
            return index;
        }
    }
    return std::nullopt;
}

Result<bool> read_normal_y_down(const json &value, const std::string &path) {
    DOT3_TRY(v, read_json(*find_parameter("normal_y"), value, path));
    return v->index == 1;
}

Result<Vec3f> read_direction(const json &value, const std::string &path, double lo, double hi) {
    DOT3_TRY(d, vec<3>(value, path, lo, hi));
    if (!(detail::dotf(*d, *d) > 0)) {
        return bad(path, "must not be zero");
    }
    return detail::normalizef(*d);
}

} // namespace dot3
