// The dot3 CLI end to end: every command and exit code, in-process and through dot3d.

#include "http_client.hpp"

#include "dot3/image.hpp"
#include "dot3/tangents.hpp"

#include "gltf_builder.hpp"
#include "hdr_writer.hpp"
#include "meshes.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <thread>
#include <utility>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct CliRun {
    int code = -1;
    std::string out; // stdout and stderr together
};

// dot3 with `args`, its environment this one's plus `env` (NAME=VALUE ..., through env(1)).
CliRun dot3(const std::string &args, const std::string &env = "") {
    CliRun r;
    const std::string command =
        (env.empty() ? "" : "env " + env + " ") + std::string(DOT3_BIN) + " " + args + " 2>&1";
    if (FILE *p = popen(command.c_str(), "r")) {
        char buf[4096];
        while (std::size_t n = fread(buf, 1, sizeof buf, p)) {
            r.out.append(buf, n);
        }
        const int status = pclose(p);
        r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    return r;
}

class Cli : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() /
               ("dot3-cli-" + std::to_string(::getpid()) + "-" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string &name) const { return (dir_ / name).string(); }
    void write(const std::string &name, const std::vector<std::uint8_t> &bytes) {
        std::ofstream(path(name), std::ios::binary)
            .write(reinterpret_cast<const char *>(bytes.data()), std::streamsize(bytes.size()));
    }
    void write(const std::string &name, const std::string &text) {
        std::ofstream(path(name)) << text;
    }
    std::vector<std::uint8_t> read(const std::string &name) {
        std::ifstream in(path(name), std::ios::binary);
        return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    }
    fs::path dir_;
};

dot3::test::GltfAsset clean_asset() {
    auto a = dot3::test::asset_from_mesh(dot3::test::plane(3));
    const int tex = a.add_texture(dot3::test::solid_png(4, 4, 128, 128, 255));
    a.json["materials"] = {{{"normalTexture", {{"index", tex}}}}};
    a.json["meshes"][0]["primitives"][0]["material"] = 0;
    return a;
}

dot3::test::GltfAsset mirrored_asset() {
    auto a =
        dot3::test::asset_from_mesh(dot3::test::plane(2, [](float x, float y, float &u, float &v) {
            u = std::fabs(x);
            v = (1 - y) / 2;
        }));
    return a;
}

TEST_F(Cli, HelpAndUnknownCommands) {
    EXPECT_EQ(dot3("--help").code, 0);
    EXPECT_EQ(dot3("").code, 2);
    EXPECT_EQ(dot3("frobnicate").code, 2);
    for (const char *c : {"render", "tangents", "lint", "diff", "batch", "info"}) {
        const CliRun r = dot3(std::string(c) + " --help");
        EXPECT_EQ(r.code, 0) << c;
        EXPECT_NE(r.out.find("Example"), std::string::npos) << c;
        // --help prints help and does nothing else: info opens no context for it.
        EXPECT_EQ(r.out.find("self-test:"), std::string::npos) << c;
    }
    const CliRun bogus = dot3("info --bogus");
    EXPECT_EQ(bogus.code, 2);
    EXPECT_NE(bogus.out.find("unknown option '--bogus'"), std::string::npos) << bogus.out;
    EXPECT_EQ(dot3("info extra").code, 2);
}

TEST_F(Cli, RenderGlbGltfAndSceneDocument) {
    write("a.glb", clean_asset().glb());
    CliRun r = dot3("render " + path("a.glb") + " -o " + path("a.png") +
                    " --size 48 --yaw 20 --view normal");
    ASSERT_EQ(r.code, 0) << r.out;
    auto image = dot3::decode_image(read("a.png"));
    ASSERT_TRUE(image);
    EXPECT_EQ(image->width, 48);
    // A .gltf with its buffer beside it; default output name.
    auto g = clean_asset();
    g.finish();
    json j = g.json;
    j["buffers"][0]["uri"] = "my%20buffer.bin";
    write("b.gltf", j.dump());
    write("my buffer.bin", g.bin);
    r = dot3("render " + path("b.gltf") + " --width 30 --height 20");
    ASSERT_EQ(r.code, 0) << r.out;
    image = dot3::decode_image(read("b.png"));
    ASSERT_TRUE(image);
    EXPECT_EQ(image->height, 20);
    // A scene document, and --scene with a model.
    write(
        "s.json",
        R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0], "uvs": [0,1, 1,1, 0,0]}, "output": {"width": 16, "height": 16}})");
    EXPECT_EQ(dot3("render " + path("s.json")).code, 0);
    write("opts.json",
          R"({"output": {"width": 24, "height": 24}, "lights": [{"direction": [0, 0, -1]}]})");
    ASSERT_EQ(
        dot3("render " + path("a.glb") + " --scene " + path("opts.json") + " -o " + path("c.png"))
            .code,
        0);
    EXPECT_EQ(dot3::decode_image(read("c.png"))->width, 24);
}

TEST_F(Cli, AssetCameraOnlyWhenAskedAndPastItsCamerasIsExit2) {
    // A quad with one camera node, 3 units in front of it and 1 to its right.
    auto a = clean_asset();
    a.json["cameras"] = {
        {{"type", "perspective"}, {"perspective", {{"yfov", 0.6}, {"znear", 0.1}}}}};
    a.json["nodes"].push_back({{"camera", 0}, {"translation", {1, 0, 3}}});
    a.json["scenes"][0]["nodes"].push_back(a.json["nodes"].size() - 1);
    write("cam.glb", a.glb());
    const std::string render = "render " + path("cam.glb") + " --size 32 -o ";
    ASSERT_EQ(dot3(render + path("framed.png")).code, 0);
    CliRun asked = dot3(render + path("asset.png") + " --camera asset");
    ASSERT_EQ(asked.code, 0) << asked.out;
    ASSERT_EQ(dot3(render + path("asset0.png") + " --camera asset:0").code, 0);
    EXPECT_EQ(read("asset.png"), read("asset0.png"));
    EXPECT_NE(read("asset.png"), read("framed.png"));
    CliRun past = dot3(render + path("x.png") + " --camera asset:1");
    EXPECT_EQ(past.code, 2);
    EXPECT_NE(past.out.find("camera=asset:1: the asset has 1 camera"), std::string::npos)
        << past.out;
    EXPECT_EQ(dot3(render + path("x.png") + " --camera assets").code, 2);
    EXPECT_EQ(dot3(render + path("x.png") + " --camera asset:-1").code, 2);
}

