// glTF validation in lint (renderer/src/input/gltf_validate.cpp): the exact code, severity and
// JSON pointer of each finding on assimp-testmodels' wrongTypes set and on hand-broken
// variants of a valid file; nothing on valid files.

#include "dot3/lint.hpp"
#include "dot3/scene.hpp"

#include "gltf_builder.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace {

namespace fs = std::filesystem;
using dot3::Severity;
const fs::path kWrongTypes = "/usr/share/assimp/models/glTF2/wrongTypes";

std::vector<std::uint8_t> read(const fs::path &path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The wrongTypes files with the files beside them, as dot3 lint reads a .gltf.
std::vector<dot3::LintIssue> validate_wrong_types(const std::string &name) {
    const fs::path path = kWrongTypes / name;
    if (!fs::exists(path)) {
        ADD_FAILURE() << path << " is missing: scripts/test installs assimp-testmodels";
        return {};
    }
    dot3::FileMap files;
    for (const char *beside : {"BoxTextured0.bin", "CesiumLogoFlat.png"}) {
        files[beside] = read(kWrongTypes / beside);
    }
    return dot3::validate_gltf(read(path), files);
}

std::vector<dot3::LintIssue> validate_json(const nlohmann::json &gltf) {
    const std::string text = gltf.dump();
    return dot3::validate_gltf(std::vector<std::uint8_t>(text.begin(), text.end()));
}

std::vector<std::string> pointers(const std::vector<dot3::LintIssue> &issues) {
    std::vector<std::string> out;
    for (const auto &i : issues) {
        EXPECT_EQ(i.code, "gltf_invalid");
        EXPECT_FALSE(i.message.empty());
        out.push_back(i.pointer);
    }
    std::sort(out.begin(), out.end());
    return out;
}

using Pointers = std::vector<std::string>;

// A valid one-triangle glTF with an embedded buffer: positions (3 x VEC3) then indices.
nlohmann::json triangle() {
    return nlohmann::json::parse(R"({
      "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
      "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
      "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
         "min": [0, 0, 0], "max": [1, 1, 0]},
        {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
      "buffers": [{"byteLength": 42, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIA"}]
    })");
}

TEST(GltfValidate, WrongTypesNormalTextureScaleNotANumber) {
    // scale is a string, and the normalTexture lacks its required index.
    EXPECT_EQ(pointers(validate_wrong_types("badNumber.gltf")),
              (Pointers{"/materials/0/normalTexture", "/materials/0/normalTexture/scale"}));
}

TEST(GltfValidate, WrongTypesPbrMetallicRoughnessAsArray) {
    EXPECT_EQ(pointers(validate_wrong_types("badObject.gltf")),
              (Pointers{"/materials/0/pbrMetallicRoughness"}));
}

TEST(GltfValidate, WrongTypesTextureIndexMinusOne) {
    EXPECT_EQ(pointers(validate_wrong_types("badUint.gltf")),
              (Pointers{"/materials/0/pbrMetallicRoughness/baseColorTexture/index"}));
}

TEST(GltfValidate, WrongTypesSceneNameNumber) {
    EXPECT_EQ(pointers(validate_wrong_types("badString.gltf")), (Pointers{"/scenes/0/name"}));
}

TEST(GltfValidate, WrongTypesPrimitivesNotAnArray) {
    EXPECT_EQ(pointers(validate_wrong_types("badArray.gltf")), (Pointers{"/meshes/0/primitives"}));
}

TEST(GltfValidate, WrongTypesExtensionNotAnObject) {
    EXPECT_EQ(pointers(validate_wrong_types("badExtension.gltf")),
              (Pointers{"/materials/0/pbrMetallicRoughness/baseColorTexture/extensions/"
                        "KHR_texture_transform"}));
}

TEST(GltfValidate, ValidTriangleHasNoFinding) {
    EXPECT_TRUE(validate_json(triangle()).empty());
}

TEST(GltfValidate, ABooleanOfTheWrongTypeIsAFindingNotACrash) {
    // The gltf fuzzer's find: "normalized": 1 threw out of the accessor checks.
    auto gltf = triangle();
    gltf["accessors"][0]["normalized"] = 1;
    EXPECT_EQ(pointers(validate_json(gltf)), (Pointers{"/accessors/0/normalized"}));
    // An EXT_meshopt_compression fallback flag that is not a boolean is no fallback: loading
    // refuses the buffer without a uri instead of throwing.
    gltf = triangle();
    gltf["extensionsUsed"] = {"EXT_meshopt_compression"};
    gltf["buffers"].push_back(
        {{"byteLength", 4}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", 1}}}}}});
    const std::string text = gltf.dump();
    const auto loaded = dot3::load_gltf(std::vector<std::uint8_t>(text.begin(), text.end()));
    ASSERT_FALSE(loaded);
    EXPECT_NE(loaded.error().message.find("buffers[1] has no uri"), std::string::npos)
        << loaded.error().message;
}

TEST(GltfValidate, MinMaxAgainstTheData) {
    auto g = triangle();
    g["accessors"][0]["max"] = {1, 2, 0};
    EXPECT_EQ(pointers(validate_json(g)), (Pointers{"/accessors/0/max/1"}));
}

TEST(GltfValidate, AccessorPastItsBufferView) {
    auto g = triangle();
    g["bufferViews"][0]["byteLength"] = 24;
    g["bufferViews"][1]["byteOffset"] = 24;
    EXPECT_EQ(pointers(validate_json(g)), (Pointers{"/accessors/0/count"}));
}

TEST(GltfValidate, BufferViewPastItsBuffer) {
    auto g = triangle();
    g["bufferViews"][1]["byteLength"] = 60;
    // The index accessor still fits its (now longer) view; the view does not fit the buffer.
    EXPECT_EQ(pointers(validate_json(g)), (Pointers{"/bufferViews/1/byteLength"}));
}

TEST(GltfValidate, IndexAtOrPastTheVertexCount) {
    auto g = triangle();
    g["accessors"][0]["count"] = 2;
    g["accessors"][0]["max"] = {1, 0, 0};
    EXPECT_EQ(pointers(validate_json(g)), (Pointers{"/meshes/0/primitives/0/indices"}));
}

TEST(GltfValidate, UnresolvedAndNegativeReferences) {
    auto g = triangle();
    g["nodes"][0]["mesh"] = 3;
    g["scene"] = -1;
    EXPECT_EQ(pointers(validate_json(g)), (Pointers{"/nodes/0/mesh", "/scene"}));
}

TEST(GltfValidate, RequiredPropertyMissing) {
    auto g = triangle();
    g["asset"].erase("version");
    g["accessors"][1].erase("componentType");
    EXPECT_EQ(pointers(validate_json(g)), (Pointers{"/accessors/1", "/asset"}));
}

TEST(GltfValidate, NodeLoopAndNonRootSceneNode) {
    auto g = triangle();
    g["nodes"] = nlohmann::json::parse(R"([{"mesh": 0, "children": [1]}, {"children": [0]}])");
    EXPECT_EQ(pointers(validate_json(g)), (Pointers{"/nodes/0", "/nodes/1", "/scenes/0/nodes/0"}));
}

TEST(GltfValidate, ALongChainWithALoopAtItsTopIsFoundQuickly) {
    // 200000 nodes, each the parent of the one before, and the top two each other's child: one
    // loop of two under which hangs a deep chain. Linear in the node count, not quadratic.
    auto g = triangle();
    const std::size_t n = 200000;
    g.erase("scene");
    g.erase("scenes");
    g["nodes"] = nlohmann::json::array();
    for (std::size_t i = 0; i < n; ++i) {
        g["nodes"].push_back(i == 0 ? nlohmann::json{{"mesh", 0}}
                                    : nlohmann::json{{"children", {i - 1}}});
    }
    g["nodes"][n - 2]["children"] = {n - 3, n - 1};
    EXPECT_EQ(pointers(validate_json(g)),
              (Pointers{"/nodes/" + std::to_string(n - 2), "/nodes/" + std::to_string(n - 1)}));
}

TEST(GltfValidate, TheReportListsTheFirstThousandFindingsAndCountsTheRest) {
    // 3000 nodes, each naming a mesh that does not exist: 1000 listed, one finding for the rest.
    auto g = triangle();
    g["nodes"] = nlohmann::json::array();
    for (int i = 0; i < 3000; ++i) {
        g["nodes"].push_back({{"mesh", 7}});
    }
    g["scenes"][0]["nodes"] = {0};
    const auto issues = validate_json(g);
    ASSERT_EQ(issues.size(), 1001u);
    EXPECT_EQ(issues[0].pointer, "/nodes/0/mesh");
    EXPECT_EQ(issues.back().pointer, "/");
    EXPECT_EQ(issues.back().severity, Severity::error);
    EXPECT_NE(issues.back().message.find("2000 more findings"), std::string::npos)
        << issues.back().message;
}

TEST(GltfValidate, TextureNeedsItsTexcoordSet) {
    auto g = triangle();
    g["textures"] = nlohmann::json::array({nlohmann::json::object()});
    g["materials"] = nlohmann::json::parse(R"([{"normalTexture": {"index": 0}}])");
    g["meshes"][0]["primitives"][0]["material"] = 0;
    const auto issues = validate_json(g);
    EXPECT_EQ(pointers(issues), (Pointers{"/meshes/0/primitives/0/material"}));
    ASSERT_EQ(issues.size(), 1u);
    EXPECT_NE(issues[0].message.find("TEXCOORD_0"), std::string::npos) << issues[0].message;
}

TEST(GltfValidate, UnknownAlphaModeIsAWarning) {
    auto g = triangle();
    g["materials"] = nlohmann::json::parse(R"([{"alphaMode": "SOMETIMES"}])");
    g["meshes"][0]["primitives"][0]["material"] = 0;
    const auto issues = validate_json(g);
    ASSERT_EQ(pointers(issues), (Pointers{"/materials/0/alphaMode"}));
    EXPECT_EQ(issues[0].severity, dot3::Severity::warning);
}

TEST(GltfValidate, TooDeepJsonIsOneFindingNotACrash) {
    std::string deep = R"({"asset": {"version": "2.0"}, "extras": )";
    deep += std::string(100000, '[') + std::string(100000, ']') + "}";
    const auto issues = dot3::validate_gltf(std::vector<std::uint8_t>(deep.begin(), deep.end()));
    EXPECT_EQ(pointers(issues), (Pointers{"/"}));
}

TEST(GltfValidate, PointerTokensAreEscaped) {
    auto g = triangle();
    g["extensionsUsed"] = {"A/B~C"};
    g["nodes"][0]["extensions"] = {{"A/B~C", 1}};
    EXPECT_EQ(pointers(validate_json(g)), (Pointers{"/nodes/0/extensions/A~1B~0C"}));
}

TEST(GltfValidate, LintJsonCarriesThePointer) {
    dot3::LintReport r;
    auto g = triangle();
    g["scenes"][0]["name"] = 42;
    dot3::add_gltf_validation(r, validate_json(g), false);
    const auto j = nlohmann::json::parse(dot3::lint_json(r));
    EXPECT_EQ(j["summary"]["errors"], 1);
    EXPECT_EQ(j["ok"], false);
    EXPECT_EQ(j["issues"][0]["code"], "gltf_invalid");
    EXPECT_EQ(j["issues"][0]["pointer"], "/scenes/0/name");
}

TEST(GltfValidate, ALoadErrorOnAValidGltfIsUnsupported) {
    dot3::LintReport r =
        dot3::lint_load_error({dot3::ErrorCode::unsupported_format,
                               "extensionsRequired names 'X', which dot3 cannot honour"});
    dot3::add_gltf_validation(r, validate_json(triangle()), true);
    ASSERT_EQ(r.issues.size(), 1u);
    EXPECT_EQ(r.issues[0].code, "unsupported");
    EXPECT_EQ(r.issues[0].severity, Severity::warning);
    EXPECT_TRUE(r.ok());
    EXPECT_EQ(r.warnings, 1u);
}

TEST(GltfValidate, ALoadErrorOnAnInvalidGltfStaysAnError) {
    auto g = triangle();
    g["nodes"][0]["mesh"] = 7;
    dot3::LintReport r = dot3::lint_load_error({dot3::ErrorCode::malformed, "the glTF is invalid"});
    dot3::add_gltf_validation(r, validate_json(g), true);
    ASSERT_EQ(r.issues.size(), 2u);
    EXPECT_EQ(r.issues[0].code, "invalid");
    EXPECT_EQ(r.issues[0].severity, Severity::error);
    EXPECT_EQ(r.errors, 2u);
}

// Render is lenient where viewers are: a file the validator faults still loads, and its notes
// name each finding by pointer (the answer's X-Dot3-Notes); a valid file gets none.
TEST(GltfValidate, LoadingReadsWrongTypesLenientlyAndNotesEachFinding) {
    const fs::path path = kWrongTypes / "badNumber.gltf";
    ASSERT_TRUE(fs::exists(path)) << path << " is missing: scripts/test installs assimp-testmodels";
    dot3::FileMap files;
    for (const char *beside : {"BoxTextured0.bin", "CesiumLogoFlat.png"}) {
        files[beside] = read(kWrongTypes / beside);
    }
    auto scene = dot3::load_gltf(read(path), files);
    ASSERT_TRUE(scene) << scene.error().message;
    const std::vector<std::string> expected = {
        "the file is not valid glTF 2.0 (2 errors, 0 warnings): rendered leniently, as viewers "
        "do, ignoring what the findings below name; dot3 lint reports them",
        "error /materials/0/normalTexture: the required property 'index' is missing",
        "error /materials/0/normalTexture/scale: scale must be a number, not string"};
    EXPECT_EQ(scene->notes, expected);
    const std::string valid = triangle().dump();
    auto clean = dot3::load_gltf(std::vector<std::uint8_t>(valid.begin(), valid.end()));
    ASSERT_TRUE(clean) << clean.error().message;
    EXPECT_TRUE(clean->notes.empty()) << clean->notes.front();
}

// A file breaking a rule on many elements: the first 8 findings, then one note counting the rest.
TEST(GltfValidate, LoadingNotesAtMostEightFindingsAndCountsTheRest) {
    auto g = triangle();
    g["scenes"][0]["nodes"] = {0};
    for (int i = 0; i < 20; ++i) {
        g["materials"].push_back({{"name", i}});
    }
    const std::string text = g.dump();
    auto scene = dot3::load_gltf(std::vector<std::uint8_t>(text.begin(), text.end()));
    ASSERT_TRUE(scene) << scene.error().message;
    ASSERT_EQ(scene->notes.size(), 10u);
    EXPECT_NE(scene->notes[0].find("(20 errors, 0 warnings)"), std::string::npos)
        << scene->notes[0];
    EXPECT_EQ(scene->notes[1], "error /materials/0/name: name must be a string, not 0");
    EXPECT_EQ(scene->notes[9], "... and 12 more findings");
}

// A scene document's glTF is validated too: inline (pointers from /gltf) or as a data: URI.
TEST(GltfValidate, ASceneDocumentsGltfIsValidatedInlineOrAsADataUri) {
    auto g = triangle();
    g["scenes"][0]["name"] = 42;
    dot3::JobInput job;
    job.kind = dot3::JobInput::Kind::scene_document;
    const auto set_body = [&](const nlohmann::json &doc) {
        const std::string text = doc.dump();
        job.body.assign(text.begin(), text.end());
    };
    set_body({{"gltf", g}});
    auto inline_issues = dot3::validate_job_gltf(job);
    EXPECT_EQ(pointers(inline_issues), (Pointers{"/gltf/scenes/0/name"}));
    const std::string text = g.dump();
    set_body({{"gltf",
               "data:model/gltf+json;base64," + dot3::test::base64({text.begin(), text.end()})}});
    auto uri_issues = dot3::validate_job_gltf(job);
    ASSERT_EQ(pointers(uri_issues), (Pointers{"/scenes/0/name"}));
    EXPECT_EQ(uri_issues[0].message.rfind("in the glTF of $.gltf's data: URI: ", 0), 0u)
        << uri_issues[0].message;
    // A document with its own mesh has no glTF to validate; neither has one that is not JSON.
    set_body({{"mesh", {{"positions", {0, 0, 0}}}}});
    EXPECT_TRUE(dot3::validate_job_gltf(job).empty());
    job.body = {'{', '['};
    EXPECT_TRUE(dot3::validate_job_gltf(job).empty());
}

} // namespace
