#include "commands.hpp"

#include "batch_names.hpp"
#include "http_client.hpp"
#include "inputs.hpp"
#include "sha256.hpp"

#include "dot3/compare.hpp"
#include "dot3/encode.hpp"
#include "dot3/image.hpp"
#include "dot3/lint.hpp"
#include "dot3/parameters.hpp"
#include "dot3/render.hpp"
#include "dot3/render_context.hpp"
#include "dot3/sheet.hpp"
#include "dot3/tangents.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <thread>
#include <tuple>
#include <unistd.h>

namespace dot3::client {

namespace fs = std::filesystem;

namespace {

struct Args {
    std::map<std::string, std::string> values;
    std::vector<std::string> positional;
    bool help = false;
};

// Flags that take a value; anything else starting with '-' is an error.
Result<Args> parse_args(const std::vector<std::string> &args,
                        const std::set<std::string> &value_flags) {
    Args out;
    for (std::size_t i = 0; i < args.size(); ++i) {
        std::string a = args[i];
        if (a == "--help" || a == "-h") {
            out.help = true;
            continue;
        }
        if (a.size() > 1 && a[0] == '-') {
            std::string value;
            bool inline_value = false;
            if (auto eq = a.find('='); eq != std::string::npos && a.rfind("--", 0) == 0) {
                value = a.substr(eq + 1);
                a = a.substr(0, eq);
                inline_value = true;
            }
            if (!value_flags.count(a)) {
                return Error{ErrorCode::invalid_argument, "unknown option '" + a + "'"};
            }
            if (!inline_value) {
                if (i + 1 >= args.size()) {
                    return Error{ErrorCode::invalid_argument, a + " needs a value"};
                }
                value = args[++i];
            }
            out.values[a] = value;
        } else {
            out.positional.push_back(a);
        }
    }
    return out;
}

int fail(const Error &e, int code = kExitUsage) {
    std::cerr << "dot3: " << e.message << "\n";
    return code;
}

// The exit code for a failed render: the error table's exit column (dot3/result.hpp).
int exit_for(const Error &e) {
    switch (e.code) {
#define DOT3_ERROR_EXIT(name, status_code, exit_code, meaning)                                     \
    case ErrorCode::name: return exit_code;
        DOT3_ERROR_CODES(DOT3_ERROR_EXIT)
#undef DOT3_ERROR_EXIT
    }
    return kExitUsage;
}

// An error answer from dot3d as the CLI reports it: a 5xx is the server's failure (io_failed, exit
// 3), any other the request's (invalid_argument, exit 2).
ErrorCode code_for_answer(int status) {
    return status >= 500 ? ErrorCode::io_failed : ErrorCode::invalid_argument;
}

// `dot3 render`'s own options; every other render flag is a parameter (dot3/parameters.hpp).
const std::pair<const char *, const char *> kRenderOwnOptions[] = {
    {"-o OUT", "with one INPUT, the image to write, its format from the extension (.png, .jpg, "
               ".jpeg, .webp) unless --format names one (an existing directory: "
               "OUT/<INPUT's stem>.png); with several, the directory to write each <stem>.png "
               "into, made if missing (default: beside each INPUT, its name with .png; .jpg or "
               ".webp with --format)"},
    {"--scene FILE.json", "a scene document (lights, material, camera...) for a .glb/.gltf"},
    {"--server URL", "render on dot3d at URL, retrying 429/503 as Retry-After says"}};

std::set<std::string> render_flags() {
    std::set<std::string> flags;
    for (const auto &[option, help] : kRenderOwnOptions) {
        flags.insert(std::string(option).substr(0, std::string(option).find(' ')));
    }
    for (const Parameter &p : parameters()) {
        if (!p.flag.empty()) {
            flags.insert(std::string(p.flag));
        }
    }
    return flags;
}

// Render flags become the same parameters as the HTTP query.
Status render_params(const Args &a, JobInput &job) {
    for (const auto &[flag, value] : a.values) {
        if (flag == "--environment" &&
            std::find(std::begin(kEnvironmentNames), std::end(kEnvironmentNames), value) ==
                std::end(kEnvironmentNames)) {
            // --environment FILE: a user environment (.hdr or .exr), sent as the multipart part
            // `environment` with --server and decoded by load_job without.
            auto bytes = read_file(value);
            if (!bytes) {
                return Error{bytes.error().code,
                             "environment must be neutral, none or an .hdr or .exr file: " +
                                 bytes.error().message};
            }
            job.environment = std::move(*bytes);
            continue;
        }
        for (const Parameter &p : parameters()) {
            if (!p.flag.empty() && p.flag == flag) {
                job.params[std::string(p.name)] = value;
            }
        }
    }
    return Ok{};
}

std::string server_of(const Args &a) {
    if (auto it = a.values.find("--server"); it != a.values.end()) {
        return it->second;
    }
    const char *env = std::getenv("DOT3_SERVER");
    return env != nullptr ? env : "";
}

// In-process limits: the library's defaults (a 1 GiB memory budget for the user's own files),
// or DOT3_REQUEST_MEMORY_MB as dot3d reads it.
LoadLimits local_limits() {
    LoadLimits limits;
    if (const char *env = std::getenv("DOT3_REQUEST_MEMORY_MB"); env != nullptr && *env != '\0') {
        char *end = nullptr;
        const unsigned long long mb = std::strtoull(env, &end, 10);
        if (end != nullptr && *end == '\0' && mb >= 16 && mb <= (1ull << 20)) {
            limits.budget.max_bytes = std::size_t(mb) << 20;
        }
    }
    return limits;
}

// What the render or tangents run said of the input (dot3d's X-Dot3-Notes): one stderr line each.
void print_notes(const std::string &input, const std::vector<std::string> &notes) {
    std::set<std::string_view> said; // a sheet's cells each say what their render said
    for (const auto &note : notes) {
        if (!said.insert(note).second) {
            continue;
        }
        std::cerr << "dot3: note: " << input << ": " << note << "\n";
    }
}

// Renders a loaded job in-process: the same library calls as dot3d's render worker.
Result<std::vector<std::uint8_t>> render_in_process(RenderContext &context,
                                                    const SceneDocument &doc,
                                                    std::vector<std::string> &notes) {
    const auto encoding = encode_options(doc.options);
    if (!encoding) {
        return encoding.error();
    }
    RenderStats stats;
    auto answer = render_answer(context, doc.scene, doc.options, *encoding, &stats);
    notes = std::move(stats.notes);
    return answer;
}

Result<std::vector<std::uint8_t>> render_via_server(const std::string &server, const JobInput &job,
                                                    std::vector<std::string> &notes) {
    auto reply = post_job_by_asset(server, "/v1/render", job);
    if (!reply) {
        return reply.error();
    }
    if (reply->status != 200) {
        auto j = nlohmann::json::parse(reply->body, nullptr, false);
        std::string message = reply->body;
        if (!j.is_discarded() && j.contains("error") && j["error"].is_object()) {
            const auto text = [&](const char *key) {
                const nlohmann::json v = j["error"].value(key, nlohmann::json());
                return v.is_string() ? v.get<std::string>()
                       : v.is_null() ? std::string()
                                     : v.dump();
            };
            message = text("code") + ": " + text("message");
        }
        return Error{code_for_answer(reply->status),
                     "dot3d answered " + std::to_string(reply->status) + ": " + message};
    }
    notes = std::move(reply->notes);
    return std::vector<std::uint8_t>(reply->body.begin(), reply->body.end());
}

Result<std::unique_ptr<RenderContext>> make_context() {
    return RenderContext::create(ContextOptions::from_environment());
}

// A render context made the first time an asset needs one, on the thread that owns the slot, so
// that an input refused before rendering never pays for EGL and llvmpipe (about 0.2 s). A failure
// to make it is kept and answered again, not retried for every asset.
class LazyContext {
  public:
    Result<RenderContext *> get() {
        if (!context_ && !error_) {
            auto made = make_context();
            if (made) {
                context_ = std::move(made.value());
            } else {
                error_ = made.error();
            }
        }
        if (error_) {
            return *error_;
        }
        return context_.get();
    }