TEST_F(Cli, BadInputIsExit2WithOneLine) {
    write("bad.json", R"({"mesh": {"positions": [0,0,0]}, "nope": 1})");
    CliRun r = dot3("render " + path("bad.json"));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.out.find("$.nope"), std::string::npos) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    EXPECT_EQ(dot3("render " + path("missing.glb")).code, 2);
    EXPECT_EQ(dot3("render " + path("bad.json") + " --msaa 3").code, 2);
    EXPECT_EQ(dot3("render " + path("bad.json") + " --frames 4").code, 2);
    EXPECT_EQ(dot3("render").code, 2);
}

TEST_F(Cli, BadPercentEscapeInAUriIsExit2NotAnAbort) {
    // One checked percent-decoder: "a%zz.bin" is named as malformed (before: an uncaught
    // std::stoi aborted with exit 134).
    const json gltf = {{"asset", {{"version", "2.0"}}},
                       {"buffers", {{{"byteLength", 4}, {"uri", "a%zz.bin"}}}}};
    write("broken.gltf", gltf.dump());
    write("a%zz.bin", std::string(4, '\0'));
    for (const char *command : {"lint ", "render ", "tangents -o /dev/null "}) {
        CliRun r = dot3(command + path("broken.gltf"));
        EXPECT_EQ(r.code, command == std::string("lint ") ? 1 : 2) << command << r.out;
        EXPECT_NE(r.out.find("'%zz' at byte 1 is not a percent-escape"), std::string::npos)
            << command << r.out;
    }
}

TEST_F(Cli, TangentsWritesAGlb) {
    write("m.glb", mirrored_asset().glb());
    ASSERT_EQ(dot3("tangents " + path("m.glb") + " -o " + path("t.glb")).code, 0);
    auto bytes = read("t.glb");
    ASSERT_GT(bytes.size(), 12u);
    EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 4), "glTF");
    // The mapped, one-pass write is the library's GLB.
    auto library = dot3::add_tangents(mirrored_asset().glb());
    ASSERT_TRUE(library);
    EXPECT_TRUE(bytes == *library);
    // Written over its own input (read whole first, never mapped while truncated): the same.
    write("same.glb", mirrored_asset().glb());
    ASSERT_EQ(dot3("tangents " + path("same.glb") + " -o " + path("same.glb")).code, 0);
    EXPECT_TRUE(read("same.glb") == bytes);
    const CliRun missing = dot3("tangents " + path("missing.glb") + " -o " + path("t3.glb"));
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.out.find("cannot read"), std::string::npos) << missing.out;
    EXPECT_EQ(dot3("tangents " + path("m.glb") + " -o " + path("t2.glb") + " --basis seed").code,
              0);
    EXPECT_EQ(dot3("tangents " + path("m.glb")).code, 2);
    EXPECT_EQ(dot3("tangents " + path("m.glb") + " -o x.glb --basis magic").code, 2);
}

TEST_F(Cli, LintCleanMirroredAndBroken) {
    write("clean.glb", clean_asset().glb());
    write("mirrored.glb", mirrored_asset().glb());
    dot3::test::TestMesh m = dot3::test::plane(1);
    m.indices[0] = 50;
    write("broken.glb", dot3::test::asset_from_mesh(m).glb());
    CliRun clean = dot3("lint " + path("clean.glb") + " --format json --fail-on warning");
    ASSERT_EQ(clean.code, 0) << clean.out;
    auto j = json::parse(clean.out);
    EXPECT_EQ(j["summary"]["warnings"], 0);
    EXPECT_EQ(j["summary"]["errors"], 0);
    // Mirrored: a warning; fails only with --fail-on warning.
    EXPECT_EQ(dot3("lint " + path("mirrored.glb")).code, 0);
    CliRun mirrored = dot3("lint " + path("mirrored.glb") + " --fail-on warning");
    EXPECT_EQ(mirrored.code, 1);
    EXPECT_NE(mirrored.out.find("uv_mirrored"), std::string::npos) << mirrored.out;
    EXPECT_EQ(dot3("lint " + path("mirrored.glb") + " --fail-on never").code, 0);
    // Broken: an error.
    CliRun broken = dot3("lint " + path("broken.glb"));
    EXPECT_EQ(broken.code, 1);
    EXPECT_NE(broken.out.find("index_out_of_range"), std::string::npos) << broken.out;
    EXPECT_EQ(dot3("lint " + path("clean.glb") + " --format yaml").code, 2);
    EXPECT_EQ(dot3("lint " + path("clean.glb") + " --max-stretch 0.5").code, 2);
    EXPECT_EQ(
        dot3("lint " + path("clean.glb") + " --max-stretch 3 --max-skew 10 --fail-on warning").code,
        0);
}

