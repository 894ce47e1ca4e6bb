// dot3's MikkTSpace against the npm reference on the same mesh, in the same run:
//   build/bin/basis_reference_ratio [TRIANGLES]   (default 100000)
// Prints each side's median of 5 runs (the reference timed inside node, excluding start-up and
// file I/O) and the ratio.

#include "dot3/basis.hpp"

#include "meshes.hpp"
#include "oracle.hpp"

#include "dot3/process.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

int main(int argc, char **argv) {
    dot3::configure_process_allocator();
    const int triangles = argc > 1 ? std::atoi(argv[1]) : 100000;
    int segments = 1;
    while (segments * (segments / 2) * 2 < triangles) {
        ++segments;
    }
    const auto m = dot3::test::torus(segments, segments / 2);
    std::vector<double> ours, theirs;
    for (int i = 0; i < 5; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        auto r = dot3::compute_basis({m.positions, m.normals, m.uvs, m.indices}, {});
        const auto t1 = std::chrono::steady_clock::now();
        if (!r) {
            std::fprintf(stderr, "compute_basis failed: %s\n", r.error().message.c_str());
            return 1;
        }
        ours.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        std::string error;
        double ms = 0;
        if (dot3::test::reference_mikktspace(m, error, &ms).empty()) {
            std::fprintf(stderr, "reference failed: %s\n", error.c_str());
            return 1;
        }
        theirs.push_back(ms);
    }
    std::sort(ours.begin(), ours.end());
    std::sort(theirs.begin(), theirs.end());
    const double a = ours[2], b = theirs[2];
    std::printf("mesh: torus, %zu triangles\n", m.triangle_count());
    std::printf("dot3 mikktspace:  median %8.2f ms  (%.2f M triangles/s)\n", a,
                m.triangle_count() / a / 1000);
    std::printf("npm mikktspace:   median %8.2f ms  (%.2f M triangles/s)\n", b,
                m.triangle_count() / b / 1000);
    std::printf("ratio: dot3 is %.1fx faster\n", b / a);
    return 0;
}
