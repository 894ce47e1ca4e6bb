// Render speed on the real EGL context: render + read back + PNG encode at 256^2, 512^2 and
// 1024^2 for 100k and 1M triangles (a torus with a 1024^2 normal map, 4x MSAA), the PNG encoder's
// settings, and the CPU mip chain.
//   build/bin/render_bench [--benchmark_repetitions=5]
//   DOT3_MALLOC_TUNING=0 build/bin/render_bench   (glibc malloc defaults, for comparison)

#include "dot3/compare.hpp"
#include "dot3/encode.hpp"
#include "dot3/process.hpp"
#include "dot3/render.hpp"

#include "meshes.hpp"
#include "output/png.hpp"
#include "prepare/mipmap.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <map>
#include <memory>

namespace {

dot3::RenderContext &context() {
    static std::unique_ptr<dot3::RenderContext> c =
        std::move(dot3::RenderContext::create().value());
    return *c;
}

dot3::Image normal_map(int size) {
    dot3::Image i;
    i.width = i.height = size;
    i.rgba.resize(std::size_t(size) * size * 4);
    for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
            std::uint8_t *p = i.rgba.data() + (std::size_t(y) * size + x) * 4;
            p[0] = std::uint8_t(128 + 80 * std::sin(x * 0.05));
            p[1] = std::uint8_t(128 + 80 * std::cos(y * 0.07));
            p[2] = 220;
            p[3] = 255;
        }
    }
    return i;
}

const dot3::Scene &scene(int triangles) {
    static std::map<int, dot3::Scene> cache;
    auto it = cache.find(triangles);
    if (it != cache.end()) {
        return it->second;
    }
    int segments = 1;
    while (segments * (segments / 2) * 2 < triangles) {
        ++segments;
    }
    const auto m = dot3::test::torus(segments, segments / 2);
    dot3::Scene s;
    dot3::Primitive p;
    p.positions = m.positions;
    p.normals = m.normals;
    p.uvs = {m.uvs};
    p.indices = m.indices;
    p.material = 0;
    s.primitives.push_back(std::move(p));
    dot3::Material mat;
    mat.normal_texture.texture = 0;
    s.materials.push_back(mat);
    s.textures.push_back({normal_map(1024), "normal"});
    return cache.emplace(triangles, std::move(s)).first->second;
}

void BM_RenderReadbackEncode(benchmark::State &state) {
    const dot3::Scene &s = scene(int(state.range(0)));
    dot3::RenderOptions o;
    o.width = o.height = int(state.range(1));
    dot3::RenderStats stats;
    double prepare = 0, upload = 0, draw = 0, encode = 0;
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        stats = {};
        auto image = dot3::render(context(), s, o, &stats);
        const auto t0 = std::chrono::steady_clock::now();
        auto png = dot3::encode_png(*image);
        encode += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                      .count();
        benchmark::DoNotOptimize(png);
        prepare += stats.prepare_ms;
        upload += stats.upload_ms;
        draw += stats.draw_ms;
    }
    const double n = double(state.iterations());
    state.counters["prepare_ms"] = prepare / n;
    state.counters["upload_ms"] = upload / n;
    state.counters["draw_ms"] = draw / n;
    state.counters["encode_ms"] = encode / n;
}
BENCHMARK(BM_RenderReadbackEncode)
    ->ArgsProduct({{100000, 1000000}, {256, 512, 1024}})
    ->ArgNames({"triangles", "size"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

const dot3::Image &rendered_512() {
    static const dot3::Image kImage = [] {
        dot3::RenderOptions o;
        o.background = {0.1f, 0.1f, 0.1f, 1};
        return std::move(dot3::render(context(), scene(100000), o).value());
    }();
    return kImage;
}

void BM_PngEncode(benchmark::State &state) {
    const dot3::Image &image = rendered_512();
    std::size_t bytes = 0;
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        auto png = dot3::detail::encode_png_with(image, int(state.range(0)), int(state.range(1)));
        bytes = png->size();
        benchmark::DoNotOptimize(png);
    }
    state.counters["bytes"] = double(bytes);
}
// (-1, 0): level 6, no filter (the defaults of the OpenImageIO writer dot3 used before libpng);
// (1, 0x10): zlib level 1 with the SUB filter (what dot3 uses).
BENCHMARK(BM_PngEncode)
    ->Args({-1, 0})
    ->Args({6, 0})
    ->Args({1, 0})
    ->Args({1, 0x10})
    ->Unit(benchmark::kMillisecond);

// The 512 x 512 render in each output format: (format, quality), format as dot3::ImageFormat
// (0 png, 1 jpeg, 2 webp), quality 0 the format's default, webp 100 lossless.
void BM_Encode(benchmark::State &state) {
    const dot3::Image &image = rendered_512();
    dot3::EncodeOptions o;
    o.format = dot3::ImageFormat(state.range(0));
    o.quality = int(state.range(1));
    std::size_t bytes = 0;
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        auto encoded = dot3::encode_image(image, o);
        bytes = encoded->size();
        benchmark::DoNotOptimize(encoded);
    }
    state.counters["bytes"] = double(bytes);
}
BENCHMARK(BM_Encode)
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({1, 75})
    ->Args({2, 0})
    ->Args({2, 100})
    ->ArgNames({"format", "quality"})
    ->Unit(benchmark::kMillisecond);

// `dot3 diff`'s metrics on two 512 x 512 renders a few degrees apart: 0 rmse, 1 ssim, 2 flip.
void BM_Compare(benchmark::State &state) {
    static const dot3::Image kOther = [] {
        dot3::RenderOptions o;
        o.background = {0.1f, 0.1f, 0.1f, 1};
        o.camera.yaw = 3;
        return std::move(dot3::render(context(), scene(100000), o).value());
    }();
    const dot3::Image &image = rendered_512();
    double value = 0;
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        const auto m = state.range(0) == 0   ? dot3::compare_rmse(image, kOther)
                       : state.range(0) == 1 ? dot3::compare_ssim(image, kOther)
                                             : dot3::compare_flip(image, kOther);
        value = m.value;
        benchmark::DoNotOptimize(m);
    }
    state.counters["value"] = value;
}
BENCHMARK(BM_Compare)->Arg(0)->Arg(1)->Arg(2)->ArgName("metric")->Unit(benchmark::kMillisecond);

void BM_CpuMipChain1024(benchmark::State &state) {
    const dot3::Image image = normal_map(1024);
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        auto levels = dot3::detail::build_mip_chain(image, state.range(0) != 0);
        benchmark::DoNotOptimize(levels);
    }
}
BENCHMARK(BM_CpuMipChain1024)->Arg(0)->Arg(1)->ArgName("srgb")->Unit(benchmark::kMillisecond);

} // namespace

int main(int argc, char **argv) {
    dot3::configure_process_allocator();
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