TEST_F(Cli, LintJunitStructure) {
    write("clean.glb", clean_asset().glb());
    write("mirrored.glb", mirrored_asset().glb());
    ASSERT_EQ(dot3("lint " + path("clean.glb") + " " + path("mirrored.glb") +
                   " --format junit --fail-on warning -o " + path("lint.xml"))
                  .code,
              1);
    const auto xml = read("lint.xml");
    const std::string text(xml.begin(), xml.end());
    EXPECT_EQ(text.rfind("<?xml", 0), 0u);
    EXPECT_NE(text.find("<testsuites name=\"dot3 lint\" tests=\"32\" failures=\"1\">"),
              std::string::npos)
        << text;
    const auto count = [&](const std::string &s) {
        std::size_t n = 0;
        for (std::size_t at = 0; (at = text.find(s, at)) != std::string::npos; at += s.size())
            ++n;
        return n;
    };
    EXPECT_EQ(count("<testsuite "), 2u);
    EXPECT_EQ(count("<testcase "), 32u); // 16 checks for each asset
    EXPECT_EQ(count("<failure "), 1u);
    EXPECT_NE(text.find("<failure type=\"uv_mirrored\" message=\"warning: the texture is mirrored"),
              std::string::npos);
}

dot3::Image gradient(int shift) {
    dot3::Image i;
    i.width = i.height = 16;
    for (int y = 0; y < 16; ++y) {
        for (int x = 0; x < 16; ++x) {
            i.rgba.insert(i.rgba.end(), {std::uint8_t(std::clamp(x * 16 + shift, 0, 255)),
                                         std::uint8_t(y * 16), 100, 255});
        }
    }
    return i;
}

TEST_F(Cli, DiffEqualSlightlyAndVeryDifferent) {
    write("a.png", *dot3::encode_png(gradient(0)));
    write("b.png", *dot3::encode_png(gradient(1)));
    write("c.png", *dot3::encode_png(gradient(90)));
    CliRun same = dot3("diff " + path("a.png") + " " + path("a.png"));
    EXPECT_EQ(same.code, 0);
    EXPECT_NE(same.out.find("rmse 0.0000"), std::string::npos) << same.out;
    EXPECT_EQ(dot3("diff " + path("a.png") + " " + path("b.png")).code, 0);
    CliRun far = dot3("diff " + path("a.png") + " " + path("c.png") + " -o " + path("heat.png"));
    EXPECT_EQ(far.code, 1) << far.out;
    auto heat = dot3::decode_image(read("heat.png"));
    ASSERT_TRUE(heat);
    EXPECT_GT(heat->at(0, 0)[0], 200); // the largest difference is on the left
    EXPECT_EQ(dot3("diff " + path("a.png") + " " + path("c.png") + " --max-rmse 100").code, 0);
    dot3::Image small = gradient(0);
    small.width = 8;
    small.rgba.resize(8 * 16 * 4);
    write("small.png", *dot3::encode_png(small));
    EXPECT_EQ(dot3("diff " + path("a.png") + " " + path("small.png")).code, 1);
    EXPECT_EQ(dot3("diff " + path("a.png")).code, 2);
}

TEST_F(Cli, BatchManifestAndLintJsonCarryANonUtf8NameAsReplacementCharacters) {
    // "%FF.bin" decodes to a byte that is not UTF-8; the load error quoting it reached the
    // manifest, whose strict dump threw after every render had run, and no manifest was written.
    fs::create_directories(dir_ / "in");
    write("in/one.glb", clean_asset().glb());
    const json gltf = {{"asset", {{"version", "2.0"}}},
                       {"buffers", {{{"byteLength", 4}, {"uri", "%FF.bin"}}}}};
    write("in/latin1.gltf", gltf.dump());
    CliRun r = dot3("batch " + path("in") + " --out " + path("out") + " --size 32");
    EXPECT_EQ(r.code, 1) << r.out;
    const auto bytes = read("out/manifest.json");
    const json m = json::parse(std::string(bytes.begin(), bytes.end()));
    ASSERT_EQ(m["inputs"].size(), 2u);
    // U+FFFD, written as UTF-8 or escaped.
    const auto replaced = [](const std::string &text) {
        return text.find("\xEF\xBF\xBD.bin") != std::string::npos ||
               text.find("\\ufffd.bin") != std::string::npos;
    };
    const std::string error = m["inputs"][0].dump();
    EXPECT_TRUE(replaced(error)) << error;
    r = dot3("lint --format json " + path("in/latin1.gltf"));
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_TRUE(replaced(r.out)) << r.out;
}

TEST_F(Cli, BatchWithOneBrokenAsset) {
    fs::create_directories(dir_ / "in");
    write("in/one.glb", clean_asset().glb());
    write("in/two.glb", mirrored_asset().glb());
    write("in/broken.json", "{not json");
    CliRun r = dot3("batch " + path("in") + " --out " + path("out") + " -j 2 --size 32");
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find("rendered 2, failed 1"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(dir_ / "out" / "one.png"));
    EXPECT_TRUE(fs::exists(dir_ / "out" / "two.png"));
    EXPECT_FALSE(fs::exists(dir_ / "out" / "broken.png"));
}

// `sha256sum FILE`'s digest, to check the manifest against a tool that is not dot3's.
std::string sha256sum(const fs::path &file) {
    std::string out;
    if (FILE *p = popen(("sha256sum '" + file.string() + "'").c_str(), "r")) {
        char buf[256];
        while (std::size_t n = fread(buf, 1, sizeof buf, p)) {
            out.append(buf, n);
        }
        pclose(p);
    }
    return out.substr(0, out.find(' '));
}

