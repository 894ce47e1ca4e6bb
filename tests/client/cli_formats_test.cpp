// `dot3 render --format` and -o's extension, `dot3 batch --format`, and `dot3 diff --metric`
// end to end with the real CLI (and dot3d for byte-identity over HTTP).

#include "http_client.hpp"

#include "dot3/encode.hpp"
#include "dot3/image.hpp"

#include "gltf_builder.hpp"
#include "meshes.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

namespace {

namespace fs = std::filesystem;

struct CliRun {
    int code = -1;
    std::string out; // stdout and stderr together
};

CliRun dot3(const std::string &args) {
    CliRun r;
    const std::string command = std::string(DOT3_BIN) + " " + args + " 2>&1";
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

class CliFormats : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() /
               ("dot3-cli-formats-" + std::to_string(::getpid()) + "-" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_);
        write("a.glb", asset());
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string &name) const { return (dir_ / name).string(); }
    void write(const std::string &name, const std::vector<std::uint8_t> &bytes) {
        std::ofstream(path(name), std::ios::binary)
            .write(reinterpret_cast<const char *>(bytes.data()), std::streamsize(bytes.size()));
    }
    std::vector<std::uint8_t> read(const std::string &name) const {
        std::ifstream in(path(name), std::ios::binary);
        return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    }
    std::optional<dot3::ImageFormat> format_of(const std::string &name) const {
        return dot3::sniff_format(read(name));
    }
    static std::vector<std::uint8_t> asset() {
        auto a = dot3::test::asset_from_mesh(dot3::test::sphere(12, 6));
        const int tex = a.add_texture(dot3::test::solid_png(4, 4, 128, 150, 240));
        a.json["materials"] = {{{"normalTexture", {{"index", tex}}}}};
        a.json["meshes"][0]["primitives"][0]["material"] = 0;
        return a.glb();
    }
    fs::path dir_;
};

TEST_F(CliFormats, RenderTakesTheFormatFromTheExtension) {
    for (const auto &[name, format] : {std::pair{"t.jpg", dot3::ImageFormat::jpeg},
                                       {"t.JPEG", dot3::ImageFormat::jpeg},
                                       {"t.webp", dot3::ImageFormat::webp},
                                       {"t.png", dot3::ImageFormat::png}}) {
        const CliRun r = dot3("render " + path("a.glb") + " --size 32 -o " + path(name));
        ASSERT_EQ(r.code, 0) << name << r.out;
        EXPECT_EQ(format_of(name), format) << name;
    }
    // --format names the files dot3 names itself.
    write("b.glb", asset());
    const CliRun several = dot3("render " + path("a.glb") + " " + path("b.glb") +
                                " --size 32 --format webp -o " + path("dir"));
    ASSERT_EQ(several.code, 0) << several.out;
    EXPECT_EQ(format_of("dir/a.webp"), dot3::ImageFormat::webp);
    EXPECT_EQ(format_of("dir/b.webp"), dot3::ImageFormat::webp);
    ASSERT_EQ(dot3("render " + path("a.glb") + " --size 32 --format jpeg").code, 0);
    EXPECT_EQ(format_of("a.jpg"), dot3::ImageFormat::jpeg);
    // An extension for another format than --format's is a mistake: exit 2, naming both.
    const CliRun clash = dot3("render " + path("a.glb") + " --format jpeg -o " + path("x.png"));
    EXPECT_EQ(clash.code, 2);
    EXPECT_NE(clash.out.find("--format jpeg"), std::string::npos) << clash.out;
    EXPECT_FALSE(fs::exists(path("x.png")));
    EXPECT_EQ(dot3("render " + path("a.glb") + " --format gif -o " + path("x.gif")).code, 2);
    EXPECT_EQ(dot3("render " + path("a.glb") + " --bit-depth 16 -o " + path("x.webp")).code, 2);
}

TEST_F(CliFormats, EveryFormatIsByteIdenticalInProcessAndOverHttp) {
    dot3::test::ServerProcess server;
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const std::string url = "http://127.0.0.1:" + std::to_string(server.port());
    for (const char *ext : {"png", "jpg", "webp"}) {
        const std::string local = std::string("local.") + ext,
                          remote = std::string("remote.") + ext;
        ASSERT_EQ(
            dot3("render " + path("a.glb") + " --size 40 --quality 70 -o " + path(local)).code, 0);
        const CliRun r = dot3("render " + path("a.glb") + " --size 40 --quality 70 -o " +
                              path(remote) + " --server " + url);
        ASSERT_EQ(r.code, 0) << r.out;
        EXPECT_EQ(read(local), read(remote)) << ext;
        EXPECT_FALSE(read(local).empty());
    }
}

