// The request vocabulary (dot3/parameters.hpp) and everything made from it agree: dot3d's query
// parser and OpenAPI document, apply_overrides, the scene document's keys, and `dot3 render`'s
// flags and --help each take exactly the table's parameters.

#include "dot3/parameters.hpp"

#include "body.hpp"
#include "service.hpp"

#include "dot3/render.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace {

using dot3::Parameter;
using dot3::ParameterType;
using nlohmann::json;
using Params = std::map<std::string, std::string, std::less<>>;

std::set<std::string> query_names() {
    std::set<std::string> names;
    for (const Parameter &p : dot3::parameters()) {
        if (!p.name.empty()) {
            names.insert(std::string(p.name));
        }
    }
    return names;
}

// Names that look like parameters but are not query parameters: the document-only keys among them.
std::vector<std::string> not_query_names() {
    std::vector<std::string> names = {"zoom", "Width", "light-color", "output.width", "method", ""};
    for (const Parameter &p : dot3::parameters()) {
        if (p.name.empty()) {
            names.push_back(std::string(p.document.substr(p.document.find('.') + 1)));
        }
    }
    return names;
}

struct CliRun {
    int code = -1;
    std::string out; // stdout and stderr together
};

CliRun dot3_cli(const std::string &args) {
    CliRun r;
    if (FILE *p = popen((std::string(DOT3_BIN) + " " + args + " 2>&1").c_str(), "r")) {
        char buf[4096];
        while (std::size_t n = fread(buf, 1, sizeof buf, p)) {
            r.out.append(buf, n);
        }
        const int status = pclose(p);
        r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    return r;
}

// What a render is asked to do, as text, to compare two ways of asking.
std::string dump(const dot3::RenderOptions &o) {
    std::ostringstream s;
    const auto list = [&](const auto &a) {
        for (float v : a)
            s << v << ",";
        s << " ";
    };
    s << o.width << " " << o.height << " " << o.msaa << " " << int(o.view) << " ";
    list(o.background);
    list(o.ambient);
    s << o.camera.yaw << " " << o.camera.pitch << " " << o.camera.yfov_degrees << " "
      << o.camera.orthographic << " ";
    if (o.camera.position)
        list(*o.camera.position);
    if (o.camera.target)
        list(*o.camera.target);
    list(o.camera.up);
    s << o.asset_camera << " " << (o.view_preset ? int(*o.view_preset) : -1) << " "
      << o.lights.size() << " " << int(o.basis) << " " << o.anisotropic << " " << int(o.animate)
      << " " << o.animation.value_or("-") << " " << o.time.value_or(-1) << " " << o.frames << " "
      << o.columns;
    s << " " << (o.format ? int(*o.format) : -1) << " " << o.quality << " " << o.bit_depth;
    s << " " << int(o.shading) << " " << int(o.environment) << " " << o.environment_intensity << " "
      << o.environment_rotation << " " << (o.tone_mapping ? int(*o.tone_mapping) : -1) << " "
      << o.exposure << " " << o.variant.value_or("-") << " " << o.anisotropy;
    for (dot3::ViewPreset v : o.views) {
        s << " view" << int(v);
    }
    s << " " << o.turntable << " " << int(o.light_follows) << " " << o.gap << " " << o.labels << " "
      << o.animated << " " << o.fps;
    return s.str();
}

TEST(Parameters, RowsAreWellFormed) {
    std::set<std::string_view> names, flags, documents;
    std::vector<std::string_view> sections; // in the order they first appear
    for (const Parameter &p : dot3::parameters()) {
        SCOPED_TRACE(std::string(p.name.empty() ? p.document : p.name));
        EXPECT_FALSE(p.name.empty() && p.document.empty()) << "a row must appear somewhere";
        EXPECT_FALSE(p.help.empty());
        EXPECT_FALSE(p.example.empty());
        if (!p.name.empty()) {
            EXPECT_TRUE(names.insert(p.name).second) << "two rows named alike";
            std::string kebab = "--" + std::string(p.name);
            std::replace(kebab.begin(), kebab.end(), '_', '-');
            EXPECT_EQ(p.flag, kebab) << "a query parameter is the CLI flag of its kebab-case name";
            EXPECT_FALSE(p.metavar.empty());
            EXPECT_EQ(p.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz_"),
                      std::string_view::npos);
        } else {
            EXPECT_TRUE(p.flag.empty()) << "a CLI flag needs a query name";
        }
        if (!p.document.empty()) {
            EXPECT_TRUE(documents.insert(p.document).second);
            const auto section = p.document.substr(0, p.document.find('.'));
            if (p.document.find('.') != std::string_view::npos &&
                (sections.empty() || sections.back() != section)) {
                EXPECT_EQ(std::find(sections.begin(), sections.end(), section), sections.end())
                    << "a document object's keys come together";
                sections.push_back(section);
            }
        }
        if (p.type == ParameterType::choice) {
            EXPECT_FALSE(p.values.empty());
        }
        if (p.type == ParameterType::integer) {
            EXPECT_TRUE(std::isfinite(p.min) && std::isfinite(p.max));
        }
    }
    // The views come from the one list beside the enum.
    const Parameter *view = dot3::find_parameter("view");
    ASSERT_NE(view, nullptr);
    ASSERT_EQ(view->values.size(), std::size(dot3::kViewNames));
    for (std::size_t i = 0; i < view->values.size(); ++i) {
        EXPECT_EQ(view->values[i], dot3::to_string(dot3::View(i)));
    }
}

TEST(Parameters, TheQueryParserAndOverridesTakeExactlyTheTable) {
    for (const Parameter &p : dot3::parameters()) {
        if (p.name.empty()) {
            continue;
        }
        SCOPED_TRACE(std::string(p.name));
        const std::string name(p.name), example(p.example);
        auto q = dot3::server::parse_query(name + "=" + example);
        ASSERT_TRUE(q) << q.error().message;
        EXPECT_EQ(q->at(name), example);
        dot3::RenderOptions o;
        auto s = dot3::apply_overrides(o, *q);
        EXPECT_TRUE(s) << s.error().message;
        for (std::string_view value : p.values) {
            EXPECT_TRUE(dot3::apply_overrides(o, Params{{name, std::string(value)}})) << value;
        }
        // Out of range or of another kind: refused, naming the parameter.
        std::vector<std::string> wrong = {p.type == ParameterType::name ? "" : "nonsense"};
        if (p.type == ParameterType::integer || p.type == ParameterType::number) {
            wrong.push_back(std::to_string(p.max + 1));
            wrong.push_back(std::to_string(p.min - 1));
        }
        for (const std::string &value : wrong) {
            auto refused = dot3::apply_overrides(o, Params{{name, value}});
            ASSERT_FALSE(refused) << value;
            EXPECT_EQ(refused.error().code, dot3::ErrorCode::invalid_argument);
            EXPECT_EQ(refused.error().message.rfind(name + " ", 0), 0u) << refused.error().message;
        }
    }
    for (const std::string &name : not_query_names()) {
        SCOPED_TRACE(name);
        EXPECT_EQ(dot3::find_parameter(name), nullptr);
        auto q = dot3::server::parse_query(name + "=1");
        ASSERT_FALSE(q);
        EXPECT_EQ(q.error().message, "unknown query parameter '" + name + "'");
        dot3::RenderOptions o;
        EXPECT_FALSE(dot3::apply_overrides(o, Params{{name, "1"}}));
    }
}

TEST(Parameters, DocumentKeysAndQueryOverridesSetTheSame) {
    const json mesh = {{"positions", {0, 0, 0, 1, 0, 0, 0, 1, 0}}};
    const auto bare = dot3::parse_scene_document(json{{"mesh", mesh}}.dump());
    ASSERT_TRUE(bare) << bare.error().message;
    for (const Parameter &p : dot3::parameters()) {
        if (p.document.empty() || p.type == ParameterType::colour) {
            continue; // colours are hex in the query, linear numbers in the document
        }
        SCOPED_TRACE(std::string(p.document));
        const std::string example(p.example);
        json value = p.type == ParameterType::numbers ? json::parse("[" + example + "]")
                     : p.type == ParameterType::choice || p.type == ParameterType::name
                         ? json(example)
                     : p.type == ParameterType::choices ? json::array()
                                                        : json::parse(example);
        for (std::size_t at = 0; p.type == ParameterType::choices && at <= example.size();) {
            const std::size_t comma = std::min(example.find(',', at), example.size());
            value.push_back(example.substr(at, comma - at));
            at = comma + 1;
        }
        json doc = {{"mesh", mesh}};
        const auto dot = p.document.find('.');
        json &holder =
            dot == std::string_view::npos ? doc : doc[std::string(p.document.substr(0, dot))];
        holder[std::string(p.document.substr(dot == std::string_view::npos ? 0 : dot + 1))] = value;
        if (!p.needs.empty()) {
            doc[std::string(p.needs.substr(0, p.needs.find('.')))]
               [std::string(p.needs.substr(p.needs.find('.') + 1))] = json{1, 2, 3};
        }
        auto from_document = dot3::parse_scene_document(doc.dump());
        ASSERT_TRUE(from_document) << from_document.error().message;
        EXPECT_NE(dump(from_document->options), dump(bare->options))
            << "the example must change something";
        if (!p.name.empty()) {
            dot3::RenderOptions from_query = bare->options;
            ASSERT_TRUE(dot3::apply_overrides(from_query, Params{{std::string(p.name), example}}));
            EXPECT_EQ(dump(from_query), dump(from_document->options));
        }
        holder[std::string(p.document.substr(dot == std::string_view::npos ? 0 : dot + 1))] =
            json::object();
        auto refused = dot3::parse_scene_document(doc.dump());
        ASSERT_FALSE(refused);
        EXPECT_EQ(refused.error().message.rfind("$." + std::string(p.document) + ": ", 0), 0u)
            << refused.error().message;
    }
}

TEST(Parameters, OpenApiListsEveryQueryParameter) {
    const json doc = json::parse(dot3::server::openapi_json());
    for (const char *route : {"/v1/render", "/v1/jobs"}) {
        SCOPED_TRACE(route);
        std::set<std::string> documented;
        for (const auto &param : doc["paths"][route]["post"]["parameters"]) {
            if (param["in"] == "query") {
                documented.insert(param["name"].get<std::string>());
                EXPECT_TRUE(param.contains("schema")) << param.dump();
                EXPECT_FALSE(param["description"].get<std::string>().empty()) << param.dump();
            }
        }
        std::set<std::string> expected = query_names();
        expected.insert("asset"); // the stored model's id: dot3d's, not a render parameter
        EXPECT_EQ(documented, expected);
    }
    const json &scene = doc["components"]["schemas"]["SceneDocument"]["properties"];
    for (const Parameter &p : dot3::parameters()) {
        if (p.document.empty()) {
            continue;
        }
        const auto dot = p.document.find('.');
        const bool found =
            dot == std::string_view::npos
                ? scene.contains(std::string(p.document))
                : scene[std::string(p.document.substr(0, dot))]["properties"].contains(
                      std::string(p.document.substr(dot + 1)));
        EXPECT_TRUE(found) << p.document;
    }
}

TEST(Parameters, TheCliTakesEveryFlagAndListsItInHelp) {
    const CliRun help = dot3_cli("render --help");
    ASSERT_EQ(help.code, 0) << help.out;
    std::set<std::string> listed; // every "  --flag" that --help lists
    std::istringstream lines(help.out);
    for (std::string line; std::getline(lines, line);) {
        if (line.rfind("  --", 0) == 0) {
            listed.insert(line.substr(2, line.find(' ', 2) - 2));
        }
    }
    std::set<std::string> flags = {"--scene", "--server"}; // the CLI's own
    std::string every_flag;
    for (const Parameter &p : dot3::parameters()) {
        if (!p.flag.empty()) {
            flags.insert(std::string(p.flag));
            every_flag += " " + std::string(p.flag) + " " + std::string(p.example);
            EXPECT_NE(help.out.find("  " + std::string(p.flag) + " " + std::string(p.metavar)),
                      std::string::npos)
                << p.flag;
        }
    }
    EXPECT_EQ(listed, flags);
    // The parser takes them all (--help stops before any input is read)...
    const CliRun all = dot3_cli("render --help" + every_flag);
    EXPECT_EQ(all.code, 0) << all.out;
    // ...and nothing else.
    for (const char *flag :
         {"--zoom", "--ambient", "--projection", "--light_color", "--output-width"}) {
        const CliRun r = dot3_cli(std::string("render --help ") + flag + " 1");
        EXPECT_EQ(r.code, 2) << flag;
        EXPECT_NE(r.out.find(std::string("unknown option '") + flag + "'"), std::string::npos)
            << r.out;
    }
}

TEST(Parameters, EachCliFlagBecomesItsQueryParameter) {
    // A value the parameter refuses: the error names the parameter the flag became.
    const std::string scene = "/tmp/dot3-parameters-test-" + std::to_string(::getpid()) + ".json";
    {
        FILE *f = std::fopen(scene.c_str(), "w");
        ASSERT_NE(f, nullptr);
        std::fputs(
            R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}, "output": {"width": 8, "height": 8}})",
            f);
        std::fclose(f);
    }
    for (const Parameter &p : dot3::parameters()) {
        if (p.flag.empty()) {
            continue;
        }
        const CliRun r = dot3_cli("render " + scene + " -o /dev/null " + std::string(p.flag) + " " +
                                  (p.type == ParameterType::name ? "''" : "nonsense"));
        EXPECT_EQ(r.code, 2) << p.flag << ": " << r.out;
        EXPECT_NE(r.out.find("dot3: " + std::string(p.name) + " "), std::string::npos)
            << p.flag << ": " << r.out;
    }
    std::remove(scene.c_str());
}

} // namespace