TEST_F(Cli, BatchViewsFormatsNameTemplateAndManifest) {
    fs::create_directories(dir_ / "in");
    write("in/one.glb", clean_asset().glb());
    write("in/two.glb", mirrored_asset().glb());
    write("in/broken.json", "{not json");
    CliRun r = dot3("batch " + path("in") + " --out " + path("out") +
                    " -j 2 --size 32 --view-presets front,iso --formats png,webp"
                    " --name '{view}/{name}-{size}.{ext}'");
    EXPECT_EQ(r.code, 1) << r.out; // a failed asset: 1, the others still written
    EXPECT_NE(r.out.find("rendered 2, failed 1, 8 files"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("dot3: broken.json (front, png): invalid JSON"), std::string::npos)
        << r.out;
    for (const char *view : {"front", "iso"}) {
        for (const char *name : {"one", "two"}) {
            const std::string stem = std::string(view) + "/" + name + "-32x32";
            auto png = dot3::decode_image(read("out/" + stem + ".png"));
            auto webp = dot3::decode_image(read("out/" + stem + ".webp"));
            ASSERT_TRUE(png) << stem;
            ASSERT_TRUE(webp) << stem;
            EXPECT_EQ(png->width, 32);
            EXPECT_EQ(webp->height, 32);
        }
    }
    // Each file is the render `dot3 render` gives for its view and format alone.
    ASSERT_EQ(dot3("render " + path("in/two.glb") +
                   " --size 32 --view-preset iso --format webp -o " + path("iso.webp"))
                  .code,
              0);
    EXPECT_EQ(read("out/iso/two-32x32.webp"), read("iso.webp"));
    EXPECT_NE(read("out/iso/two-32x32.png"), read("out/front/two-32x32.png"));
    // Nothing else in OUT: no hidden partial files, nothing for the broken asset.
    std::size_t files = 0;
    for (const auto &entry : fs::recursive_directory_iterator(dir_ / "out")) {
        files += entry.is_regular_file() ? 1 : 0;
    }
    EXPECT_EQ(files, 9u); // 8 images and the manifest

    const json m =
        json::parse(std::string(reinterpret_cast<const char *>(read("out/manifest.json").data()),
                                read("out/manifest.json").size()));
    EXPECT_EQ(m["name"], "{view}/{name}-{size}.{ext}");
    EXPECT_EQ(m["views"], json({"front", "iso"}));
    EXPECT_EQ(m["formats"], json({"png", "webp"}));
    EXPECT_EQ(m["inputs_total"], 3);
    EXPECT_EQ(m["inputs_failed"], 1);
    EXPECT_EQ(m["files_written"], 8);
    ASSERT_EQ(m["inputs"].size(), 3u); // DIR's order, whatever the workers' order
    const json &broken = m["inputs"][0];
    EXPECT_EQ(broken["input"], path("in/broken.json"));
    EXPECT_EQ(broken["ok"], false);
    EXPECT_TRUE(broken["outputs"].empty());
    ASSERT_EQ(broken["failures"].size(), 1u); // its first failure ends it
    EXPECT_EQ(broken["failures"][0]["code"], "malformed");
    EXPECT_EQ(broken["failures"][0]["exit_code"], 2);
    EXPECT_NE(broken["failures"][0]["message"].get<std::string>().find("invalid JSON"),
              std::string::npos);
    EXPECT_EQ(broken["skipped"], 3);
    const json &two = m["inputs"][2];
    EXPECT_EQ(two["name"], "two");
    EXPECT_EQ(two["index"], 3);
    EXPECT_EQ(two["ok"], true);
    ASSERT_EQ(two["outputs"].size(), 4u);
    const char *paths[] = {"front/two-32x32.png", "front/two-32x32.webp", "iso/two-32x32.png",
                           "iso/two-32x32.webp"};
    for (std::size_t k = 0; k < 4; ++k) {
        const json &o = two["outputs"][k];
        EXPECT_EQ(o["path"], paths[k]);
        EXPECT_EQ(o["view"], k < 2 ? "front" : "iso");
        EXPECT_EQ(o["format"], k % 2 == 0 ? "png" : "webp");
        EXPECT_EQ(o["width"], 32);
        EXPECT_EQ(o["height"], 32);
        EXPECT_EQ(o["bytes"], fs::file_size(dir_ / "out" / paths[k]));
        EXPECT_EQ(o["sha256"], sha256sum(dir_ / "out" / paths[k]));
    }
}

TEST_F(Cli, BatchWithoutFailuresExitsZeroAndWritesTheManifestWhereAsked) {
    fs::create_directories(dir_ / "in");
    write("in/one.glb", clean_asset().glb());
    CliRun r = dot3("batch " + path("in") + " --out " + path("out") + " --size 16 --yaw 30" +
                    " --name '{index}_{name}_{view}.{format}.{ext}' --manifest " + path("m.json"));
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::exists(dir_ / "out" / "1_one_yaw30_pitch15.png.png"));
    EXPECT_FALSE(fs::exists(dir_ / "out" / "manifest.json"));
    const auto bytes = read("m.json");
    const json m = json::parse(std::string(bytes.begin(), bytes.end()));
    EXPECT_EQ(m["inputs"][0]["outputs"][0]["path"], "1_one_yaw30_pitch15.png.png");
    EXPECT_EQ(m["inputs_failed"], 0);
}