  private:
    std::unique_ptr<RenderContext> context_;
    std::optional<Error> error_;
};

// Why one asset was not written, and the exit code `dot3 render` gives that failure.
struct AssetFailure {
    Error error;
    int exit_code;
};

// One asset of `dot3 render` or `dot3 batch`: INPUT (with --scene's document `scene`, if any)
// rendered with the render flags in `a` on `server`, or in-process on `context` without one, and
// written to `out`. Returns nothing when `out` was written.
std::optional<AssetFailure> render_asset(const Args &a, const std::string &server,
                                         LazyContext &context, const std::string &input,
                                         const std::string &scene, const std::string &out) {
    auto job = read_input(input, scene);
    if (!job) {
        return AssetFailure{job.error(), kExitUsage};
    }
    if (auto s = render_params(a, *job); !s) {
        return AssetFailure{s.error(), kExitUsage};
    }
    // Without --format, -o's extension names the format (.png, .jpg, .jpeg, .webp); with it, an
    // extension naming another format is a mistake, not a request to write mislabelled bytes.
    if (const auto named = format_of_path(out)) {
        const std::string ext(kImageFormatNames[std::size_t(*named)]);
        if (auto it = job->params.find("format"); it == job->params.end()) {
            job->params["format"] = ext;
        } else if (it->second != ext) {
            return AssetFailure{{ErrorCode::invalid_argument,
                                 "--format " + it->second + " but '" + out + "' names " + ext},
                                kExitUsage};
        }
    }
    Result<std::vector<std::uint8_t>> png = Error{ErrorCode::internal, ""};
    std::vector<std::string> notes;
    if (!server.empty()) {
        png = render_via_server(server, *job, notes);
    } else {
        // Loaded (parsed and checked) before the context is asked for: a bad input is reported
        // without first paying for EGL.
        auto doc = load_job(*job, local_limits());
        if (!doc) {
            return AssetFailure{doc.error(), exit_for(doc.error())};
        }
        auto c = context.get();
        if (!c) {
            return AssetFailure{c.error(), kExitServer};
        }
        png = render_in_process(**c, *doc, notes);
    }
    print_notes(input, notes);
    if (!png) {
        return AssetFailure{png.error(), exit_for(png.error())};
    }
    if (auto s = write_file(out, *png); !s) {
        return AssetFailure{s.error(), kExitUsage};
    }
    return std::nullopt;
}

// One option of --help: "  --size N               what it does", wrapped at 100 columns under
// its own column.
std::string help_line(const std::string &option, const std::string &help) {
    constexpr std::size_t kColumn = 25, kWidth = 100;
    std::string out = "  " + option;
    out += std::string(out.size() + 2 > kColumn ? 2 : kColumn - out.size(), ' ');
    std::size_t line_start = 0;
    std::istringstream words(help);
    bool first = true;
    for (std::string word; words >> word; first = false) {
        if (!first && out.size() - line_start + 1 + word.size() > kWidth) {
            out += "\n";
            line_start = out.size();
            out += std::string(kColumn, ' ');
        } else if (!first) {
            out += ' ';
        }
        out += word;
    }
    return out + "\n";
}

std::string render_help() {
    std::string out = R"(dot3 render INPUT... [-o OUT] [options]

Renders a .glb, a .gltf (with its files beside it) or a scene .json to a PNG (or JPEG or WebP:
--format, or -o's extension), in-process, or through dot3d with --server URL (or DOT3_SERVER);
the bytes are the same either way. Several INPUTs are rendered in turn with the same options in
one process (one render context), each to OUT/<its stem>.png with -o, else beside it; two INPUTs
that would write the same image are refused (exit 2) before any is rendered. A failed INPUT is
reported by name and the others are still rendered; the exit code is the highest of the
failures'.

)";
    for (const auto &[option, help] : kRenderOwnOptions) {
        out += help_line(option, help);
    }
    for (const Parameter &p : parameters()) {
        if (!p.flag.empty()) {
            out += help_line(std::string(p.flag) + " " + std::string(p.metavar), describe(p));
        }
    }
    return out + R"(
Every option but -o, --scene and --server is also a query parameter of dot3d's POST /v1/render,
spelt in snake_case (--light-color: light_color).

Examples:
  dot3 render helmet.glb -o helmet.png --size 256 --yaw 30
  dot3 render walk.glb --frames 16 --columns 4 --size 128 -o walk-sheet.png
  dot3 render scene.json --view handedness -o seams.png
  dot3 render helmet.glb --server http://127.0.0.1:8080 -o thumb.png
  dot3 render helmet.glb boots.gltf scene.json -o thumbs --size 256
  dot3 render helmet.glb -o thumb.webp --quality 85
  dot3 render scene.json --view normal --bit-depth 16 -o normals16.png
)";
}

// The extension of the files `dot3 render` and `dot3 batch` name themselves: --format's (.png
// without it, and for a --format the parameter table will refuse).
std::string_view output_extension(const Args &a) {
    if (auto it = a.values.find("--format"); it != a.values.end()) {
        for (std::size_t i = 0; i < std::size(kImageFormatNames); ++i) {
            if (kImageFormatNames[i] == it->second) {
                return file_extension(ImageFormat(i));
            }
        }
    }
    return ".png";
}

// Where `dot3 render` writes each of `inputs`: with one INPUT, -o is the file (an existing
// directory: DIR/<stem>.png); with several, -o is the directory (made here, once no two INPUTs
// collide); without -o, beside each INPUT. Two INPUTs that would write the same file are refused
// before anything is written, naming both.
Result<std::vector<std::string>> render_outputs(const Args &a,
                                                const std::vector<std::string> &inputs) {
    const std::string ext(output_extension(a));
    std::vector<std::string> outs;
    const auto o = a.values.find("-o");
    std::error_code ec;
    const bool to_dir =
        o != a.values.end() && (inputs.size() > 1 || fs::is_directory(o->second, ec));
    for (const std::string &input : inputs) {
        if (to_dir) {
            outs.push_back(
                (fs::path(o->second) / fs::path(input).filename().replace_extension(ext)).string());
        } else if (o != a.values.end()) {
            outs.push_back(o->second);
        } else {
            outs.push_back(fs::path(input).replace_extension(ext).string());
        }
    }
    std::map<std::string, std::size_t> first_for;
    for (std::size_t i = 0; i < outs.size(); ++i) {
        const std::string key = fs::path(outs[i]).lexically_normal().string();
        if (auto [it, added] = first_for.emplace(key, i); !added) {
            return Error{ErrorCode::invalid_argument, "'" + inputs[it->second] + "' and '" +
                                                          inputs[i] + "' would both write '" +
                                                          outs[i] + "'"};
        }
    }
    if (to_dir) {
        fs::create_directories(o->second, ec);
        if (ec || !fs::is_directory(o->second, ec)) {
            return Error{ErrorCode::invalid_argument,
                         "-o '" + o->second + "' must be a directory for several inputs" +
                             (ec ? ": " + ec.message() : "")};
        }
    }
    return outs;
}

int cmd_render(const std::vector<std::string> &raw) {
    auto a = parse_args(raw, render_flags());
    if (!a) {
        return fail(a.error());
    }
    if (a->help) {
        std::cout << render_help();
        return kExitOk;
    }
    const std::vector<std::string> &inputs = a->positional;
    if (inputs.empty()) {
        return fail({ErrorCode::invalid_argument,
                     "render takes one or more INPUT files (see dot3 render --help)"});
    }
    const auto outs = render_outputs(*a, inputs);
    if (!outs) {
        return fail(outs.error());
    }
    const std::string scene = a->values.count("--scene") ? a->values.at("--scene") : "";
    const std::string server = server_of(*a);
    LazyContext context;
    int code = kExitOk;
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        const auto failure = render_asset(*a, server, context, inputs[i], scene, (*outs)[i]);
        if (failure) {
            // One INPUT's failures read as they always have; with several, each names its INPUT.
            std::cerr << "dot3: " << (inputs.size() > 1 ? inputs[i] + ": " : "")
                      << failure->error.message << "\n";
            code = std::max(code, failure->exit_code);
        }
    }
    return code;
}

