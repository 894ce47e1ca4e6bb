// Image-based lighting's CPU half (renderer/src/prepare/environment.cpp): the prefiltered chain,
// the spherical-harmonic irradiance and the DFG table, against analytic values; and their disk
// cache (renderer/src/prepare/environment_cache.cpp).

#include "prepare/environment.hpp"
#include "prepare/environment_cache.hpp"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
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

namespace fs = std::filesystem;

// Sets (or with nullptr unsets) an environment variable for a scope, restoring it after.
class ScopedEnv {
  public:
    ScopedEnv(const char *name, const char *value) : name_(name) {
        if (const char *old = std::getenv(name)) {
            old_ = old;
        }
        value ? ::setenv(name, value, 1) : ::unsetenv(name);
    }
    ~ScopedEnv() { old_ ? ::setenv(name_, old_->c_str(), 1) : ::unsetenv(name_); }
    ScopedEnv(const ScopedEnv &) = delete;
    ScopedEnv &operator=(const ScopedEnv &) = delete;

  private:
    const char *name_;
    std::optional<std::string> old_;
};

// A fresh directory under the system's temporary one, removed at the end of the scope.
struct ScratchDir {
    fs::path path;
    explicit ScratchDir(const std::string &name)
        : path(fs::temp_directory_path() /
               ("dot3-envcache-" + std::to_string(::getpid()) + "-" + name)) {
        fs::remove_all(path);
        fs::create_directories(path);
        fs::permissions(path, fs::perms::owner_all, fs::perm_options::replace);
    }
    ~ScratchDir() { fs::remove_all(path); }
};

void expect_same(const dot3::detail::PrefilteredEnvironment &a,
                 const dot3::detail::PrefilteredEnvironment &b) {
    ASSERT_EQ(a.specular.size(), b.specular.size());
    for (std::size_t l = 0; l < a.specular.size(); ++l) {
        EXPECT_EQ(a.specular[l].width, b.specular[l].width);
        EXPECT_EQ(a.specular[l].height, b.specular[l].height);
        EXPECT_EQ(a.specular[l].rgb, b.specular[l].rgb) << "level " << l;
    }
    EXPECT_EQ(a.sh, b.sh);
}