TEST_F(Cli, BatchRefusesBadNamesListsAndFlagsBeforeRendering) {
    fs::create_directories(dir_ / "in");
    write("in/one.glb", clean_asset().glb());
    write("in/two.glb", clean_asset().glb());
    const std::pair<std::string, std::string> refused[] = {
        {"--name '{name}_{colour}.{ext}'", "unknown placeholder '{colour}'"},
        {"--name '{name'", "no closing brace"},
        {"--name '../{name}.{ext}'", "escapes --out"},
        {"--name '/tmp/{name}.{ext}'", "not a relative path inside --out"},
        {"--name 'thumb.{ext}'", "would both write 'thumb.png'"},
        {"--view-presets front,iso --name '{name}.{ext}'", "would both write 'one.png'"},
        {"--formats png,webp --name '{name}.png'", "end it with .webp"},
        {"--view-presets front,sideways", "'sideways' is not one of front, back"},
        {"--view-presets front,front", "'front' is given twice"},
        {"--formats png --format webp", "cannot both be given"},
        {"--formats png,webp --bit-depth 16", "bit_depth 16 needs format png"},
        {"--size 0", "size"},
    };
    for (const auto &[args, message] : refused) {
        const CliRun r = dot3("batch " + path("in") + " --out " + path("out") + " " + args);
        EXPECT_EQ(r.code, 2) << args << ": " << r.out;
        EXPECT_NE(r.out.find(message), std::string::npos) << args << ": " << r.out;
        EXPECT_FALSE(fs::exists(dir_ / "out")) << args; // nothing rendered, nothing made
    }
}

TEST_F(Cli, RenderSeveralInputsToADirectoryIsByteIdenticalToSingleRenders) {
    write("a.glb", clean_asset().glb());
    auto g = clean_asset();
    g.finish();
    json j = g.json;
    j["buffers"][0]["uri"] = "b.bin";
    write("b.gltf", j.dump());
    write("b.bin", g.bin);
    write("s.json", R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0], "uvs": [0,1, 1,1, 0,0]}})");
    const std::string options = " --size 40 --yaw 25";
    // The directory does not exist yet: it is made.
    CliRun many = dot3("render " + path("a.glb") + " " + path("b.gltf") + " " + path("s.json") +
                       " -o " + path("out/thumbs") + options);
    ASSERT_EQ(many.code, 0) << many.out;
    const std::pair<std::string, std::string> inputs_and_stems[] = {
        {"a.glb", "a"}, {"b.gltf", "b"}, {"s.json", "s"}};
    for (const auto &[input, stem] : inputs_and_stems) {
        CliRun one = dot3("render " + path(input) + " -o " + path(stem + "-one.png") + options);
        ASSERT_EQ(one.code, 0) << one.out;
        const auto bytes = read("out/thumbs/" + stem + ".png");
        EXPECT_FALSE(bytes.empty()) << stem;
        EXPECT_EQ(bytes, read(stem + "-one.png")) << stem;
    }
    // Without -o each PNG goes beside its INPUT, as one INPUT's does.
    fs::remove(dir_ / "a.png");
    ASSERT_EQ(dot3("render " + path("a.glb") + " " + path("s.json") + options).code, 0);
    EXPECT_EQ(read("a.png"), read("a-one.png"));
    EXPECT_EQ(read("s.png"), read("s-one.png"));
    // One INPUT and -o naming an existing directory: DIR/<stem>.png; otherwise -o is the file.
    fs::create_directories(dir_ / "existing");
    ASSERT_EQ(dot3("render " + path("a.glb") + " -o " + path("existing") + options).code, 0);
    EXPECT_EQ(read("existing/a.png"), read("a-one.png"));
}

TEST_F(Cli, RenderSeveralInputsWithOneStemIsRefusedUpFront) {
    fs::create_directories(dir_ / "x");
    fs::create_directories(dir_ / "y");
    write("x/a.glb", clean_asset().glb());
    write("y/a.glb", clean_asset().glb());
    write("c.glb", clean_asset().glb());
    CliRun r = dot3("render " + path("c.glb") + " " + path("x/a.glb") + " " + path("y/a.glb") +
                    " -o " + path("out") + " --size 16");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(path("x/a.glb")), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(path("y/a.glb")), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir_ / "out")); // nothing rendered, nothing made
    // Beside their INPUTs, c.glb and c.json would both write c.png.
    write("c.json", R"({"mesh": {"positions": [0,0,0, 1,0,0, 0,1,0]}})");
    r = dot3("render " + path("c.glb") + " " + path("c.json") + " --size 16");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_FALSE(fs::exists(dir_ / "c.png"));
}

