// dot3: the command-line client (render, tangents, lint, diff, batch).

#include "dot3/process.hpp"
#include "dot3/render_context.hpp"

#include <cstring>
#include <iostream>
#include <string>

namespace {

constexpr const char *kUsage = R"(dot3: render, fix and check bump-mapped 3D assets.

Usage:
  dot3 info                 print the render context dot3 gets (EGL platform, GL renderer)
  dot3 --help               this text

Exit codes: 0 ok, 1 a check failed, 2 bad usage or input, 3 server or network failure.
)";

int info() {
    auto context = dot3::RenderContext::create(dot3::ContextOptions::from_environment());
    if (!context) {
        std::cerr << "dot3: " << dot3::to_string(context.error().code) << ": " << context.error().message << "\n";
        return 3;
    }
    const auto &i = context.value()->info();
    std::cout << "platform: " << i.platform << "\n"
              << "device:   " << i.device << "\n"
              << "vendor:   " << i.vendor << "\n"
              << "renderer: " << i.renderer << "\n"
              << "version:  " << i.version << "\n"
              << "samples:  " << i.max_samples << "\n";
    auto s = context.value()->self_test();
    std::cout << "self-test: " << (s ? "ok" : s.error().message) << "\n";
    return s ? 0 : 3;
}

} // namespace

int main(int argc, char **argv) {
    dot3::configure_process_allocator();
    if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
        std::cout << kUsage;
        return argc < 2 ? 2 : 0;
    }
    const std::string command = argv[1];
    if (command == "info") {
        return info();
    }
    std::cerr << "dot3: unknown command '" << command << "' (see dot3 --help)\n";
    return 2;
}
