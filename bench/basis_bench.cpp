// Texture-space basis speed: both methods on 100k- and 1M-triangle tori, one thread.
// BM_Mikktspace computes the bases alone, as dot3 tangents and renders do;
// BM_MikktspaceWithFacts also fills lint's per-triangle facts (BasisOptions::triangle_facts), as
// earlier BM_Mikktspace did.
//   build/bin/basis_bench [--benchmark_repetitions=5]

#include "dot3/basis.hpp"
#include "dot3/process.hpp"

#include "meshes.hpp"

#include <benchmark/benchmark.h>

#include <map>

namespace {

const dot3::test::TestMesh &mesh(int triangles) {
    static std::map<int, dot3::test::TestMesh> cache;
    auto it = cache.find(triangles);
    if (it == cache.end()) {
        // segments * sides * 2 triangles, sides = segments / 2.
        int segments = 1;
        while (segments * (segments / 2) * 2 < triangles) {
            ++segments;
        }
        it = cache.emplace(triangles, dot3::test::torus(segments, segments / 2)).first;
    }
    return it->second;
}

void run(benchmark::State &state, dot3::BasisMethod method, bool anisotropic,
         bool triangle_facts = true) {
    const auto &m = mesh(int(state.range(0)));
    dot3::BasisOptions o;
    o.method = method;
    o.anisotropic = anisotropic;
    o.triangle_facts = triangle_facts;
    for (auto _ : state) { // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark loop
        auto r = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, o);
        benchmark::DoNotOptimize(r);
    }
    state.counters["triangles/s"] = benchmark::Counter(
        double(m.triangle_count()) * double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Seed(benchmark::State &s) {
    run(s, dot3::BasisMethod::seed, false);
}
void BM_SeedAnisotropic(benchmark::State &s) {
    run(s, dot3::BasisMethod::seed, true);
}
void BM_Mikktspace(benchmark::State &s) {
    run(s, dot3::BasisMethod::mikktspace, false, false);
}
void BM_MikktspaceWithFacts(benchmark::State &s) {
    run(s, dot3::BasisMethod::mikktspace, false, true);
}

BENCHMARK(BM_Seed)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SeedAnisotropic)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Mikktspace)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MikktspaceWithFacts)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);

} // namespace

// The binaries tune malloc at start-up (dot3/process.hpp); measure the same way.
int main(int argc, char **argv) {
    dot3::configure_process_allocator();
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