TEST_F(Cli, RenderSeveralInputsWithOneBadRendersTheOthers) {
    write("a.glb", clean_asset().glb());
    write("bad.json", R"({"mesh": {"positions": [0,0,0]}, "nope": 1})");
    write("c.glb", mirrored_asset().glb());
    CliRun r = dot3("render " + path("a.glb") + " " + path("bad.json") + " " + path("missing.glb") +
                    " " + path("c.glb") + " -o " + path("out") + " --size 24");
    EXPECT_EQ(r.code, 2) << r.out; // the bad inputs' code, not batch's 1
    EXPECT_TRUE(fs::exists(dir_ / "out" / "a.png"));
    EXPECT_TRUE(fs::exists(dir_ / "out" / "c.png"));
    EXPECT_FALSE(fs::exists(dir_ / "out" / "bad.png"));
    // Each failure on its own line, naming its INPUT.
    EXPECT_NE(r.out.find("dot3: " + path("bad.json") + ": "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("$.nope"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("dot3: " + path("missing.glb") + ": "), std::string::npos) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 2) << r.out;
    // A server that cannot be reached is worse (3) than a bad input (2).
    const unsigned short port = dot3::test::free_port();
    r = dot3("render " + path("missing.glb") + " " + path("a.glb") + " -o " + path("far") +
             " --server http://127.0.0.1:" + std::to_string(port));
    EXPECT_EQ(r.code, 3) << r.out;
}

TEST_F(Cli, BatchThroughDot3dWritesTheSameFilesAndManifestAsInProcess) {
    dot3::test::ServerProcess server;
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    fs::create_directories(dir_ / "in");
    write("in/one.glb", clean_asset().glb());
    write("in/bad.json", R"({"mesh": {"positions": [0,0,0]}, "nope": 1})");
    const std::string options =
        " --size 24 --view-presets left,top --formats jpeg,png --name '{name}.{view}.{ext}'";
    const CliRun local = dot3("batch " + path("in") + " --out " + path("local") + options);
    const CliRun remote =
        dot3("batch " + path("in") + " --out " + path("remote") + options + " -j 2 --server " +
             "http://127.0.0.1:" + std::to_string(server.port()));
    EXPECT_EQ(local.code, 1) << local.out;
    EXPECT_EQ(remote.code, 1) << remote.out;
    for (const char *name : {"one.left.jpg", "one.left.png", "one.top.jpg", "one.top.png"}) {
        EXPECT_FALSE(read(std::string("local/") + name).empty()) << name;
        EXPECT_EQ(read(std::string("local/") + name), read(std::string("remote/") + name)) << name;
    }
    const auto manifest = [&](const std::string &dir) {
        const auto bytes = read(dir + "/manifest.json");
        return json::parse(std::string(bytes.begin(), bytes.end()));
    };
    const json l = manifest("local"), r = manifest("remote");
    EXPECT_EQ(l["inputs"][1]["outputs"], r["inputs"][1]["outputs"]); // sizes, bytes and digests
    EXPECT_EQ(l["inputs"][1]["outputs"][0]["format"], "jpeg");
    // The bad document fails either way: invalid_scene in-process, dot3d's 400 through it.
    EXPECT_EQ(l["inputs"][0]["failures"][0]["code"], "invalid_scene");
    EXPECT_EQ(r["inputs"][0]["failures"][0]["code"], "invalid_argument");
    EXPECT_NE(r["inputs"][0]["failures"][0]["message"].get<std::string>().find("invalid_scene"),
              std::string::npos);
}

TEST_F(Cli, ServerAndInProcessAreByteIdentical) {
    dot3::test::ServerProcess server;
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    write("a.glb", clean_asset().glb());
    const std::string url = "http://127.0.0.1:" + std::to_string(server.port());
    ASSERT_EQ(
        dot3("render " + path("a.glb") + " -o " + path("local.png") + " --size 64 --yaw 15").code,
        0);
    CliRun remote = dot3("render " + path("a.glb") + " -o " + path("remote.png") +
                         " --size 64 --yaw 15 --server " + url);
    ASSERT_EQ(remote.code, 0) << remote.out;
    EXPECT_EQ(read("local.png"), read("remote.png"));
    // A glTF with its files goes as multipart.
    auto g = clean_asset();
    g.finish();
    json j = g.json;
    j["buffers"][0]["uri"] = "b.bin";
    write("g.gltf", j.dump());
    write("b.bin", g.bin);
    ASSERT_EQ(dot3("render " + path("g.gltf") + " -o " + path("g1.png") + " --size 40").code, 0);
    ASSERT_EQ(
        dot3("render " + path("g.gltf") + " -o " + path("g2.png") + " --size 40 --server " + url)
            .code,
        0);
    EXPECT_EQ(read("g1.png"), read("g2.png"));
    // Several INPUTs through dot3d, each sent in turn: the same bytes as in-process.
    ASSERT_EQ(dot3("render " + path("a.glb") + " " + path("g.gltf") + " -o " + path("many") +
                   " --size 40 --server " + url)
                  .code,
              0);
    EXPECT_EQ(read("many/g.png"), read("g1.png"));
    ASSERT_EQ(dot3("render " + path("a.glb") + " -o " + path("a40.png") + " --size 40").code, 0);
    EXPECT_EQ(read("many/a.png"), read("a40.png"));
    ASSERT_EQ(dot3("tangents " + path("a.glb") + " -o " + path("t1.glb")).code, 0);
    ASSERT_EQ(dot3("tangents " + path("a.glb") + " -o " + path("t2.glb") + " --server " + url).code,
              0);
    EXPECT_EQ(read("t1.glb"), read("t2.glb"));
    // A scene document's mesh: the same GLB in-process and through dot3d, and stderr says what
    // the GLB leaves out.
    const json quad = {{"mesh",
                        {{"positions", {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}},
                         {"uvs", {0, 1, 1, 1, 1, 0, 0, 0}},
                         {"indices", {0, 1, 2, 0, 2, 3}}}},
                       {"camera", {{"yaw", 10}}}};
    write("quad.json", quad.dump());
    const CliRun quad_local = dot3("tangents " + path("quad.json") + " -o " + path("q1.glb"));
    ASSERT_EQ(quad_local.code, 0) << quad_local.out;
    EXPECT_NE(quad_local.out.find("$.camera: how to render, not part of the asset; not written"),
              std::string::npos)
        << quad_local.out;
    const CliRun quad_remote =
        dot3("tangents " + path("quad.json") + " -o " + path("q2.glb") + " --server " + url);
    ASSERT_EQ(quad_remote.code, 0) << quad_remote.out;
    EXPECT_NE(quad_remote.out.find("$.camera: how to render"), std::string::npos)
        << quad_remote.out;
    EXPECT_EQ(read("q1.glb"), read("q2.glb"));
    auto library = dot3::add_tangents_to_document(quad.dump());
    ASSERT_TRUE(library);
    EXPECT_TRUE(read("q1.glb") == *library);
}

TEST_F(Cli, EnvironmentFileInProcessAndThroughTheServer) {
    // A mirror sphere lit only by an .hdr that is red above and blue below: in-process and
    // through dot3d (the file sent as the multipart part environment) the same bytes, red on top.
    const auto m = dot3::test::sphere(48, 24);
    json doc = {
        {"mesh", {{"positions", m.positions}, {"normals", m.normals}, {"indices", m.indices}}},
        {"material", {{"base_color", {1, 1, 1}}, {"metallic", 1}, {"roughness", 0}}},
        {"lights", json::array()}};
    write("sphere.json", doc.dump());
    const float red[3] = {0.8f, 0, 0}, blue[3] = {0, 0, 0.8f};
    write("sky.hdr", dot3::test::two_tone_hdr(128, red, blue));
    const std::string flags =
        " --size 64 --pitch 0 --shading pbr --tone-mapping none --environment " + path("sky.hdr");
    CliRun local = dot3("render " + path("sphere.json") + " -o " + path("local.png") + flags);
    ASSERT_EQ(local.code, 0) << local.out;
    auto image = dot3::decode_image(read("local.png"));
    ASSERT_TRUE(image);
    EXPECT_NEAR(image->at(32, 18)[0], 231, 30);
    EXPECT_LT(image->at(32, 18)[2], 30);
    EXPECT_NEAR(image->at(32, 46)[2], 231, 30);
    dot3::test::ServerProcess server;
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    CliRun remote = dot3("render " + path("sphere.json") + " -o " + path("remote.png") + flags +
                         " --server http://127.0.0.1:" + std::to_string(server.port()));
    ASSERT_EQ(remote.code, 0) << remote.out;
    EXPECT_EQ(read("local.png"), read("remote.png"));
    // The environment is stored with the model: a second render uploads nothing.
    CliRun again = dot3("render " + path("sphere.json") + " -o " + path("again.png") + flags +
                        " --server http://127.0.0.1:" + std::to_string(server.port()));
    ASSERT_EQ(again.code, 0) << again.out;
    EXPECT_EQ(read("local.png"), read("again.png"));
    const std::string log = server.log();
    std::size_t puts = 0;
    for (std::size_t at = log.find("\"method\":\"PUT\""); at != std::string::npos;
         at = log.find("\"method\":\"PUT\"", at + 1)) {
        ++puts;
    }
    EXPECT_EQ(puts, 1u) << "the model and its environment went up once:\n" << log;
    // A file that is not an .hdr: exit 2, one line naming it.
    write("not.hdr", std::string("P6 1 1 255\n"));
    CliRun bad = dot3("render " + path("sphere.json") + " -o " + path("bad.png") +
                      " --shading pbr --environment " + path("not.hdr"));
    EXPECT_EQ(bad.code, 2) << bad.out;
    EXPECT_NE(bad.out.find("neither a Radiance .hdr"), std::string::npos) << bad.out;
}

TEST_F(Cli, EnvironmentCacheColdWarmCorruptAndDisabledRenderTheSameBytes) {
    // A glTF renders under pbr with the built-in studio, prefiltered once and kept in
    // DOT3_CACHE_DIR: with the cache empty (which fills it), full, holding a damaged file (which
    // is ignored and rewritten) and disabled, the image is the same bytes.
    write("a.glb", clean_asset().glb());
    const std::string cache = path("cache");
    const std::string flags = " --size 64 --shading pbr --environment neutral";
    const auto render = [&](const std::string &env, const std::string &out) {
        CliRun r = dot3("render " + path("a.glb") + " -o " + path(out) + flags, env);
        EXPECT_EQ(r.code, 0) << r.out;
        return read(out);
    };
    const auto cold = render("DOT3_CACHE_DIR=" + cache, "cold.png");
    ASSERT_FALSE(cold.empty());
    fs::path file;
    for (const auto &entry : fs::directory_iterator(cache)) {
        if (entry.path().filename().string().rfind("environment-", 0) == 0) {
            file = entry.path();
        }
    }
    ASSERT_FALSE(file.empty()) << "no environment file in " << cache;
    const auto size = fs::file_size(file);
    EXPECT_EQ(render("DOT3_CACHE_DIR=" + cache, "warm.png"), cold);
    std::ofstream(file, std::ios::binary | std::ios::trunc) << std::string(size / 2, 'x');
    EXPECT_EQ(render("DOT3_CACHE_DIR=" + cache, "corrupt.png"), cold);
    EXPECT_EQ(fs::file_size(file), size) << "the damaged file is written again";
    EXPECT_EQ(render("DOT3_CACHE_DIR=" + path("unused") + " DOT3_CACHE_DISABLE=1", "off.png"),
              cold);
    EXPECT_FALSE(fs::exists(path("unused")));
}

TEST_F(Cli, NetworkFailureIsExit3) {
    write("a.glb", clean_asset().glb());
    const unsigned short port = dot3::test::free_port(); // nothing listens there
    CliRun r =
        dot3("render " + path("a.glb") + " --server http://127.0.0.1:" + std::to_string(port));
    EXPECT_EQ(r.code, 3) << r.out;
    EXPECT_NE(r.out.find("cannot reach dot3d"), std::string::npos) << r.out;
}

TEST_F(Cli, RetriesWhenTheServerAnswers429First) {
    // A loopback server that answers the render 429 (Retry-After: 0) twice, then a PNG. The
    // asset store's steps before it (HEAD: not stored, PUT: stored) are answered as dot3d would.
    namespace asio = boost::asio;
    namespace http = boost::beast::http;
    asio::io_context ioc;
    asio::ip::tcp::acceptor acceptor(ioc, {asio::ip::make_address("127.0.0.1"), 0});
    const unsigned short port = acceptor.local_endpoint().port();
    const auto png = *dot3::encode_png(gradient(5));
    int requests = 0;
    std::thread fake([&] {
        for (int i = 0; i < 3;) {
            asio::ip::tcp::socket s(ioc);
            acceptor.accept(s);
            boost::beast::flat_buffer buffer;
            http::request<http::string_body> req;
            http::read(s, buffer, req);
            if (req.method() != http::verb::post) {
                const bool head = req.method() == http::verb::head;
                http::response<http::string_body> res{
                    head ? http::status::not_found : http::status::created, 11};
                res.set(http::field::content_type, "application/json");
                res.body() =
                    head ? R"({"error":{"code":"asset_unknown","message":"no"}})" : R"({"id":"x"})";
                res.prepare_payload();
                http::write(s, res);
                continue;
            }
            ++requests;
            http::response<http::string_body> res{
                i < 2 ? http::status::too_many_requests : http::status::ok, 11};
            if (i < 2) {
                res.set(http::field::retry_after, "0");
                res.set(http::field::content_type, "application/json");
                res.body() = R"({"error":{"code":"queue_full","message":"busy"}})";
            } else {
                res.set(http::field::content_type, "image/png");
                res.body() = std::string(png.begin(), png.end());
            }
            res.prepare_payload();
            http::write(s, res);
            ++i;
        }
    });
    write("a.glb", clean_asset().glb());
    CliRun r = dot3("render " + path("a.glb") + " -o " + path("r.png") +
                    " --server http://127.0.0.1:" + std::to_string(port));
    fake.join();
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(requests, 3);
    EXPECT_EQ(read("r.png"), png);
}

} // namespace

