// `dot3 tangents` as a whole process against the npm MikkTSpace reference's generateTangents:
//   build/bin/tangents_process_bench [DOT3 [RUNS [TRIANGLES [KEEP.glb [BEFORE]]]]]
//       (defaults: build/bin/dot3, 7 runs, 1000000 triangles; KEEP.glb: also write the input there,
//       "-" for nowhere; BEFORE: another dot3, e.g. a build of the previous commit, run alternating
//       with DOT3 in the same loop and printed beside it with the ratio of CPU times)
// Writes a normal-mapped torus GLB (one primitive: POSITION, NORMAL, TEXCOORD_0, 32-bit indices,
// a 256x256 PNG normal map) to a scratch folder, runs `DOT3 tangents IN -o OUT --basis B` RUNS
// times for each basis, alternating, and prints the median wall and CPU times and the largest peak
// RSS (the child's ru_maxrss, which is its VmHWM), next to the reference's median kernel time
// (timed inside node around generateTangents alone, 3 runs) and the ratios against it.
// A forked child starts with its parent's resident pages counted in its high-water mark, so the
// mesh and the GLB are freed before any child is timed, and the bench's own resident size at
// that point (a floor under every peak it reports) is printed.

#include "gltf_builder.hpp"
#include "meshes.hpp"
#include "oracle.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <malloc.h>
#include <string>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace {

struct Sample {
    double seconds = 0;
    double cpu_seconds = 0; // user + system, all threads
    long max_rss_kb = 0;
    int status = -1;
};

// One child process, its wall time from fork to reap and its peak resident set.
Sample run_process(const std::vector<std::string> &argv) {
    std::vector<char *> args;
    args.reserve(argv.size() + 1);
    for (const auto &a : argv) {
        args.push_back(const_cast<char *>(a.c_str()));
    }
    args.push_back(nullptr);
    Sample s;
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t pid = fork();
    if (pid == 0) {
        execv(args[0], args.data());
        _exit(127);
    }
    rusage usage{};
    int status = 0;
    wait4(pid, &status, 0, &usage);
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    s.max_rss_kb = usage.ru_maxrss;
    const auto secs = [](timeval t) { return double(t.tv_sec) + double(t.tv_usec) / 1e6; };
    s.cpu_seconds = secs(usage.ru_utime) + secs(usage.ru_stime);
    s.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return s;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

// This process's resident set in kB (VmRSS).
long own_rss_kb() {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.rfind("VmRSS:", 0) == 0) {
            return std::atol(line.c_str() + 6);
        }
    }
    return 0;
}

std::string load_average() {
    std::ifstream in("/proc/loadavg");
    std::string one, five, fifteen;
    in >> one >> five >> fifteen;
    return one + " " + five + " " + fifteen;
}

} // namespace