// A small user image unlike the other tests' (one bright texel).
EnvironmentImage small_user_image() {
    EnvironmentImage e = uniform(0.25f, 64);
    e.rgb[3 * 100 + 1] = 40;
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
    // same object, equal to a prefilter made directly. (No disk cache: a file left by an
    // earlier run could finish the computation before the deadline is looked at.)
    const ScopedEnv disable("DOT3_CACHE_DISABLE", "1");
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

TEST(EnvironmentCache, ColdAndWarmCacheGiveTheSameBitsAsNoCache) {
    // The built-in studio and a user image, each prefiltered with the cache empty (which writes
    // it), again with it full (which reads it) and without a cache: identical floats.
    const ScratchDir dir("coldwarm");
    const EnvironmentImage user = small_user_image();
    for (const EnvironmentImage *image : {static_cast<const EnvironmentImage *>(nullptr), &user}) {
        const auto key = dot3::detail::environment_key(image);
        const fs::path file = dot3::detail::cached_file(dir.path, "environment", key);
        EXPECT_FALSE(fs::exists(file));
        const auto cold = dot3::detail::prefilter_through_cache(image, dir.path);
        ASSERT_TRUE(fs::exists(file));
        const auto warm = dot3::detail::prefilter_through_cache(image, dir.path);
        const auto none = dot3::detail::prefilter_through_cache(image, std::nullopt);
        expect_same(cold, none);
        expect_same(warm, none);
    }
    // Only the cache's own files are left: no temporary files, nothing readable by others.
    for (const auto &entry : fs::directory_iterator(dir.path)) {
        EXPECT_EQ(entry.path().extension(), ".bin") << entry.path();
        EXPECT_EQ(entry.status().permissions() & (fs::perms::group_all | fs::perms::others_all),
                  fs::perms::none)
            << entry.path();
    }
    EXPECT_NE(dot3::detail::build_identity(), 0u) << "no build id: the cache is never used";
}

TEST(EnvironmentCache, CorruptTruncatedOrPlantedFilesAreIgnoredAndReplaced) {
    const ScratchDir dir("corrupt");
    const EnvironmentImage user = small_user_image();
    const auto key = dot3::detail::environment_key(&user);
    const fs::path file = dot3::detail::cached_file(dir.path, "environment", key);
    const auto reference = dot3::detail::prefilter_through_cache(&user, std::nullopt);
    const auto count = [&] {
        std::size_t n = 27;
        for (const auto &l : reference.specular) {
            n += l.rgb.size();
        }
        return n;
    }();
    (void)dot3::detail::prefilter_through_cache(&user, dir.path);
    ASSERT_TRUE(dot3::detail::read_cached_floats(dir.path, "environment", key, count));
    const auto size = fs::file_size(file);
    // Another count, another key: not this file.
    EXPECT_FALSE(dot3::detail::read_cached_floats(dir.path, "environment", key, count - 1));
    EXPECT_FALSE(dot3::detail::read_cached_floats(dir.path, "environment", key + 1, count));

    const auto damage = [&](const char *what, const auto &how) {
        SCOPED_TRACE(what);
        how();
        EXPECT_FALSE(dot3::detail::read_cached_floats(dir.path, "environment", key, count));
        // Read through the cache, it is recomputed (the same bits) and the file made whole.
        expect_same(dot3::detail::prefilter_through_cache(&user, dir.path), reference);
        EXPECT_TRUE(dot3::detail::read_cached_floats(dir.path, "environment", key, count));
        EXPECT_EQ(fs::file_size(file), size);
    };
    damage("one byte of the texels flipped", [&] {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(std::streamoff(size / 2));
        f.put(char(0x5a));
    });
    damage("a byte of the header flipped", [&] {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(3);
        f.put('x');
    });
    damage("truncated", [&] { fs::resize_file(file, size - 100); });
    damage("empty", [&] { fs::resize_file(file, 0); });
    damage("zeros of the right size", [&] {
        std::ofstream(file, std::ios::binary | std::ios::trunc) << std::string(size, '\0');
    });
    // A link planted where the file goes is not followed on reading, and writing replaces the
    // link itself, never the file it points to.
    const fs::path target = dir.path / "target";
    std::ofstream(target) << "keep";
    fs::remove(file);
    fs::create_symlink(target, file);
    EXPECT_FALSE(dot3::detail::read_cached_floats(dir.path, "environment", key, count));
    expect_same(dot3::detail::prefilter_through_cache(&user, dir.path), reference);
    EXPECT_FALSE(fs::is_symlink(file));
    EXPECT_EQ(fs::file_size(target), 4u);
}

TEST(EnvironmentCache, DirectoryFollowsTheVariablesAndRefusesSharedOnes) {
    const ScratchDir dir("variables");
    const ScopedEnv no_disable("DOT3_CACHE_DISABLE", nullptr);
    {
        // DOT3_CACHE_DIR first, made 0700 where missing.
        const ScopedEnv at("DOT3_CACHE_DIR", (dir.path / "own").c_str());
        EXPECT_EQ(dot3::detail::cache_directory(), dir.path / "own");
        EXPECT_EQ(fs::status(dir.path / "own").permissions(), fs::perms::owner_all);
        const ScopedEnv off("DOT3_CACHE_DISABLE", "1");
        EXPECT_EQ(dot3::detail::cache_directory(), std::nullopt);
    }
    {
        // Else XDG_CACHE_HOME/dot3, else HOME/.cache/dot3 (parents made); relative ones ignored.
        const ScopedEnv relative("DOT3_CACHE_DIR", "relative/dir");
        const ScopedEnv xdg("XDG_CACHE_HOME", (dir.path / "xdg").c_str());
        EXPECT_EQ(dot3::detail::cache_directory(), dir.path / "xdg" / "dot3");
        const ScopedEnv no_xdg("XDG_CACHE_HOME", nullptr);
        const ScopedEnv home("HOME", (dir.path / "home").c_str());
        EXPECT_EQ(dot3::detail::cache_directory(), dir.path / "home" / ".cache" / "dot3");
        const ScopedEnv no_home("HOME", "");
        EXPECT_EQ(dot3::detail::cache_directory(), std::nullopt);
    }
    {
        // A directory others may write to is not trusted (nor one that is a file).
        fs::create_directories(dir.path / "shared");
        fs::permissions(dir.path / "shared", fs::perms::all, fs::perm_options::replace);
        const ScopedEnv at("DOT3_CACHE_DIR", (dir.path / "shared").c_str());
        EXPECT_EQ(dot3::detail::cache_directory(), std::nullopt);
        std::ofstream(dir.path / "file") << "x";
        const ScopedEnv file("DOT3_CACHE_DIR", (dir.path / "file").c_str());
        EXPECT_EQ(dot3::detail::cache_directory(), std::nullopt);
    }
}

TEST(EnvironmentCache, KeepsAtMostSixteenFiles) {
    const ScratchDir dir("prune");
    const std::vector<float> values(16, 1.0f);
    for (std::uint64_t key = 1; key <= 20; ++key) {
        ASSERT_TRUE(dot3::detail::write_cached_floats(dir.path, "test", key, values));
    }
    std::size_t files = 0;
    for ([[maybe_unused]] const auto &entry : fs::directory_iterator(dir.path)) {
        ++files;
    }
    EXPECT_EQ(files, 16u);
    EXPECT_TRUE(dot3::detail::read_cached_floats(dir.path, "test", 20, values.size()));
}

} // namespace