namespace {

TEST_F(Cli, AnimatedFrameSheetAndTimeInProcessAndOverHttpAreByteIdentical) {
    dot3::test::ServerProcess server;
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const std::string url = "http://127.0.0.1:" + std::to_string(server.port());
    auto a = dot3::test::bending_cylinder(16, 8, 90);
    a.finish();
    write("bend.glb", a.glb());
    const std::string sheet = " --frames 6 --columns 3 --size 40 --animation bend";
    CliRun local = dot3("render " + path("bend.glb") + " -o " + path("sheet1.png") + sheet);
    ASSERT_EQ(local.code, 0) << local.out;
    CliRun remote = dot3("render " + path("bend.glb") + " -o " + path("sheet2.png") + sheet +
                         " --server " + url);
    ASSERT_EQ(remote.code, 0) << remote.out;
    EXPECT_EQ(read("sheet1.png"), read("sheet2.png"));
    auto image = dot3::decode_image(read("sheet1.png"));
    ASSERT_TRUE(image);
    EXPECT_EQ(image->width, 120);
    EXPECT_EQ(image->height, 80);
    // --time and --animate: a later time differs from the start; recompute renders too.
    ASSERT_EQ(
        dot3("render " + path("bend.glb") + " -o " + path("t0.png") + " --size 40 --time 0").code,
        0);
    ASSERT_EQ(
        dot3("render " + path("bend.glb") + " -o " + path("t1.png") + " --size 40 --time 0.8").code,
        0);
    EXPECT_NE(read("t0.png"), read("t1.png"));
    ASSERT_EQ(dot3("render " + path("bend.glb") + " -o " + path("r.png") +
                   " --size 40 --time 0.8 --animate recompute")
                  .code,
              0);
    // Bad values are usage errors, exit 2, naming the flag.
    CliRun bad = dot3("render " + path("bend.glb") + " -o " + path("x.png") + " --animation walk");
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.out.find("walk"), std::string::npos) << bad.out;
    EXPECT_EQ(dot3("render " + path("bend.glb") + " -o " + path("x.png") + " --frames 0").code, 2);
    EXPECT_EQ(dot3("render " + path("bend.glb") + " -o " + path("x.png") + " --time soon").code, 2);
    EXPECT_EQ(dot3("render " + path("bend.glb") + " -o " + path("x.png") + " --animate bones").code,
              2);
}