constexpr const char *kTangentsHelp =
    R"(dot3 tangents INPUT -o OUT.glb [--basis mikktspace|seed] [--server URL]

Writes the asset as GLB with TANGENT on every primitive that has UVs (computed with --basis,
default mikktspace), everything else unchanged. Vertices are split only where a mirror seam or
MikkTSpace needs two frames at one vertex. A scene .json gives its gltf, or its mesh as one
glTF primitive with its material and base colour and normal textures; lights, camera and the
other render options are left out (stderr says which).

Examples:
  dot3 tangents model.gltf -o model-tangents.glb
  dot3 tangents scene.json -o scene-mesh.glb
)";

int cmd_tangents(const std::vector<std::string> &raw) {
    auto a = parse_args(raw, {"-o", "--basis", "--server"});
    if (!a) {
        return fail(a.error());
    }
    if (a->help) {
        std::cout << kTangentsHelp;
        return kExitOk;
    }
    if (a->positional.size() != 1 || !a->values.count("-o")) {
        return fail({ErrorCode::invalid_argument,
                     "tangents takes one INPUT and -o OUT.glb (see dot3 tangents --help)"});
    }
    const std::string basis = a->values.count("--basis") ? a->values.at("--basis") : "mikktspace";
    if (basis != "mikktspace" && basis != "seed") {
        return fail({ErrorCode::invalid_argument, "--basis must be mikktspace or seed"});
    }
    const BasisMethod method = basis == "seed" ? BasisMethod::seed : BasisMethod::mikktspace;
    const std::string &input = a->positional[0];
    const std::string &output = a->values.at("-o");
    const std::string server = server_of(*a);
    // Alone in its process, the CLI gives the bases every core (the bytes are the same for any
    // count); dot3d keeps one thread a job.
    const int threads = int(std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
    std::string ext = std::filesystem::path(input).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    if (server.empty() && ext == ".glb" && !same_file(input, output)) {
        // A GLB in-process: read where the page cache holds it, written in one pass, never held
        // whole (the output is written before the mapping of its input goes). The BIN chunk is
        // read and written from the mapping; only when the model holds a copy of it (compressed
        // data) are the mapping's pages dropped once parsed.
        auto mapped = MappedFile::open(input);
        if (!mapped) {
            return fail(mapped.error());
        }
        const auto write = [&output](GlbPieces pieces) { return write_pieces(output, pieces); };
        std::vector<std::string> notes;
        if (auto s = write_tangents(mapped->bytes(), write, {}, method, local_limits(), threads,
                                    &notes, [&mapped] { mapped->release_pages(); });
            !s) {
            return fail(s.error());
        }
        print_notes(input, notes);
        return kExitOk;
    }
    auto job = read_input(input, "");
    if (!job) {
        return fail(job.error());
    }
    std::vector<std::uint8_t> glb;
    if (!server.empty()) {
        job->params["basis"] = basis;
        auto reply = post_job_by_asset(server, "/v1/tangents", *job);
        if (!reply) {
            return fail(reply.error(), kExitServer);
        }
        if (reply->status != 200) {
            std::cerr << "dot3: dot3d answered " << reply->status << ": " << reply->body << "\n";
            return exit_for({code_for_answer(reply->status), ""});
        }
        glb.assign(reply->body.begin(), reply->body.end());
        print_notes(input, reply->notes);
    } else {
        std::vector<std::string> notes;
        auto r = job->kind == JobInput::Kind::scene_document
                     ? add_tangents_to_document(
                           std::string_view(reinterpret_cast<const char *>(job->body.data()),
                                            job->body.size()),
                           job->files, method, local_limits(), threads, &notes)
                     : add_tangents(job->body, job->files, method, local_limits(), threads, &notes);
        if (!r) {
            return fail(r.error());
        }
        glb = std::move(r.value());
        print_notes(input, notes);
    }
    if (auto s = write_file(output, glb); !s) {
        return fail(s.error());
    }
    return kExitOk;
}

std::string xml_escape(const std::string &s) {
    std::string out;
    for (char c : s) {
        switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        default: out += c;
        }
    }
    return out;
}

