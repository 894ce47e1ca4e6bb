// Image-based lighting: the cold prefilter of an environment on the CPU (the built-in neutral
// studio, generated at 512 x 256, the size of the chain's first level, and a 1k user image), and a
// warm thumbnail with shading pbr against the same with shading dot3 (the environment cached, as
// every render after the first one finds it), with and without MSAA.
//   build/bin/environment_bench [--benchmark_repetitions=5]
//   build/bin/environment_bench --benchmark_filter=Thumbnail --benchmark_repetitions=7
//       --benchmark_enable_random_interleaving=true   (one command line: the pair alternated)

#include "dot3/render.hpp"

#include "meshes.hpp"
#include "prepare/environment.hpp"

#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>

namespace {

dot3::RenderContext &context() {
    static std::unique_ptr<dot3::RenderContext> c =
        std::move(dot3::RenderContext::create().value());
    return *c;
}

// User + system CPU time of the whole process (llvmpipe's rasterizer threads included), in ms.
double process_cpu_ms() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    const auto ms = [](const timeval &t) { return double(t.tv_sec) * 1e3 + t.tv_usec / 1e3; };
    return ms(u.ru_utime) + ms(u.ru_stime);
}

void BM_PrefilterNeutralStudio(benchmark::State &state) {
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        auto env = dot3::detail::prefilter_environment(dot3::detail::neutral_environment(),
                                                       int(state.range(0)));
        benchmark::DoNotOptimize(env.sh);
    }
}
BENCHMARK(BM_PrefilterNeutralStudio)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond);

void BM_Prefilter1kImage(benchmark::State &state) {
    dot3::EnvironmentImage image;
    image.width = 1024;
    image.height = 512;
    image.rgb.resize(std::size_t(image.width) * std::size_t(image.height) * 3);
    for (std::size_t i = 0; i < image.rgb.size(); ++i) {
        image.rgb[i] = float(0.5 + 0.5 * std::sin(double(i) * 0.37)) * 4;
    }
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        auto env = dot3::detail::prefilter_environment(image, 2);
        benchmark::DoNotOptimize(env.sh);
    }
}
BENCHMARK(BM_Prefilter1kImage)->Unit(benchmark::kMillisecond);

// The thumbnails' scene: a 20k-triangle unit sphere of metal at `roughness`.
dot3::Scene metal_sphere(float roughness) {
    const auto m = dot3::test::sphere(128, 80);
    dot3::Scene s;
    dot3::Primitive p;
    p.positions = m.positions;
    p.normals = m.normals;
    p.uvs = {m.uvs};
    p.indices = m.indices;
    p.material = 0;
    s.primitives.push_back(std::move(p));
    dot3::Material mat;
    mat.metallic = 1;
    mat.roughness = roughness;
    s.materials.push_back(mat);
    return s;
}

// Times warm renders of `s` with `o`: the bases prepared and one render made first (programs,
// environment), then the benchmark's renders, with the whole process's CPU per render as
// process_cpu_ms (llvmpipe's threads included).
void time_warm_renders(benchmark::State &state, const dot3::Scene &s,
                       const dot3::RenderOptions &o) {
    auto geometry = dot3::prepare_geometry(s, o.basis, o.anisotropic).value();
    (void)dot3::render(context(), s, o, nullptr, geometry.get());
    const double cpu = process_cpu_ms();
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        auto image = dot3::render(context(), s, o, nullptr, geometry.get());
        benchmark::DoNotOptimize(image);
    }
    state.counters["process_cpu_ms"] = (process_cpu_ms() - cpu) / double(state.iterations());
}

