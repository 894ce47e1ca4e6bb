// Tests renderer/src/output/compare.cpp (dot3/compare.hpp) on images with known answers.

#include "dot3/compare.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace {

constexpr double kC1 = (0.01 * 255) * (0.01 * 255), kC2 = (0.03 * 255) * (0.03 * 255);

dot3::Image flat(int w, int h, std::uint8_t grey) {
    dot3::Image image{w, h, std::vector<std::uint8_t>(std::size_t(w) * h * 4, grey)};
    for (std::size_t p = 3; p < image.rgba.size(); p += 4) {
        image.rgba[p] = 255;
    }
    return image;
}

void set_grey(dot3::Image &image, int x, int y, int v) {
    std::uint8_t *t = image.rgba.data() + (std::size_t(y) * image.width + x) * 4;
    t[0] = t[1] = t[2] = std::uint8_t(std::clamp(v, 0, 255));
}

// A 1-pixel checkerboard of 0 and 255, its phase `phase`.
dot3::Image checkerboard(int w, int h, int phase) {
    dot3::Image image = flat(w, h, 0);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            set_grey(image, x, y, (x + y + phase) % 2 * 255);
        }
    }
    return image;
}

TEST(Compare, IdenticalImages) {
    dot3::Image a = checkerboard(40, 30, 0);
    set_grey(a, 10, 10, 77);
    EXPECT_EQ(dot3::compare_rmse(a, a).value, 0);
    EXPECT_NEAR(dot3::compare_ssim(a, a).value, 1, 1e-9);
    EXPECT_EQ(dot3::compare_flip(a, a).value, 0);
}

// Flat images: SSIM is its luminance term alone, (2 mx my + C1) / (mx^2 + my^2 + C1).
TEST(Compare, FlatColourChange) {
    const auto a = flat(24, 24, 100), b = flat(24, 24, 120);
    const double expected = (2 * 100.0 * 120 + kC1) / (100.0 * 100 + 120.0 * 120 + kC1);
    EXPECT_NEAR(dot3::compare_ssim(a, b).value, expected, 1e-4);
    EXPECT_NEAR(dot3::compare_rmse(a, b).value, 20 * std::sqrt(3.0 / 4), 1e-9);
    // FLIP of flat black against flat white: no features; the colour error of L* 0 against
    // 100 (HyAB 100, ^0.7 = 25.12) redistributed against cmax = HyAB(green, blue)^0.7 = 41.2:
    // 0.95 + (25.12 - 0.4 cmax) / (0.6 cmax) * 0.05 = 0.9674 (computed apart from the code).
    const auto flip = dot3::compare_flip(flat(24, 24, 0), flat(24, 24, 255));
    EXPECT_NEAR(flip.value, 0.96738, 2e-3);
    for (float v : flip.map) {
        ASSERT_NEAR(v, 0.96738, 2e-3);
    }
}

// A checkerboard shifted by one pixel is its negative: means equal (127.5), variances 127.5^2,
// covariance -127.5^2, so SSIM = (C2 - 2 s^2) / (C2 + 2 s^2) = -0.9964.
TEST(Compare, OnePixelShiftOfACheckerboard) {
    const double s2 = 127.5 * 127.5, expected = (kC2 - 2 * s2) / (kC2 + 2 * s2);
    EXPECT_NEAR(dot3::compare_ssim(checkerboard(64, 64, 0), checkerboard(64, 64, 1)).value,
                expected, 0.01);
}

// A vertical edge moved by one pixel: the error is at the edge only; pixels farther than the
// filters reach (CSF 10 pixels, features 9 at 67 pixels per degree) compare exactly equal.
TEST(Compare, OnePixelShiftOfAnEdge) {
    dot3::Image a = flat(64, 16, 0), b = flat(64, 16, 0);
    for (int y = 0; y < 16; ++y) {
        for (int x = 0; x < 64; ++x) {
            set_grey(a, x, y, x >= 32 ? 255 : 0);
            set_grey(b, x, y, x >= 33 ? 255 : 0);
        }
    }
    const auto flip = dot3::compare_flip(a, b);
    const auto ssim = dot3::compare_ssim(a, b);
    float peak = 0;
    for (int x = 0; x < 64; ++x) {
        const float f = flip.map[std::size_t(8 * 64 + x)];
        peak = std::max(peak, f);
        if (std::abs(x - 32) > 12) {
            EXPECT_EQ(f, 0) << x;
            EXPECT_NEAR(ssim.map[std::size_t(8 * 64 + x)], 1, 1e-6) << x;
        }
    }
    EXPECT_GT(peak, 0.3f);
    // SSIM falls at the column that changed (and lower still a few pixels into the dark side,
    // where the small means make the luminance term sensitive).
    EXPECT_LT(ssim.map[std::size_t(8 * 64 + 32)], 0.6f);
    EXPECT_GT(flip.value, 0);
    EXPECT_LT(ssim.value, 1);
}

// Gaussian noise of variance v added to flat grey: the windowed variance's expectation is
// v (1 - sum w^2) (the weights w of the 11 x 11 window, sigma 1.5), the covariance and the
// mean difference about 0, so SSIM ~ C2 / (v (1 - sum w^2) + C2). The mean SSIM runs above
// that plug-in value, since C2 / (x + C2) is convex in the local variance x (whose estimate
// spreads over about 1 / sum w^2 = 28 samples): within 0.04 for these v.
TEST(Compare, NoiseOfKnownVariance) {
    double sum_w2 = 0;
    {
        std::vector<double> g;
        double s = 0;
        for (int i = -5; i <= 5; ++i) {
            g.push_back(std::exp(-i * i / (2 * 1.5 * 1.5)));
            s += g.back();
        }
        for (double a : g) {
            for (double b : g) {
                sum_w2 += (a * b / (s * s)) * (a * b / (s * s));
            }
        }
    }
    double previous_flip = 0;
    for (const double sigma : {5.0, 10.0, 20.0}) {
        std::mt19937 rng(7);
        std::normal_distribution<double> noise(0, sigma);
        const auto a = flat(128, 128, 128);
        auto b = a;
        double measured = 0;
        for (int y = 0; y < 128; ++y) {
            for (int x = 0; x < 128; ++x) {
                const int v = int(std::lround(128 + noise(rng)));
                set_grey(b, x, y, v);
                measured += (v - 128.0) * (v - 128.0) / (128.0 * 128);
            }
        }
        const double expected = kC2 / (measured * (1 - sum_w2) + kC2);
        const double ssim = dot3::compare_ssim(a, b).value;
        EXPECT_NEAR(ssim, expected, 0.04) << sigma;
        EXPECT_GE(ssim, expected - 0.005) << sigma; // convexity: never much below
        const double flip = dot3::compare_flip(a, b).value;
        EXPECT_GT(flip, previous_flip) << sigma; // more noise, more error
        previous_flip = flip;
    }
}

TEST(Compare, HeatMapRamp) {
    const auto heat = dot3::heat_map({0.0f, 0.5f, 1.0f, 2.0f}, 4, 1, 1.0f);
    ASSERT_EQ(heat.rgba.size(), 16u);
    EXPECT_EQ(heat.rgba[0], 0);   // black
    EXPECT_EQ(heat.rgba[4], 255); // red
    EXPECT_EQ(heat.rgba[5], 0);
    EXPECT_EQ(heat.rgba[8], 255); // yellow
    EXPECT_EQ(heat.rgba[9], 255);
    EXPECT_EQ(heat.rgba[13], 255); // clamped
}

} // namespace
