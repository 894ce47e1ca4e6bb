#pragma once
// Test support: one real EGL render context for a whole test program (Mesa llvmpipe on CI), made
// on first use from the environment (DOT3_EGL_PLATFORM, DOT3_EGL_DEVICE). A program that cannot
// make one fails at once with the reason, rather than every test failing on its own.

#include "dot3/render_context.hpp"

namespace dot3::test {

RenderContext &shared_context();

} // namespace dot3::test
