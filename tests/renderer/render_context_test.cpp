// The EGL headless context on the real driver (Mesa llvmpipe on CI).

#include "dot3/render_context.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <thread>

namespace {

using dot3::Image;

bool near(const std::uint8_t *p, const std::uint8_t *want, int tolerance = 1) {
    for (int i = 0; i < 4; ++i) {
        if (std::abs(int(p[i]) - int(want[i])) > tolerance) {
            return false;
        }
    }
    return true;
}

// Checks pixels well inside and well outside the test triangle, whose corners in NDC are
// (-0.5,-0.5), (0.5,-0.5), (0,0.5): image rows run top to bottom, so NDC y = 0.5 is row h/4.
void expect_pattern(const Image &image) {
    const int w = image.width, h = image.height;
    ASSERT_EQ(image.rgba.size(), std::size_t(w) * h * 4);
    // Inside: the centroid (0, -1/6) and points near each corner, moved inwards.
    EXPECT_TRUE(near(image.at(w / 2, int(h * (0.5 + 1.0 / 12))), dot3::kTestPatternColor));
    EXPECT_TRUE(near(image.at(int(w * 0.30), int(h * 0.72)), dot3::kTestPatternColor));
    EXPECT_TRUE(near(image.at(int(w * 0.70), int(h * 0.72)), dot3::kTestPatternColor));
    EXPECT_TRUE(near(image.at(w / 2, int(h * 0.30)), dot3::kTestPatternColor));
    // Outside: the corners, and beside the apex.
    EXPECT_TRUE(near(image.at(0, 0), dot3::kTestPatternBackground));
    EXPECT_TRUE(near(image.at(w - 1, h - 1), dot3::kTestPatternBackground));
    EXPECT_TRUE(near(image.at(int(w * 0.30), int(h * 0.30)), dot3::kTestPatternBackground));
    EXPECT_TRUE(near(image.at(int(w * 0.70), int(h * 0.30)), dot3::kTestPatternBackground));
    // Below the triangle's base (NDC y < -0.5 is rows past 3h/4).
    EXPECT_TRUE(near(image.at(w / 2, int(h * 0.80)), dot3::kTestPatternBackground));
}

TEST(RenderContext, CreatesCoreContextAndReportsIt) {
    auto context = dot3::RenderContext::create(dot3::ContextOptions::from_environment());
    ASSERT_TRUE(context) << context.error().message;
    const auto &info = context.value()->info();
    EXPECT_FALSE(info.vendor.empty());
    EXPECT_FALSE(info.renderer.empty());
    EXPECT_FALSE(info.version.empty());
    EXPECT_TRUE(info.platform == "device" || info.platform == "surfaceless") << info.platform;
    EXPECT_GE(info.gl_major * 10 + info.gl_minor, 33);
    EXPECT_GE(info.max_samples, 4);
    EXPECT_GE(info.max_texture_size, 4096);
}

TEST(RenderContext, DrawsTriangleIntoFramebufferAndReadsItBack) {
    auto context = dot3::RenderContext::create();
    ASSERT_TRUE(context) << context.error().message;
    auto image = context.value()->render_test_pattern(64, 48);
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_EQ(image->width, 64);
    EXPECT_EQ(image->height, 48);
    expect_pattern(*image);
    EXPECT_TRUE(context.value()->self_test());
}

TEST(RenderContext, SurfacelessPlatformWorksOnMesa) {
    dot3::ContextOptions options;
    options.platform = dot3::EglPlatform::surfaceless;
    auto context = dot3::RenderContext::create(options);
    ASSERT_TRUE(context) << context.error().message;
    EXPECT_EQ(context.value()->info().platform, "surfaceless");
    auto image = context.value()->render_test_pattern(32, 32);
    ASSERT_TRUE(image) << image.error().message;
    expect_pattern(*image);
}

TEST(RenderContext, TwoContextsOnTwoThreadsEachRenderCorrectly) {
    constexpr int kRounds = 10;
    auto work = [](int size, int *good) {
        auto context = dot3::RenderContext::create();
        if (!context) {
            return;
        }
        for (int i = 0; i < kRounds; ++i) {
            auto image = context.value()->render_test_pattern(size, size);
            if (image && image->width == size &&
                near(image->at(size / 2, size / 2 + size / 12), dot3::kTestPatternColor) &&
                near(image->at(0, 0), dot3::kTestPatternBackground)) {
                ++*good;
            }
        }
    };
    int good_a = 0, good_b = 0;
    std::thread a(work, 40, &good_a);
    std::thread b(work, 72, &good_b);
    a.join();
    b.join();
    EXPECT_EQ(good_a, kRounds);
    EXPECT_EQ(good_b, kRounds);
}

TEST(RenderContext, RejectsBadSizesWithTypedError) {
    auto context = dot3::RenderContext::create();
    ASSERT_TRUE(context) << context.error().message;
    auto image = context.value()->render_test_pattern(0, 10);
    ASSERT_FALSE(image);
    EXPECT_EQ(image.error().code, dot3::ErrorCode::invalid_argument);
}

TEST(RenderContext, MissingDeviceIndexIsTypedError) {
    dot3::ContextOptions options;
    options.platform = dot3::EglPlatform::device;
    options.device_index = 999;
    auto context = dot3::RenderContext::create(options);
    ASSERT_FALSE(context);
    EXPECT_EQ(context.error().code, dot3::ErrorCode::egl_unavailable);
    EXPECT_NE(context.error().message.find("999"), std::string::npos) << context.error().message;
}

} // namespace