int main(int argc, char **argv) {
    const std::string dot3 = argc > 1 ? argv[1] : "build/bin/dot3";
    const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 7;
    const int triangles = argc > 3 ? std::atoi(argv[3]) : 1000000;
    int segments = 1;
    while (segments * (segments / 2) * 2 < triangles) {
        ++segments;
    }
    auto mesh = dot3::test::torus(segments, segments / 2);
    auto asset = dot3::test::asset_from_mesh(mesh);
    const int normal = asset.add_texture(dot3::test::striped_normal_png(256));
    asset.json["materials"] = {{{"normalTexture", {{"index", normal}}}}};
    asset.json["meshes"][0]["primitives"][0]["material"] = 0;
    auto glb = asset.glb();

    char scratch[] = "/tmp/dot3-tangents-bench-XXXXXX";
    if (!mkdtemp(scratch)) {
        std::perror("mkdtemp");
        return 1;
    }
    const std::string in = std::string(scratch) + "/torus.glb";
    const std::string out = std::string(scratch) + "/out.glb";
    std::ofstream(in, std::ios::binary)
        .write(reinterpret_cast<const char *>(glb.data()), std::streamsize(glb.size()));
    std::printf("asset: torus, %zu triangles, %zu-byte GLB (%.1f MB); load average %s\n",
                mesh.triangle_count(), glb.size(), double(glb.size()) / 1e6,
                load_average().c_str());
    if (argc > 4 && std::string(argv[4]) != "-") {
        std::ofstream(argv[4], std::ios::binary)
            .write(reinterpret_cast<const char *>(glb.data()), std::streamsize(glb.size()));
    }

    std::vector<double> reference_ms;
    for (int i = 0; i < 3; ++i) {
        std::string error;
        double ms = 0;
        if (dot3::test::reference_mikktspace(mesh, error, &ms).empty()) {
            std::fprintf(stderr, "reference failed: %s\n", error.c_str());
            return 1;
        }
        reference_ms.push_back(ms);
    }
    const double reference = median(reference_ms) / 1000;
    std::printf("npm mikktspace generateTangents alone: median %.3f s (of 3)\n", reference);
    const std::size_t file_size = glb.size();
    mesh = {};
    asset = {};
    std::vector<std::uint8_t>().swap(glb);
    malloc_trim(0); // hand the freed heap back, so no child starts with it
    std::printf("bench's own RSS before timing: %.1f MB\n", double(own_rss_kb()) * 1024 / 1e6);

    const char *bases[] = {"mikktspace", "seed"};
    // binaries[0] is DOT3; binaries[1], when given, BEFORE. Each run alternates which goes first.
    std::vector<std::string> binaries = {dot3};
    if (argc > 5) {
        binaries.emplace_back(argv[5]);
    }
    std::vector<double> wall[2][2], cpu[2][2];
    long peak[2][2] = {{0, 0}, {0, 0}};
    for (const auto &binary : binaries) {
        run_process({binary, "tangents", in, "-o", out}); // page cache and binary warm
    }
    for (int r = 0; r < runs; ++r) {
        for (int b = 0; b < 2; ++b) {
            for (std::size_t k = 0; k < binaries.size(); ++k) {
                const std::size_t which = r % 2 == 0 ? k : binaries.size() - 1 - k;
                const auto s =
                    run_process({binaries[which], "tangents", in, "-o", out, "--basis", bases[b]});
                if (s.status != 0) {
                    std::fprintf(stderr, "%s tangents --basis %s exited %d\n",
                                 binaries[which].c_str(), bases[b], s.status);
                    return 1;
                }
                wall[which][b].push_back(s.seconds);
                cpu[which][b].push_back(s.cpu_seconds);
                peak[which][b] = std::max(peak[which][b], s.max_rss_kb);
            }
        }
    }
    for (int b = 0; binaries.size() > 1 && b < 2; ++b) {
        std::printf("before (%s) --basis %-10s median %.3f s wall, %.3f s CPU, peak RSS %.1f MB; "
                    "now/before CPU %.2f\n",
                    binaries[1].c_str(), bases[b], median(wall[1][b]), median(cpu[1][b]),
                    double(peak[1][b]) * 1024 / 1e6, median(cpu[0][b]) / median(cpu[1][b]));
    }
    const double targets[] = {10, 30};
    for (int b = 0; b < 2; ++b) {
        const double w = median(wall[0][b]);
        const double rss = double(peak[0][b]) * 1024;
        std::printf("dot3 tangents --basis %-10s median %.3f s wall, %.3f s CPU (of %d), "
                    "peak RSS %.1f MB "
                    "(%.2fx the file); %.1fx faster than the reference kernel (target %.0fx: "
                    "<= %.3f s) %s\n",
                    bases[b], w, median(cpu[0][b]), runs, rss / 1e6, rss / double(file_size),
                    reference / w, targets[b], reference / targets[b],
                    w <= reference / targets[b] && rss <= 3.0 * double(file_size) ? "met"
                                                                                  : "NOT met");
    }
    std::printf("load average after: %s\n", load_average().c_str());
    std::remove(in.c_str());
    std::remove(out.c_str());
    rmdir(scratch);
    return 0;
}