// --views, --turntable and --animated: the CLI writes what dot3d answers, byte for byte; a bad
// preset is exit 2 naming it.
TEST_F(CliFormats, SheetsAndAnimationsAreTheSameInProcessAndOverHttp) {
    dot3::test::ServerProcess server;
    ASSERT_TRUE(server.started() && server.wait_ready()) << server.log();
    const std::string url = "http://127.0.0.1:" + std::to_string(server.port());
    for (const std::string &args :
         {std::string("--views front,top,iso --gap 2 -o "), std::string("--turntable 6 -o "),
          std::string("--turntable 4 --animated 1 --fps 5 -o ")}) {
        const std::string name = args.find("animated") != std::string::npos ? "x.webp" : "x.png";
        const CliRun local = dot3("render " + path("a.glb") + " --size 32 " + args + path(name));
        ASSERT_EQ(local.code, 0) << local.out;
        const std::vector<std::uint8_t> bytes = read(name);
        const CliRun remote = dot3("render " + path("a.glb") + " --size 32 " + args + path(name) +
                                   " --server " + url);
        ASSERT_EQ(remote.code, 0) << remote.out;
        EXPECT_EQ(read(name), bytes) << args;
        EXPECT_GT(bytes.size(), 100u) << args;
    }
    const CliRun bad =
        dot3("render " + path("a.glb") + " --views front,upside -o " + path("y.png"));
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.out.find("'upside'"), std::string::npos) << bad.out;
    EXPECT_FALSE(fs::exists(path("y.png")));
}

TEST_F(CliFormats, BatchWritesEachAssetInTheFormat) {
    fs::create_directories(path("in"));
    write("in/one.glb", asset());
    write("in/two.glb", asset());
    const CliRun r =
        dot3("batch " + path("in") + " --out " + path("out") + " --size 24 --format webp");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(format_of("out/one.webp"), dot3::ImageFormat::webp);
    EXPECT_EQ(format_of("out/two.webp"), dot3::ImageFormat::webp);
    EXPECT_FALSE(fs::exists(path("out/one.png")));
}

TEST_F(CliFormats, DiffMetricsAndThresholds) {
    dot3::Image a{32, 32, std::vector<std::uint8_t>(32 * 32 * 4, 255)};
    dot3::Image b = a;
    for (std::size_t p = 0; p < 32 * 32; p += 3) {
        b.rgba[p * 4] = 200; // every third pixel's red
    }
    write("a.png", *dot3::encode_png(a));
    write("b.png", *dot3::encode_png(b));
    CliRun same = dot3("diff " + path("a.png") + " " + path("a.png") + " --metric ssim");
    EXPECT_EQ(same.code, 0) << same.out;
    EXPECT_NE(same.out.find("ssim 1.000000  loss 0.000000"), std::string::npos) << same.out;
    same = dot3("diff " + path("a.png") + " " + path("a.png") + " --metric flip");
    EXPECT_EQ(same.code, 0) << same.out;
    EXPECT_NE(same.out.find("flip mean 0.000000"), std::string::npos) << same.out;
    // Over each threshold: exit 1; generous thresholds: 0.
    EXPECT_EQ(dot3("diff " + path("a.png") + " " + path("b.png") + " --max-ssim-loss 0.001").code,
              1);
    EXPECT_EQ(dot3("diff " + path("a.png") + " " + path("b.png") + " --max-ssim-loss 1").code, 0);
    EXPECT_EQ(dot3("diff " + path("a.png") + " " + path("b.png") + " --max-flip 0.0001").code, 1);
    EXPECT_EQ(dot3("diff " + path("a.png") + " " + path("b.png") + " --max-flip 1").code, 0);
    // Two thresholds: both checked, both reported.
    const CliRun both = dot3("diff " + path("a.png") + " " + path("b.png") +
                             " --max-rmse 100 --max-ssim-loss 0.001");
    EXPECT_EQ(both.code, 1);
    EXPECT_NE(both.out.find("rmse "), std::string::npos) << both.out;
    EXPECT_NE(both.out.find("ssim "), std::string::npos) << both.out;
    // The heat map of the chosen metric, at the images' size.
    ASSERT_EQ(dot3("diff " + path("a.png") + " " + path("b.png") +
                   " --metric flip --max-flip 1 -o " + path("heat.png"))
                  .code,
              0);
    const auto heat = dot3::decode_image(read("heat.png"));
    ASSERT_TRUE(heat);
    EXPECT_EQ(heat->width, 32);
    EXPECT_GT(heat->at(0, 0)[0], 0); // a changed pixel is not black
    EXPECT_EQ(dot3("diff " + path("a.png") + " " + path("b.png") + " --metric psnr").code, 2);
    EXPECT_EQ(dot3("diff " + path("a.png") + " " + path("b.png") + " --max-flip -1").code, 2);
}

} // namespace