// A 256 x 256 thumbnail of a 20k-triangle sphere, shading dot3 (0) or pbr with the neutral
// studio (1), 4x MSAA (the default) or none. process_cpu_ms is the whole process's CPU time per
// thumbnail: llvmpipe shades on threads of its own, which the benchmark's CPU column does not
// see (and real time sets the iteration count, which that column's ~1 ms would inflate).
void BM_Thumbnail(benchmark::State &state) {
    dot3::Scene s = metal_sphere(0.3f);
    dot3::RenderOptions o;
    o.width = o.height = 256;
    o.msaa = int(state.range(1));
    o.shading = state.range(0) == 1 ? dot3::Shading::pbr : dot3::Shading::dot3;
    time_warm_renders(state, s, o);
}
BENCHMARK(BM_Thumbnail)
    ->ArgsProduct({{0, 1}, {4, 1}})
    ->ArgNames({"pbr", "msaa"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// A 256^2 RGBA8 texture of `texel(x, y)`'s bytes.
template <class Texel> dot3::Texture generated_texture(const char *name, Texel texel) {
    dot3::Texture t;
    t.name = name;
    t.image.width = t.image.height = 256;
    t.image.rgba.resize(std::size_t(256) * 256 * 4);
    for (int y = 0; y < 256; ++y) {
        for (int x = 0; x < 256; ++x) {
            const std::array<std::uint8_t, 4> c = texel(x, y);
            std::copy(c.begin(), c.end(), t.image.rgba.begin() + (std::ptrdiff_t(y) * 256 + x) * 4);
        }
    }
    return t;
}

// The sphere above, textured as a real asset is: a base colour (sRGB tiles), a metallic-roughness
// texture (B metal, G roughness: metal and rough dielectric tiles, the roughness varying inside
// each) and a normal map (bumps), every one 256^2, each at its factor 1.
dot3::Scene textured_sphere() {
    dot3::Scene s = metal_sphere(1.0f);
    dot3::Material &m = s.materials[0];
    m.base_color_texture.texture = 0;
    m.gloss_texture.texture = 1;
    m.gloss_from_roughness = true;
    m.normal_texture.texture = 2;
    const auto tile = [](int x, int y) { return ((x / 32) + (y / 32)) % 2; };
    s.textures.push_back(generated_texture("base", [&](int x, int y) {
        return tile(x, y) ? std::array<std::uint8_t, 4>{200, 160, 90, 255}
                          : std::array<std::uint8_t, 4>{60, 90, 150, 255};
    }));
    s.textures.push_back(generated_texture("metallic_roughness", [&](int x, int y) {
        const auto g = std::uint8_t(tile(x, y) ? 50 + (x % 32) * 2 : 140 + (y % 32) * 3);
        return std::array<std::uint8_t, 4>{255, g, std::uint8_t(tile(x, y) ? 255 : 0), 255};
    }));
    s.textures.push_back(generated_texture("normal", [](int x, int y) {
        return std::array<std::uint8_t, 4>{std::uint8_t(128 + 60 * std::sin(x * 0.2)),
                                           std::uint8_t(128 + 60 * std::cos(y * 0.2)), 230, 255};
    }));
    return s;
}

// The textured sphere's 256 x 256 thumbnail at 4x MSAA, shading dot3 (0) or pbr with the neutral
// studio (1), with each one's default anisotropic filtering (anisotropy 0: dot3 1x, pbr 16x) or
// both at 1x or 16x: what an asset with base colour, metallic-roughness and normal maps costs
// against the same asset shaded dot3.
void BM_TexturedThumbnail(benchmark::State &state) {
    dot3::Scene s = textured_sphere();
    dot3::RenderOptions o;
    o.width = o.height = 256;
    o.shading = state.range(0) == 1 ? dot3::Shading::pbr : dot3::Shading::dot3;
    o.anisotropy = int(state.range(1));
    time_warm_renders(state, s, o);
}
BENCHMARK(BM_TexturedThumbnail)
    ->ArgsProduct({{0, 1}, {0, 1, 16}})
    ->ArgNames({"pbr", "anisotropy"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The pbr thumbnail above with a new roughness every time (40 levels in turn, more than the
// context keeps): what a draw's first specular slice (pbr_shaders.hpp's kSpecularSlice) adds to a
// warm thumbnail, at roughness 0 (the largest slice, 514^2 texels) and over 0.3..0.7.
void BM_ThumbnailNewSlice(benchmark::State &state) {
    dot3::Scene s = metal_sphere(1.0f);
    dot3::RenderOptions o;
    o.width = o.height = 256;
    o.shading = dot3::Shading::pbr;
    auto geometry = dot3::prepare_geometry(s, o.basis, o.anisotropic).value();
    (void)dot3::render(context(), s, o, nullptr, geometry.get()); // programs, environment
    const double cpu = process_cpu_ms();
    int i = 0;
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        const float step = state.range(0) == 0 ? 1e-4f : 0.01f;
        s.materials[0].roughness = (state.range(0) == 0 ? 0.0f : 0.3f) + step * float(i++ % 40);
        auto image = dot3::render(context(), s, o, nullptr, geometry.get());
        benchmark::DoNotOptimize(image);
    }
    state.counters["process_cpu_ms"] = (process_cpu_ms() - cpu) / double(state.iterations());
}
BENCHMARK(BM_ThumbnailNewSlice)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("rough")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

} // namespace

BENCHMARK_MAIN();
