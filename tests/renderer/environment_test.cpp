// Image-based lighting's CPU half (renderer/src/prepare/environment.cpp): the prefiltered chain,
// the spherical-harmonic irradiance and the DFG table, against analytic values.

#include "prepare/environment.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

namespace {

using dot3::EnvironmentImage;
using dot3::Vec3f;

constexpr float kPi = 3.14159265358979f;

EnvironmentImage uniform(float radiance, int width = 64) {
    EnvironmentImage e;
    e.width = width;
    e.height = width / 2;
    e.rgb.assign(std::size_t(e.width * e.height * 3), radiance);
    return e;
}

float irradiance(const dot3::detail::PrefilteredEnvironment &env, const Vec3f &n) {
    const auto y = dot3::detail::sh_basis(n);
    float e = 0;
    for (std::size_t i = 0; i < 9; ++i) {
        e += env.sh[i][0] * y[i];
    }
    return e;
}

TEST(Environment, UniformRadianceStaysUniformAtEveryRoughness) {
    // Prefiltering a constant is the constant (within 0.1%), and its irradiance over pi is it
    // too, facing any way.
    const auto env = dot3::detail::prefilter_environment(uniform(2));
    ASSERT_EQ(env.specular.size(), std::size_t(dot3::detail::kSpecularLevels));
    for (const auto &level : env.specular) {
        for (float v : level.rgb) {
            ASSERT_NEAR(v, 2, 2e-3);
        }
    }
    for (const Vec3f &n :
         {Vec3f{0, 1, 0}, Vec3f{1, 0, 0}, Vec3f{0, 0, -1}, Vec3f{0.6f, -0.8f, 0}}) {
        EXPECT_NEAR(irradiance(env, n), 2, 2e-3);
    }
}

TEST(Environment, SkyAboveGivesCosineWeightedIrradiance) {
    // Radiance 1 over the upper hemisphere only: a surface facing up receives E = pi (E / pi =
    // 1), facing sideways pi / 2, facing down 0. Order-2 harmonics approximate the clamped
    // cosine to within ~0.06 here (Ramamoorthi & Hanrahan's bound for this step is about 9%).
    EnvironmentImage e = uniform(0, 256);
    for (int y = 0; y < e.height / 2; ++y) {
        for (int x = 0; x < e.width * 3; ++x) {
            e.rgb[std::size_t(y * e.width * 3 + x)] = 1;
        }
    }
    const auto env = dot3::detail::prefilter_environment(e);
    EXPECT_NEAR(irradiance(env, {0, 1, 0}), 1, 0.07);
    EXPECT_NEAR(irradiance(env, {1, 0, 0}), 0.5, 0.02);
    EXPECT_NEAR(irradiance(env, {0, -1, 0}), 0, 0.07);
}

TEST(Environment, DfgTableConservesEnergyWhereItShould) {
    // A smooth surface seen head-on reflects all of a white F0 = 1 (A + B = 1 within 2%), and
    // F0 = 0 reflects only B, near zero there; A + B never exceeds 1 (Smith's masking only
    // loses energy) and falls with roughness at grazing.
    const auto &t = dot3::detail::dfg_table();
    const int n = dot3::detail::kDfgSize;
    const auto at = [&](int x, int y) {
        return std::pair{t[std::size_t((y * n + x) * 2)], t[std::size_t((y * n + x) * 2 + 1)]};
    };
    const auto [a, b] = at(n - 1, 0);
    EXPECT_NEAR(a + b, 1, 0.02);
    EXPECT_LT(b, 0.01);
    for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
            const auto [ay, by] = at(x, y);
            EXPECT_LE(ay + by, 1.01f);
            EXPECT_GE(by, 0);
        }
    }
    EXPECT_GT(at(2, 4).first + at(2, 4).second, at(2, n - 1).first + at(2, n - 1).second);
}

TEST(Environment, NeutralStudioIsGreyAndLitFromAbove) {
    // The built-in studio: every texel grey (R = G = B), finite and non-negative; more light
    // from above than from below; a white matte surface facing the camera receives E / pi
    // between 0.5 and 2 (what makes a default render neither dark nor blown out).
    const EnvironmentImage e = dot3::detail::neutral_environment(256);
    ASSERT_EQ(e.height, 128);
    for (std::size_t i = 0; i < e.rgb.size(); i += 3) {
        ASSERT_TRUE(std::isfinite(e.rgb[i]) && e.rgb[i] >= 0);
        ASSERT_EQ(e.rgb[i], e.rgb[i + 1]);
        ASSERT_EQ(e.rgb[i], e.rgb[i + 2]);
    }
    const auto env = dot3::detail::prefilter_environment(e);
    EXPECT_GT(irradiance(env, {0, 1, 0}), irradiance(env, {0, -1, 0}));
    const float front = irradiance(env, {0, 0, 1});
    EXPECT_GT(front, 0.5f);
    EXPECT_LT(front, 2.0f);
    (void)kPi;
}

TEST(Environment, CacheGivesTheSameResultOnce) {
    // Two asks for the neutral studio, or for equal user images, share one prefiltered result.
    const auto a = dot3::detail::cached_environment(nullptr);
    const auto b = dot3::detail::cached_environment(nullptr);
    EXPECT_EQ(a.get(), b.get());
    const auto u1 = std::make_shared<const EnvironmentImage>(uniform(1, 32));
    const auto u2 = std::make_shared<const EnvironmentImage>(uniform(1, 32));
    EXPECT_EQ(dot3::detail::cached_environment(u1).get(),
              dot3::detail::cached_environment(u2).get());
    EXPECT_NE(dot3::detail::environment_key(u1.get()), dot3::detail::environment_key(nullptr));
}

TEST(Environment, ConcurrentAsksShareOneComputationAndADeadlineStopsOnlyTheWaiting) {
    // A 1k user image not cached yet: an ask whose deadline has passed gets nothing and leaves
    // the computation running; eight threads asking meanwhile all get that one result, the
    // same object, equal to a prefilter made directly.
    dot3::EnvironmentImage image = uniform(0.5f, 1024);
    image.rgb[3 * 700] = 50; // one bright texel, so the image is unlike the other tests'
    const auto shared = std::make_shared<const EnvironmentImage>(image);
    EXPECT_EQ(dot3::detail::cached_environment(shared, std::chrono::steady_clock::now()), nullptr);
    std::vector<std::shared_ptr<const dot3::detail::PrefilteredEnvironment>> got(8);
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < got.size(); ++i) {
        threads.emplace_back([&, i] { got[i] = dot3::detail::cached_environment(shared); });
    }
    for (auto &t : threads) {
        t.join();
    }
    ASSERT_NE(got[0], nullptr);
    for (const auto &g : got) {
        EXPECT_EQ(g.get(), got[0].get());
    }
    const auto direct = dot3::detail::prefilter_environment(image);
    ASSERT_EQ(direct.specular.size(), got[0]->specular.size());
    for (std::size_t l = 0; l < direct.specular.size(); ++l) {
        EXPECT_EQ(direct.specular[l].rgb, got[0]->specular[l].rgb) << "level " << l;
    }
}

} // namespace
