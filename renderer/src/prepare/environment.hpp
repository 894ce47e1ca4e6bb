#pragma once
// Image-based lighting on the CPU, once per environment: the built-in neutral studio, the GGX
// prefiltered specular chain, the irradiance as spherical harmonics and the split-sum DFG table
// (Karis, "Real Shading in Unreal Engine 4", 2013). No GL: the renderer uploads the results.
//
// Directions and the equirectangular layout are three.js's (what model-viewer reads an .hdr
// with): texel (u, v), u and v in [0, 1] across and down the image, looks along
// (sin(theta) cos(phi), cos(theta), sin(theta) sin(phi)) with phi = 2 pi (u - 0.5) and
// theta = pi v, so the top row is +Y, the centre column +X and u = 0.75 is +Z.

#include "dot3/render.hpp"

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

namespace dot3::detail {

/// Specular levels: level i is read for perceptual roughness i / (kSpecularLevels - 1).
inline constexpr int kSpecularLevels = 6;
/// Level i is prefiltered for kLevelRoughness times the roughness it is read for: the narrower
/// lobe comes closer to model-viewer's (three.js's PMREM blurs less than the split sum's GGX lobe
/// at N = V = R; README, "Fidelity against model-viewer", has the measurements).
inline constexpr float kLevelRoughness = 0.75f;
/// Level 0's width (its height is half); each level halves both.
inline constexpr int kSpecularWidth = 512;
/// The DFG table's size: kDfgSize x kDfgSize, x = N.V, y = roughness (texel centres).
inline constexpr int kDfgSize = 32;

struct PrefilteredEnvironment {
    /// kSpecularLevels equirectangular images, kSpecularWidth >> i wide.
    std::vector<EnvironmentImage> specular;
    /// Irradiance over pi as 9 RGB spherical-harmonic coefficients (bands 0..2, real basis of
    /// Ramamoorthi & Hanrahan 2001, cosine lobe already convolved): a white Lambertian surface
    /// facing n reflects sum_i sh[i] * Y_i(n).
    std::array<Vec3f, 9> sh{};
    std::size_t bytes() const;
};

/// The built-in neutral studio (`environment=neutral`): a white room laid out as model-viewer's
/// "neutral" environment, lit by one point light above the model, with six white boxes on the
/// floor and six emissive wall panels (docs/shading.md, "The environment"). `width` x
/// width / 2 texels, traced on two threads.
EnvironmentImage neutral_environment(int width = kSpecularWidth);

/// The nine real spherical harmonics Y_0..Y_8 at unit direction d.
std::array<float, 9> sh_basis(const Vec3f &d);

/// Prefilters an equirectangular environment (width >= 2, height >= 1, finite non-negative
/// radiance): per output texel the GGX lobe about the texel's direction (N = V = R) is
/// importance-sampled, each sample read from the source's box-filtered mip chain at the level its
/// solid angle covers (Krivanek & Colbert, "Real-time Shading with Filtered Importance Sampling",
/// 2008); the irradiance is projected onto spherical harmonics and convolved with the cosine.
/// Uses up to `threads` threads.
PrefilteredEnvironment prefilter_environment(const EnvironmentImage &source, int threads = 2);

/// `image` prefiltered (the built-in neutral studio where null), as prefilter_environment makes
/// it with two threads: read from the disk cache in `dir` where that holds it for this build
/// (environment_cache.hpp), else computed and stored there. `dir` nullopt: always computed.
PrefilteredEnvironment prefilter_through_cache(const EnvironmentImage *image,
                                               const std::optional<std::filesystem::path> &dir);

/// The split-sum DFG table for Smith height-correlated GGX: per texel (N.V, roughness) the pair
/// (A, B) with specular reflectance F0 * A + B under a uniform white environment. RG, row by row
/// (roughness rows), kDfgSize x kDfgSize. Made once a process, through the disk cache.
const std::vector<float> &dfg_table();

/// The prefiltered built-in neutral environment (`image` null), or `image` prefiltered; computed
/// once on a thread of its own (prefilter_through_cache: from the disk cache where it holds it)
/// and kept (a small cache keyed by content, at most four user images). Callers asking while it is
/// being made wait for that one computation, up to `deadline`: past it, nullptr (the computation
/// goes on, for the next caller).
std::shared_ptr<const PrefilteredEnvironment> cached_environment(
    const std::shared_ptr<const EnvironmentImage> &image,
    std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max());

/// (dot3::warm_neutral_environment, declared in dot3/render.hpp, is defined with these.)

/// A 64-bit hash of an environment's size and texels (the cache key, and the GL cache's).
std::uint64_t environment_key(const EnvironmentImage *image);

} // namespace dot3::detail