// What a run reads leniently or decodes is said on stderr, one "dot3: note:" line each, the same
// in-process and through dot3d (its X-Dot3-Notes header).
TEST_F(Cli, NotesSayWhatWasIgnoredOrDecoded) {
    dot3::test::ServerProcess server;
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const std::string url = "http://127.0.0.1:" + std::to_string(server.port());
    auto g = clean_asset();
    json j = json::parse(g.gltf_with_data_uri());
    j["scenes"] = {{{"nodes", {0}}, {"name", 42}}};
    j["scene"] = 0;
    write("bad.gltf", j.dump());
    const std::string note =
        "dot3: note: " + path("bad.gltf") + ": error /scenes/0/name: name must be a string, not 42";
    for (const std::string &server_flag : std::vector<std::string>{"", " --server " + url}) {
        CliRun r = dot3("render " + path("bad.gltf") + " -o " + path("bad.png") + " --size 32" +
                        server_flag);
        EXPECT_EQ(r.code, 0) << r.out;
        EXPECT_NE(r.out.find(note), std::string::npos) << server_flag << "\n" << r.out;
    }
    write("a.glb", clean_asset().glb());
    CliRun quiet = dot3("render " + path("a.glb") + " -o " + path("a.png") + " --size 32");
    EXPECT_EQ(quiet.code, 0);
    EXPECT_EQ(quiet.out.find("note:"), std::string::npos) << quiet.out;
    // Tangents on Draco input: written uncompressed, and said so.
    const fs::path draco = "/usr/share/assimp/models/glTF2/draco";
    ASSERT_TRUE(fs::exists(draco / "2CylinderEngine.gltf"))
        << "scripts/test installs assimp-testmodels";
    fs::copy_file(draco / "2CylinderEngine.gltf", path("engine.gltf"));
    fs::copy_file(draco / "2CylinderEngine.bin", path("2CylinderEngine.bin"));
    for (const std::string &server_flag : std::vector<std::string>{"", " --server " + url}) {
        CliRun r =
            dot3("tangents " + path("engine.gltf") + " -o " + path("engine.glb") + server_flag);
        EXPECT_EQ(r.code, 0) << r.out;
        EXPECT_NE(
            r.out.find("dot3: note: " + path("engine.gltf") +
                       ": KHR_draco_mesh_compression decoded: the GLB is written uncompressed"),
            std::string::npos)
            << server_flag << "\n"
            << r.out;
    }
}

} // namespace
