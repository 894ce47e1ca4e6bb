// Animation cost: the per-frame CPU work of skinning the rest bases (poses, bone matrices,
// framing) against recomputing the bases from the deformed mesh ("the obvious approach"), for
// the 100k-triangle bending cylinder, and whole renders: one frame and a 16-frame sheet at 256^2.
//   build/bin/animation_bench [--benchmark_repetitions=5]

#include "dot3/render.hpp"

#include "gltf_builder.hpp"
#include "prepare/prepare.hpp"

#include <benchmark/benchmark.h>

#include <memory>

namespace {

dot3::RenderContext &context() {
    static std::unique_ptr<dot3::RenderContext> c =
        std::move(dot3::RenderContext::create().value());
    return *c;
}

// 250 segments x 200 rings x 2 = 100k triangles, skinned to two joints, normal-mapped.
const dot3::Scene &scene() {
    static const dot3::Scene kScene = [] {
        auto a = dot3::test::bending_cylinder(250, 200, 90);
        a.finish();
        return std::move(dot3::load_gltf(a.glb()).value());
    }();
    return kScene;
}

const dot3::PreparedGeometry &geometry() {
    static const auto kGeometry =
        dot3::prepare_geometry(scene(), dot3::BasisChoice::automatic, false).value();
    return *kGeometry;
}

dot3::RenderOptions options(dot3::RenderOptions::Animate animate) {
    dot3::RenderOptions o = dot3::default_options();
    o.width = o.height = 256;
    o.animate = animate;
    o.time = 0.6f;
    return o;
}

// The CPU half of one frame, the rest geometry (bases) already prepared and cached, as dot3d does.
void BM_FrameCpu(benchmark::State &state) {
    const auto animate = state.range(0) == 0 ? dot3::RenderOptions::Animate::skin
                                             : dot3::RenderOptions::Animate::recompute;
    const dot3::RenderOptions o = options(animate);
    const auto &g = geometry();
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        auto p = dot3::detail::prepare(scene(), o, nullptr, &g);
        benchmark::DoNotOptimize(p);
    }
    state.SetLabel(state.range(0) == 0 ? "skin" : "recompute");
    state.counters["triangles"] = double(g.triangles);
}
BENCHMARK(BM_FrameCpu)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// A whole render: one frame (range 1 = 1) or a 16-frame sheet (4 x 4 cells of 256^2).
void BM_Render(benchmark::State &state) {
    const auto animate = state.range(0) == 0 ? dot3::RenderOptions::Animate::skin
                                             : dot3::RenderOptions::Animate::recompute;
    dot3::RenderOptions o = options(animate);
    const int frames = int(state.range(1));
    if (frames > 1) {
        o.frames = frames;
        o.columns = 4;
        o.time.reset();
    }
    const auto &g = geometry();
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        auto image = dot3::render(context(), scene(), o, nullptr, &g);
        if (!image) {
            state.SkipWithError(image.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(image);
    }
    state.SetLabel(std::string(state.range(0) == 0 ? "skin" : "recompute") +
                   (frames > 1 ? " sheet" : " frame"));
    state.counters["frames_per_s"] = benchmark::Counter(double(frames) * double(state.iterations()),
                                                        benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Render)
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({0, 16})
    ->Args({1, 16})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

} // namespace

BENCHMARK_MAIN();