constexpr const char *kLintHelp =
    R"(dot3 lint INPUT... [--format text|json|junit] [-o FILE] [--fail-on error|warning|never]
          [--max-stretch X] [--max-skew DEGREES] [--max-seam DEGREES]

Checks assets against the authoring rules of texture-space bump mapping: mirrored, degenerate,
stretched and skewed UV mappings, missing or invalid tangents and normals, non-finite values and
indices out of range; a glTF or GLB is also validated as glTF 2.0 (gltf_invalid, each finding with
a JSON pointer). Exit 1 when a finding is at or above --fail-on (default error).

  --format text|json|junit   text (default), the JSON report of POST /v1/lint, or JUnit XML
                             (one testcase per asset and check) for CI systems
  -o FILE                    write the report there instead of standard output
  --fail-on LEVEL            error | warning | never

  --max-stretch X            uv_stretched past |S|/|T| of X or 1/X (default 2)
  --max-skew DEGREES         uv_skewed past this many degrees from perpendicular (default 30)
  --max-seam DEGREES         seam_visible past this many degrees between the world-space normals
                             on the two sides of a smooth UV seam (default 10)

tangent_invalid is reported past 0.01 from unit length.

Example:
  dot3 lint assets/*.glb --format junit -o lint.xml --fail-on warning
)";

// Whether a finding fails the run under --fail-on `fail_on` (error, warning or never).
bool fails_under(const LintIssue &issue, const std::string &fail_on) {
    return (fail_on == "error" && issue.severity == Severity::error) ||
           (fail_on == "warning" && issue.severity != Severity::info);
}

// --max-stretch and --max-skew, each within its range, over the defaults.
Result<LintThresholds> lint_thresholds(const Args &a) {
    LintThresholds thresholds;
    for (const auto &[flag, name] :
         {std::pair{"--max-stretch", "max_stretch"}, std::pair{"--max-skew", "max_skew"},
          std::pair{"--max-seam", "max_seam"}}) {
        if (auto it = a.values.find(flag); it != a.values.end()) {
            if (auto s = set_lint_threshold(thresholds, name, it->second, flag); !s) {
                return s.error();
            }
        }
    }
    return thresholds;
}

// One asset's report as text: a summary line, then a line per finding.
void write_lint_text(std::ostream &out, const std::string &input, const LintReport &report) {
    out << input << ": " << (report.ok() ? "ok" : "FAILED") << " (" << report.errors << " errors, "
        << report.warnings << " warnings, " << report.infos << " infos)\n";
    for (const auto &i : report.issues) {
        out << "  " << to_string(i.severity) << " " << i.code;
        if (i.mesh >= 0) {
            out << " mesh " << i.mesh << " primitive " << i.primitive;
        }
        if (!i.pointer.empty()) {
            out << " at " << i.pointer;
        }
        out << " (" << i.count << "): " << i.message;
        if (!i.triangles.empty()) {
            out << " [triangles";
            for (auto t : i.triangles) {
                out << " " << t;
            }
            out << (i.count > i.triangles.size() ? " ...]" : "]");
        }
        out << "\n";
    }
}

// The reports of `dot3 lint` in JUnit XML: a testsuite per asset, a testcase per check (every
// known code, then any other the report holds), failing where a finding fails the run.
class LintJunit {
  public:
    explicit LintJunit(std::string fail_on) : fail_on_(std::move(fail_on)) {}

    void add(const std::string &input, const LintReport &report) {
        suites_ << "  <testsuite name=\"" << xml_escape(input) << "\" tests=\""
                << std::size(kLintCodes) << "\">\n";
        std::vector<std::string> codes(kLintCodes.begin(), kLintCodes.end());
        for (const auto &i : report.issues) {
            if (std::find(codes.begin(), codes.end(), i.code) == codes.end()) {
                codes.push_back(i.code);
            }
        }
        for (const auto &code : codes) {
            add_case(input, report, code);
        }
        suites_ << "  </testsuite>\n";
    }

    std::string document() const {
        return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"dot3 lint\" "
               "tests=\"" +
               std::to_string(tests_) + "\" failures=\"" + std::to_string(failures_) + "\">\n" +
               suites_.str() + "</testsuites>\n";
    }

  private:
    void add_case(const std::string &input, const LintReport &report, const std::string &code) {
        ++tests_;
        suites_ << "    <testcase classname=\"" << xml_escape(input) << "\" name=\"" << code
                << "\"";
        std::string failures_xml;
        for (const auto &i : report.issues) {
            if (i.code != code) {
                continue;
            }
            std::string text = std::string(to_string(i.severity)) + ": " + i.message + " (" +
                               std::to_string(i.count) + " in mesh " + std::to_string(i.mesh) +
                               " primitive " + std::to_string(i.primitive) + ")";
            if (fails_under(i, fail_on_)) {
                failures_xml +=
                    "      <failure type=\"" + code + "\" message=\"" + xml_escape(text) + "\"/>\n";
            } else {
                failures_xml += "      <system-out>" + xml_escape(text) + "</system-out>\n";
            }
        }
        if (failures_xml.find("<failure") != std::string::npos) {
            ++failures_;
        }
        suites_ << (failures_xml.empty() ? "/>\n" : ">\n" + failures_xml + "    </testcase>\n");
    }

    std::string fail_on_;
    std::ostringstream suites_;
    std::size_t tests_ = 0, failures_ = 0;
};

int cmd_lint(const std::vector<std::string> &raw) {
    auto a = parse_args(
        raw, {"--format", "-o", "--fail-on", "--max-stretch", "--max-skew", "--max-seam"});
    if (!a) {
        return fail(a.error());
    }
    if (a->help) {
        std::cout << kLintHelp;
        return kExitOk;
    }
    const std::string format = a->values.count("--format") ? a->values.at("--format") : "text";
    const std::string fail_on = a->values.count("--fail-on") ? a->values.at("--fail-on") : "error";
    if (format != "text" && format != "json" && format != "junit") {
        return fail({ErrorCode::invalid_argument, "--format must be text, json or junit"});
    }
    if (fail_on != "error" && fail_on != "warning" && fail_on != "never") {
        return fail({ErrorCode::invalid_argument, "--fail-on must be error, warning or never"});
    }
    if (a->positional.empty()) {
        return fail({ErrorCode::invalid_argument,
                     "lint takes one or more INPUT files (see dot3 lint --help)"});
    }
    const auto thresholds = lint_thresholds(*a);
    if (!thresholds) {
        return fail(thresholds.error());
    }
    bool failed = false;
    std::ostringstream out;
    nlohmann::json json_reports = nlohmann::json::array();
    LintJunit junit(fail_on);
    for (const std::string &input : a->positional) {
        auto job = read_input(input, "");
        if (!job) {
            return fail(job.error());
        }
        auto doc = load_job(*job, local_limits());
        LintReport report =
            doc ? lint_scene(doc->scene, *thresholds) : lint_load_error(doc.error());
        add_gltf_validation(report, validate_job_gltf(*job, local_limits()), !doc);
        for (const auto &i : report.issues) {
            failed = failed || fails_under(i, fail_on);
        }
        if (format == "text") {
            write_lint_text(out, input, report);
        } else if (format == "json") {
            auto j = nlohmann::json::parse(lint_json(report));
            j["asset"] = input;
            json_reports.push_back(j);
        } else {
            junit.add(input, report);
        }
    }
    const std::string text =
        format == "text" ? out.str()
        : format == "json"
            ? (json_reports.size() == 1 ? json_reports[0] : json_reports)
                      .dump(2, ' ', false, nlohmann::json::error_handler_t::replace) +
                  "\n"
            : junit.document();
    if (a->values.count("-o")) {
        if (auto s =
                write_file(a->values.at("-o"), std::vector<std::uint8_t>(text.begin(), text.end()));
            !s) {
            return fail(s.error());
        }
    } else {
        std::cout << text;
    }
    return failed ? kExitCheckFailed : kExitOk;
}

constexpr const char *kDiffHelp =
    R"(dot3 diff A B [--metric rmse|ssim|flip] [--max-rmse X] [--max-ssim-loss X] [--max-flip X]
          [--threshold T] [-o HEATMAP.png]

Compares two images of the same size (PNG or JPEG) with one or more metrics. Exit 1 when the
sizes differ or a checked metric is over its threshold.

  --metric M          the metric to report and heat-map: rmse (default), ssim or flip
  --max-rmse X        rmse: root mean square difference over RGBA in 8-bit levels (default 2.0)
  --max-ssim-loss X   ssim: 1 - mean SSIM, SSIM on luma with an 11x11 Gaussian window, sigma 1.5
                      (Wang et al. 2004) (default 0.01)
  --max-flip X        flip: the mean of a FLIP-style perceptual error, 0..1 (Andersson et al.
                      2020) at 67 pixels per degree (default 0.05)
  --threshold T       rmse: also report the share of pixels whose largest channel difference is
                      over T (default 8)
  -o HEATMAP.png      the chosen metric per pixel, black (equal) through red to yellow: rmse at a
                      difference of 64 levels, ssim at a loss of 1, flip at an error of 1

Every metric named by --metric or by its --max-* flag is checked, each against its threshold
(its default where its flag is not given); with none named, rmse. Images are composited over
black for ssim and flip (docs/diff-metrics.md says what each computes).

Examples:
  dot3 diff golden/helmet.png out/helmet.png --max-rmse 1.5 -o diff.png
  dot3 diff golden/helmet.png out/helmet.png --metric ssim --max-ssim-loss 0.005
  dot3 diff golden/helmet.png out/helmet.png --metric flip -o flip.png
)";

// The metrics `dot3 diff` checks and their thresholds, in the order rmse, ssim, flip.
struct DiffCheck {
    const char *metric;
    const char *flag;
    double threshold;
    bool checked = false;
};

int cmd_diff(const std::vector<std::string> &raw) {
    auto a = parse_args(
        raw, {"--metric", "--max-rmse", "--max-ssim-loss", "--max-flip", "--threshold", "-o"});
    if (!a) {
        return fail(a.error());
    }
    if (a->help) {
        std::cout << kDiffHelp;
        return kExitOk;
    }
    if (a->positional.size() != 2) {
        return fail(
            {ErrorCode::invalid_argument, "diff takes two image files (see dot3 diff --help)"});
    }
    const auto number = [&](const char *flag, double fallback) -> Result<double> {
        if (!a->values.count(flag)) {
            return fallback;
        }
        char *end = nullptr;
        const double v = std::strtod(a->values.at(flag).c_str(), &end);
        if (end == a->values.at(flag).c_str() || *end != '\0' || !(v >= 0)) {
            return Error{ErrorCode::invalid_argument,
                         std::string(flag) + " must be a non-negative number"};
        }
        return v;
    };
    DiffCheck checks[] = {{"rmse", "--max-rmse", 2.0},
                          {"ssim", "--max-ssim-loss", 0.01},
                          {"flip", "--max-flip", 0.05}};
    std::string metric;
    if (a->values.count("--metric")) {
        metric = a->values.at("--metric");
        if (metric != "rmse" && metric != "ssim" && metric != "flip") {
            return fail({ErrorCode::invalid_argument, "--metric must be rmse, ssim or flip"});
        }
    }
    for (DiffCheck &c : checks) {
        auto t = number(c.flag, c.threshold);
        if (!t) {
            return fail(t.error());
        }
        c.threshold = *t;
        c.checked = metric == c.metric || a->values.count(c.flag) > 0;
        if (metric.empty() && c.checked) {
            metric = c.metric;
        }
    }
    if (metric.empty()) {
        metric = "rmse";
        checks[0].checked = true;
    }
    auto threshold = number("--threshold", 8.0);
    if (!threshold) {
        return fail(threshold.error());
    }
    Image images[2];
    for (int i = 0; i < 2; ++i) {
        auto bytes = read_file(a->positional[std::size_t(i)]);
        if (!bytes) {
            return fail(bytes.error());
        }
        auto image = decode_image(*bytes);
        if (!image) {
            return fail(
                {image.error().code, a->positional[std::size_t(i)] + ": " + image.error().message});
        }
        images[i] = std::move(image.value());
    }
    if (images[0].width != images[1].width || images[0].height != images[1].height) {
        std::cout << "size differs: " << images[0].width << "x" << images[0].height << " vs "
                  << images[1].width << "x" << images[1].height << "\n";
        return kExitCheckFailed;
    }
    const std::size_t pixels = std::size_t(images[0].width) * images[0].height;
    bool over = false;
    std::optional<Image> heat;
    for (const DiffCheck &c : checks) {
        if (!c.checked) {
            continue;
        }
        const std::string name = c.metric;
        const ComparisonMap m = name == "rmse"   ? compare_rmse(images[0], images[1])
                                : name == "ssim" ? compare_ssim(images[0], images[1])
                                                 : compare_flip(images[0], images[1]);
        double measured = m.value;
        if (name == "rmse") {
            const float largest = m.map.empty() ? 0 : *std::max_element(m.map.begin(), m.map.end());
            const auto beyond = std::count_if(m.map.begin(), m.map.end(), [&](float v) {
                return double(v) * 255 > *threshold + 1e-3;
            });
            const double psnr = m.value > 0 ? 20 * std::log10(255.0 / m.value) : INFINITY;
            std::printf("rmse %.4f  psnr %s dB  max %d  over-threshold %.4f%% (threshold %g)\n",
                        m.value, std::isinf(psnr) ? "inf" : std::to_string(psnr).c_str(),
                        int(std::lround(largest * 255)), 100.0 * double(beyond) / double(pixels),
                        *threshold);
        } else if (name == "ssim") {
            measured = 1 - m.value;
            std::printf("ssim %.6f  loss %.6f (max %g)\n", m.value, measured, c.threshold);
        } else {
            const float largest = m.map.empty() ? 0 : *std::max_element(m.map.begin(), m.map.end());
            std::printf("flip mean %.6f  max %.4f (max mean %g)\n", m.value, double(largest),
                        c.threshold);
        }
        over = over || measured > c.threshold;
        if (name == metric) {
            std::vector<float> shown = m.map;
            if (name == "ssim") {
                for (float &v : shown) {
                    v = 1 - v; // the loss: 0 where equal, as the other maps
                }
            }
            heat = heat_map(shown, images[0].width, images[0].height,
                            name == "rmse" ? 64.0f / 255.0f : 1.0f);
        }
    }
    if (a->values.count("-o") && heat) {
        auto png = encode_png(*heat);
        if (!png || !write_file(a->values.at("-o"), *png)) {
            return fail({ErrorCode::io_failed, "cannot write " + a->values.at("-o")});
        }
    }
    return over ? kExitCheckFailed : kExitOk;
}

constexpr const char *kBatchHelp =
    R"(dot3 batch DIR --out DIR [-j N] [--name TEMPLATE] [--view-presets P,...] [--formats F,...]
           [--manifest FILE] [render options]

Renders every .glb, .gltf and .json in DIR (not recursive) into OUT with N workers (default 1),
in-process or with --server URL: one image per asset, or one per view and format with
--view-presets and --formats. Shows a progress bar on a terminal; prints a summary (rendered,
failed, files, time) and writes a JSON manifest of every input, every file written and every
failure. A failed asset is reported and the others are still rendered; exit 1 if any failed.

  --name TEMPLATE      each file's name inside OUT (default {name}.{ext}, or {name}_{view}.{ext}
                       with several views); placeholders: {name} the input's stem, {index} its
                       position in DIR (from 1), {view} the preset or yaw<Y>_pitch<P>, {format}
                       png|jpeg|webp, {ext} png|jpg|webp, {size} WxH of the image written. A '/'
                       makes subfolders. Unknown placeholders, names escaping OUT, names that do
                       not end in their format's extension and two outputs with one name are
                       refused (exit 2) before anything is rendered
  --view-presets LIST  render each asset from each of these views: front, back, left, right, top,
                       bottom, iso (in place of --view-preset)
  --formats LIST       write each view in each of these formats: png, jpeg, webp (in place of
                       --format; --quality and --bit-depth apply to each)
  --manifest FILE      where the manifest goes (default OUT/manifest.json)

Examples:
  dot3 batch assets --out thumbs -j 2 --size 256
  dot3 batch assets --out thumbs --view-presets front,iso --formats png,webp \
      --name '{view}/{name}.{ext}'
)";

// The assets `dot3 batch` renders: DIR's .glb, .gltf and .json files (any case), sorted.
Result<std::vector<fs::path>> batch_inputs(const std::string &dir) {
    std::vector<fs::path> inputs;
    std::error_code ec;
    for (const auto &entry : fs::directory_iterator(dir, ec)) {
        std::string ext = entry.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(),
                       [](unsigned char c) { return char(std::tolower(c)); });
        if (entry.is_regular_file() && (ext == ".glb" || ext == ".gltf" || ext == ".json")) {
            inputs.push_back(entry.path());
        }
    }
    if (ec) {
        return Error{ErrorCode::io_failed, "cannot read folder '" + dir + "': " + ec.message()};
    }
    std::sort(inputs.begin(), inputs.end());
    return inputs;
}

// A comma-separated list of `flag` whose items are each one of `allowed`, none twice.
Result<std::vector<std::string>> choice_list(const std::string &flag, const std::string &text,
                                             std::span<const std::string_view> allowed) {
    std::vector<std::string> out;
    std::string names;
    for (std::string_view a : allowed) {
        names += (names.empty() ? "" : ", ") + std::string(a);
    }
    std::istringstream items(text);
    for (std::string item; std::getline(items, item, ',');) {
        if (std::find(allowed.begin(), allowed.end(), item) == allowed.end()) {
            return Error{ErrorCode::invalid_argument,
                         flag + ": '" + item + "' is not one of " + names};
        }
        if (std::find(out.begin(), out.end(), item) != out.end()) {
            return Error{ErrorCode::invalid_argument, flag + ": '" + item + "' is given twice"};
        }
        out.push_back(item);
    }
    if (out.empty() || text.back() == ',') {
        return Error{ErrorCode::invalid_argument,
                     flag + " needs a comma-separated list of " + names};
    }
    return out;
}

// One file a batch writes: an input's view in a format, the render flags that ask for it, and
// the name its template gives it before rendering ({size} unexpanded).
struct BatchOutput {
    Args args; // the batch's render flags, with this output's --view-preset and --format
    ImageFormat format = ImageFormat::png;
    NameFields fields;
};

// Everything one batch writes, decided and checked before anything is rendered.
struct BatchPlan {
    NameTemplate names;
    std::vector<std::string> views, formats;
    std::vector<std::vector<BatchOutput>> outputs; // for each input, each view and format
};

// {view} when no --view-presets are given: the --view-preset, "camera" for --camera, else the
// orbit's yaw and pitch as given (yaw0_pitch15 by default).
std::string view_label(const Args &a) {
    if (auto it = a.values.find("--view-preset"); it != a.values.end()) {
        return it->second;
    }
    if (a.values.count("--camera")) {
        return "camera";
    }
    const auto value = [&](const char *flag, const char *fallback) {
        auto it = a.values.find(flag);
        return it == a.values.end() ? std::string(fallback) : it->second;
    };
    return "yaw" + value("--yaw", "0") + "_pitch" + value("--pitch", "15");
}

// The batch's views, formats and names for `inputs`: bad lists, render flags the parameter table
// refuses (for any view and format), names escaping OUT, names whose extension is not their
// format's and two outputs with one name are errors, before anything is rendered.
Result<BatchPlan> plan_batch(const Args &a, const std::vector<fs::path> &inputs) {
    BatchPlan plan;
    for (const auto &[list, single] :
         {std::pair{"--view-presets", "--view-preset"}, std::pair{"--formats", "--format"}}) {
        if (a.values.count(list) && a.values.count(single)) {
            return Error{ErrorCode::invalid_argument,
                         std::string(list) + " and " + single + " cannot both be given"};
        }
    }
    if (auto it = a.values.find("--view-presets"); it != a.values.end()) {
        auto views = choice_list("--view-presets", it->second, kViewPresetNames);
        if (!views) {
            return views.error();
        }
        plan.views = std::move(views.value());
    }
    if (auto it = a.values.find("--formats"); it != a.values.end()) {
        auto formats = choice_list("--formats", it->second, kImageFormatNames);
        if (!formats) {
            return formats.error();
        }
        plan.formats = std::move(formats.value());
    }
    const auto name = a.values.find("--name");
    auto names = NameTemplate::parse(name != a.values.end()  ? name->second
                                     : plan.views.size() > 1 ? "{name}_{view}.{ext}"
                                                             : "{name}.{ext}");
    if (!names) {
        return names.error();
    }
    plan.names = std::move(names.value());
    // One output per view and format, each with the flags that ask for it, checked once here.
    std::vector<BatchOutput> kinds;
    for (std::size_t v = 0; v < std::max<std::size_t>(plan.views.size(), 1); ++v) {
        for (std::size_t f = 0; f < std::max<std::size_t>(plan.formats.size(), 1); ++f) {
            BatchOutput o{a, ImageFormat::png, {}};
            o.args.values.erase("--view-presets");
            o.args.values.erase("--formats");
            if (!plan.views.empty()) {
                o.args.values["--view-preset"] = plan.views[v];
            }
            if (!plan.formats.empty()) {
                o.args.values["--format"] = plan.formats[f];
            }
            JobInput probe;
            RenderOptions options = default_options();
            (void)render_params(o.args, probe);
            if (auto s = apply_overrides(options, probe.params); !s) {
                return s.error();
            }
            const auto encoding = encode_options(options);
            if (!encoding) {
                return encoding.error();
            }
            o.format = encoding->format;
            o.fields.view = view_label(o.args);
            o.fields.format = kImageFormatNames[std::size_t(encoding->format)];
            o.fields.ext = std::string(file_extension(encoding->format)).substr(1);
            kinds.push_back(std::move(o));
        }
    }
    std::map<std::string, std::string> first_for; // a name, lexically normal: who has it
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        std::vector<BatchOutput> &mine = plan.outputs.emplace_back(kinds);
        for (BatchOutput &o : mine) {
            o.fields.name = inputs[i].stem().string();
            o.fields.index = i + 1;
            const std::string out = plan.names.expand(o.fields);
            if (auto s = check_inside_out(out); !s) {
                return s.error();
            }
            if (format_of_path(out) != o.format) {
                return Error{ErrorCode::invalid_argument,
                             "--name '" + plan.names.text() + "' names the " + o.fields.format +
                                 " output '" + out + "'; end it with ." + o.fields.ext +
                                 " (or {ext})"};
            }
            const std::string who =
                inputs[i].filename().string() + " (" + o.fields.view + ", " + o.fields.format + ")";
            if (auto [it, added] =
                    first_for.emplace(fs::path(out).lexically_normal().string(), who);
                !added) {
                return Error{ErrorCode::invalid_argument, "--name '" + plan.names.text() +
                                                              "': " + it->second + " and " + who +
                                                              " would both write '" + out + "'"};
            }
        }
    }
    return plan;
}

// What a batch did with one input: each file written (as the manifest lists it) and each
// output that failed.
struct BatchResult {
    nlohmann::json outputs = nlohmann::json::array();
    nlohmann::json failures = nlohmann::json::array();
    std::size_t skipped = 0; // outputs not tried after the failure
};

// Renders one output of an input to a hidden file in OUT, then, its size known, moves it to its
// name (so an interrupted batch leaves no half-written image under an output's name).
std::optional<AssetFailure> write_output(const std::string &server, LazyContext &context,
                                         const fs::path &input, const fs::path &out_dir,
                                         const NameTemplate &names, BatchOutput &o, std::size_t k,
                                         BatchResult &result) {
    const fs::path partial =
        out_dir / (".dot3-batch-" + std::to_string(::getpid()) + "-" +
                   std::to_string(o.fields.index) + "-" + std::to_string(k) + "." + o.fields.ext);
    if (auto failure =
            render_asset(o.args, server, context, input.string(), "", partial.string())) {
        return failure;
    }
    auto bytes = read_file(partial.string());
    const auto size = bytes ? read_image_size(*bytes) : Result<ImageSize>(bytes.error());
    if (!size) {
        std::error_code ec;
        fs::remove(partial, ec);
        return AssetFailure{size.error(), kExitServer};
    }
    o.fields.size = std::to_string(size->width) + "x" + std::to_string(size->height);
    const std::string name = names.expand(o.fields);
    std::error_code ec;
    fs::create_directories((out_dir / name).parent_path(), ec);
    fs::rename(partial, out_dir / name, ec);
    if (ec) {
        fs::remove(partial, ec);
        return AssetFailure{{ErrorCode::io_failed,
                             "cannot write '" + (out_dir / name).string() + "': " + ec.message()},
                            kExitUsage};
    }
    result.outputs.push_back(
        {{"path", name},
         {"view", o.fields.view},
         {"format", o.fields.format},
         {"width", size->width},
         {"height", size->height},
         {"bytes", bytes->size()},
         {"sha256", server::sha256_hex(std::string_view(
                        reinterpret_cast<const char *>(bytes->data()), bytes->size()))}});
    return std::nullopt;
}

// The manifest: the batch's options, then each input in DIR's order with what it wrote and why
// anything failed.
nlohmann::json batch_manifest(const Args &a, const BatchPlan &plan,
                              const std::vector<fs::path> &inputs,
                              const std::vector<BatchResult> &results) {
    nlohmann::json items = nlohmann::json::array();
    std::size_t written = 0, failed = 0;
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        written += results[i].outputs.size();
        failed += results[i].failures.empty() ? 0 : 1;
        items.push_back({{"input", inputs[i].string()},
                         {"name", inputs[i].stem().string()},
                         {"index", i + 1},
                         {"ok", results[i].failures.empty()},
                         {"outputs", results[i].outputs},
                         {"failures", results[i].failures},
                         {"skipped", results[i].skipped}});
    }
    const auto &kind = plan.outputs.empty() ? std::vector<BatchOutput>{} : plan.outputs[0];
    nlohmann::json views = nlohmann::json::array(), formats = nlohmann::json::array();
    for (const BatchOutput &o : kind) {
        if (std::find(views.begin(), views.end(), o.fields.view) == views.end()) {
            views.push_back(o.fields.view);
        }
        if (std::find(formats.begin(), formats.end(), o.fields.format) == formats.end()) {
            formats.push_back(o.fields.format);
        }
    }
    return {
        {"dir", a.positional[0]},  {"out", a.values.at("--out")}, {"name", plan.names.text()},
        {"views", views},          {"formats", formats},          {"inputs_total", inputs.size()},
        {"inputs_failed", failed}, {"files_written", written},    {"inputs", items}};
}

int cmd_batch(const std::vector<std::string> &raw) {
    std::set<std::string> flags = render_flags();
    flags.insert({"--out", "-j", "--name", "--view-presets", "--formats", "--manifest"});
    flags.erase("-o");
    flags.erase("--scene");
    auto a = parse_args(raw, flags);
    if (!a) {
        return fail(a.error());
    }
    if (a->help) {
        std::cout << kBatchHelp;
        return kExitOk;
    }
    if (a->positional.size() != 1 || !a->values.count("--out")) {
        return fail(
            {ErrorCode::invalid_argument, "batch takes DIR and --out DIR (see dot3 batch --help)"});
    }
    int workers = 1;
    if (a->values.count("-j")) {
        workers = std::atoi(a->values.at("-j").c_str());
        if (workers < 1 || workers > 64) {
            return fail({ErrorCode::invalid_argument, "-j must be 1..64"});
        }
    }
    const auto found = batch_inputs(a->positional[0]);
    if (!found) {
        return fail(found.error());
    }
    const std::vector<fs::path> &inputs = *found;
    auto plan = plan_batch(*a, inputs);
    if (!plan) {
        return fail(plan.error());
    }
    const fs::path out_dir = a->values.at("--out");
    const std::string manifest_path = a->values.count("--manifest")
                                          ? a->values.at("--manifest")
                                          : (out_dir / "manifest.json").string();
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (!fs::is_directory(out_dir, ec)) {
        return fail({ErrorCode::invalid_argument,
                     "--out '" + out_dir.string() + "' is not a directory and cannot be made"});
    }
    const std::string server = server_of(*a);
    const bool tty = isatty(2) != 0;
    std::vector<BatchResult> results(inputs.size());
    std::atomic<std::size_t> next{0}, done{0}, failed{0};
    std::mutex print;
    const auto t0 = std::chrono::steady_clock::now();
    auto worker = [&] {
        LazyContext context;
        for (std::size_t i; (i = next.fetch_add(1)) < inputs.size();) {
            const fs::path &in = inputs[i];
            std::vector<BatchOutput> &outputs = plan->outputs[i];
            // An asset's first failure ends its outputs: the others would fail alike (a broken
            // file, a server that is down), and are counted as skipped.
            for (std::size_t k = 0; k < outputs.size(); ++k) {
                BatchOutput &o = outputs[k];
                const auto failure =
                    write_output(server, context, in, out_dir, plan->names, o, k, results[i]);
                if (!failure) {
                    continue;
                }
                results[i].skipped = outputs.size() - k - 1;
                results[i].failures.push_back({{"view", o.fields.view},
                                               {"format", o.fields.format},
                                               {"code", to_string(failure->error.code)},
                                               {"message", failure->error.message},
                                               {"exit_code", failure->exit_code}});
                std::lock_guard lock(print);
                std::cerr << (tty ? "\r\033[K" : "") << "dot3: " << in.filename().string()
                          << (outputs.size() > 1
                                  ? " (" + o.fields.view + ", " + o.fields.format + ")"
                                  : "")
                          << ": " << failure->error.message << "\n";
                break;
            }
            std::lock_guard lock(print);
            ++done;
            failed += results[i].failures.empty() ? 0 : 1;
            if (tty) {
                const std::size_t width = 30,
                                  filled = width * done / std::max<std::size_t>(inputs.size(), 1);
                std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, ' ')
                          << "] " << done << "/" << inputs.size() << std::flush;
            }
        }
    };
    std::vector<std::thread> threads;
    threads.reserve(std::size_t(std::max(workers, 0)));
    for (int i = 0; i < workers; ++i) {
        threads.emplace_back(worker);
    }
    for (auto &t : threads) {
        t.join();
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (tty) {
        std::cerr << "\n";
    }
    const nlohmann::json manifest = batch_manifest(*a, *plan, inputs, results);
    const std::string text =
        manifest.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    if (auto s = write_file(manifest_path, std::vector<std::uint8_t>(text.begin(), text.end()));
        !s) {
        return fail(s.error());
    }
    std::printf("rendered %zu, failed %zu, %zu files, %.2f s\n", done.load() - failed.load(),
                failed.load(), manifest["files_written"].get<std::size_t>(), seconds);
    return failed.load() > 0 ? kExitCheckFailed : kExitOk;
}

constexpr const char *kInfoHelp =
    R"(dot3 info

Opens the render context dot3 renders with here (EGL: the NVIDIA driver or Mesa's llvmpipe) and
prints its platform, device, vendor, renderer, GL version and most MSAA samples, then runs the
renderer's self-test (exit 0 when it passes, 3 when no context works). It takes no options.

Example:
  dot3 info
)";

int cmd_info(const std::vector<std::string> &raw) {
    auto a = parse_args(raw, {});
    if (!a) {
        return fail(a.error());
    }
    if (a->help) {
        std::cout << kInfoHelp;
        return kExitOk;
    }
    if (!a->positional.empty()) {
        return fail(
            {ErrorCode::invalid_argument, "info takes no arguments (see dot3 info --help)"});
    }
    auto context = make_context();
    if (!context) {
        return fail(context.error(), kExitServer);
    }
    const auto &i = context.value()->info();
    std::cout << "platform: " << i.platform << "\n"
              << "device:   " << i.device << "\n"
              << "vendor:   " << i.vendor << "\n"
              << "renderer: " << i.renderer << "\n"
              << "version:  " << i.version << "\n"
              << "samples:  " << i.max_samples << "\n";
    auto s = context.value()->self_test();
    std::cout << "self-test: " << (s ? "ok" : s.error().message) << "\n";
    return s ? kExitOk : kExitServer;
}

} // namespace

std::string usage() {
    return R"(dot3: render, fix and check bump-mapped 3D assets.

Usage:
  dot3 render INPUT... [-o OUT] [options]         render .glb, .gltf or scene .json files to PNG
  dot3 tangents INPUT -o OUT.glb [--basis M]      write the asset with TANGENT added
  dot3 lint INPUT... [--format text|json|junit]   check assets against the authoring rules
  dot3 diff A B [--metric rmse|ssim|flip]        compare two renders
  dot3 batch DIR --out DIR [-j N] [--name T]      render every asset in a folder
  dot3 info                                       the render context dot3 gets here

`dot3 COMMAND --help` shows each command's options and examples. With --server URL (or
DOT3_SERVER) render, tangents and batch run on dot3d instead of in-process.

Exit codes: 0 ok, 1 a check failed, 2 bad usage or input, 3 server or network failure.
)";
}

int run_command(const std::string &command, const std::vector<std::string> &args) {
    if (command == "render")
        return cmd_render(args);
    if (command == "tangents")
        return cmd_tangents(args);
    if (command == "lint")
        return cmd_lint(args);
    if (command == "diff")
        return cmd_diff(args);
    if (command == "batch")
        return cmd_batch(args);
    if (command == "info")
        return cmd_info(args);
    std::cerr << "dot3: unknown command '" << command << "' (see dot3 --help)\n";
    return kExitUsage;
}

} // namespace dot3::client
