#include "shared_context.hpp"

#include <cstdio>
#include <cstdlib>
#include <memory>

namespace dot3::test {

RenderContext &shared_context() {
    static std::unique_ptr<RenderContext> c = [] {
        auto r = RenderContext::create(ContextOptions::from_environment());
        if (!r) {
            std::fprintf(stderr, "no render context: %s\n", r.error().message.c_str());
            std::abort();
        }
        return std::move(r.value());
    }();
    return *c;
}

} // namespace dot3::test
