// Image-based lighting on the CPU (environment.hpp): the neutral studio, the prefiltered
// specular chain, spherical-harmonic irradiance and the DFG table.

#include "prepare/environment.hpp"

#include "math.hpp"
#include "prepare/environment_cache.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <future>
#include <iterator>
#include <mutex>
#include <optional>
#include <thread>

namespace dot3::detail {

namespace {

constexpr float kPi = 3.14159265358979f;

// Direction of an equirectangular position (u, v in [0, 1]), three.js's layout.
Vec3f direction_of(float u, float v) {
    const float phi = 2 * kPi * (u - 0.5f), theta = kPi * v;
    return {std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)};
}

// atan2(y, x) in [-pi, pi] to within 1.2e-5 radians (a hundredth of a 1k image's texel), several
// times cheaper than std::atan2: the prefilter reads a million directions. atan on [0, 1] is
// Abramowitz & Stegun's polynomial 4.4.49 (|error| <= 1.2e-5), then the octant.
float fast_atan2(float y, float x) {
    const float ax = std::abs(x), ay = std::abs(y);
    const float hi = std::max(ax, ay), lo = std::min(ax, ay);
    if (hi == 0) {
        return 0;
    }
    const float a = lo / hi, s = a * a;
    float r = a * (0.9998660f +
                   s * (-0.3302995f + s * (0.1801410f + s * (-0.0851330f + s * 0.0208351f))));
    if (ay > ax) {
        r = kPi / 2 - r;
    }
    if (x < 0) {
        r = kPi - r;
    }
    return y < 0 ? -r : r;
}

// A box-filtered mip chain of an equirectangular image, level 0 the image itself.
struct Chain {
    std::vector<EnvironmentImage> levels;

    explicit Chain(const EnvironmentImage &image) {
        levels.push_back(image);
        while (levels.back().height > 1) {
            const EnvironmentImage &a = levels.back();
            EnvironmentImage b;
            b.width = std::max(1, a.width / 2);
            b.height = std::max(1, a.height / 2);
            b.rgb.resize(std::size_t(b.width) * std::size_t(b.height) * 3);
            for (int y = 0; y < b.height; ++y) {
                for (int x = 0; x < b.width; ++x) {
                    for (int c = 0; c < 3; ++c) {
                        float sum = 0;
                        for (int k = 0; k < 4; ++k) {
                            const int sx = std::min(a.width - 1, x * 2 + (k & 1));
                            const int sy = std::min(a.height - 1, y * 2 + (k >> 1));
                            sum +=
                                a.rgb[(std::size_t(sy) * std::size_t(a.width) + std::size_t(sx)) *
                                          3 +
                                      std::size_t(c)];
                        }
                        b.rgb[(std::size_t(y) * std::size_t(b.width) + std::size_t(x)) * 3 +
                              std::size_t(c)] = sum / 4;
                    }
                }
            }
            levels.push_back(std::move(b));
        }
    }

    // Bilinear in one level: u wraps, v clamps.
    static Vec3f bilinear(const EnvironmentImage &l, float u, float v) {
        const float x = u * float(l.width) - 0.5f, y = v * float(l.height) - 0.5f;
        const float fx = std::floor(x), fy = std::floor(y);
        const float tx = x - fx, ty = y - fy;
        // u is in [0, 1], so x0 is in [-1, width - 1]: one step wraps it (no division).
        int x0 = int(fx);
        x0 = x0 < 0 ? x0 + l.width : x0 >= l.width ? x0 - l.width : x0;
        const int x1 = x0 + 1 == l.width ? 0 : x0 + 1;
        const int y0 = std::clamp(int(fy), 0, l.height - 1);
        const int y1 = std::min(int(fy) + 1, l.height - 1);
        const float *r0 = &l.rgb[std::size_t(y0) * std::size_t(l.width) * 3];
        const float *r1 = &l.rgb[std::size_t(std::max(y1, 0)) * std::size_t(l.width) * 3];
        const float *p00 = r0 + std::size_t(x0) * 3, *p01 = r0 + std::size_t(x1) * 3;
        const float *p10 = r1 + std::size_t(x0) * 3, *p11 = r1 + std::size_t(x1) * 3;
        const float w00 = (1 - tx) * (1 - ty), w01 = tx * (1 - ty), w10 = (1 - tx) * ty,
                    w11 = tx * ty;
        return {w00 * p00[0] + w01 * p01[0] + w10 * p10[0] + w11 * p11[0],
                w00 * p00[1] + w01 * p01[1] + w10 * p10[1] + w11 * p11[1],
                w00 * p00[2] + w01 * p01[2] + w10 * p10[2] + w11 * p11[2]};
    }

    // The equirectangular position (u in [0, 1], v in [0, 1]) of unit direction d.
    static std::array<float, 2> uv_of(const Vec3f &d) {
        const float y = std::clamp(d[1], -1.0f, 1.0f);
        return {0.5f + fast_atan2(d[2], d[0]) / (2 * kPi),
                fast_atan2(std::sqrt(std::max(0.0f, 1 - y * y)), y) / kPi}; // acos(y)
    }

    // Trilinear at direction d (unit length) and fractional level lod.
    Vec3f sample(const Vec3f &d, float lod) const {
        const auto uv = uv_of(d);
        return sample(uv[0], uv[1], lod);
    }

    // Trilinear at (u, v), u in [0, 1], and fractional level lod.
    Vec3f sample(float u, float v, float lod) const {
        lod = std::clamp(lod, 0.0f, float(levels.size() - 1));
        const auto l0 = std::size_t(lod);
        const std::size_t l1 = std::min(l0 + 1, levels.size() - 1);
        const float t = lod - float(l0);
        const Vec3f a = bilinear(levels[l0], u, v);
        if (t == 0 || l1 == l0) {
            return a;
        }
        const Vec3f b = bilinear(levels[l1], u, v);
        return {a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t};
    }
};

// Van der Corput radical inverse in base 2: the Hammersley set's second coordinate.
float radical_inverse(std::uint32_t bits) {
    bits = (bits << 16u) | (bits >> 16u);
    bits = ((bits & 0x55555555u) << 1u) | ((bits & 0xAAAAAAAAu) >> 1u);
    bits = ((bits & 0x33333333u) << 2u) | ((bits & 0xCCCCCCCCu) >> 2u);
    bits = ((bits & 0x0F0F0F0Fu) << 4u) | ((bits & 0xF0F0F0F0u) >> 4u);
    bits = ((bits & 0x00FF00FFu) << 8u) | ((bits & 0xFF00FF00u) >> 8u);
    return float(bits) * 2.3283064365386963e-10f;
}

// A GGX-distributed half vector about +Z (Walter et al. 2007, eq. 35-36) for alpha = roughness^2.
Vec3f ggx_half_vector(std::uint32_t i, std::uint32_t n, float alpha) {
    const float e1 = (float(i) + 0.5f) / float(n), e2 = radical_inverse(i);
    const float cos_theta = std::sqrt((1 - e1) / (1 + (alpha * alpha - 1) * e1));
    const float sin_theta = std::sqrt(std::max(0.0f, 1 - cos_theta * cos_theta));
    const float phi = 2 * kPi * e2;
    return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}

float ggx_d(float n_dot_h, float alpha) {
    const float a2 = alpha * alpha;
    const float f = n_dot_h * n_dot_h * (a2 - 1) + 1;
    return a2 / (kPi * f * f);
}

// One sample of a prefiltering lobe, in the frame whose +Z is the lobe's axis.
struct LobeSample {
    Vec3f l;
    float weight, lod;
};

// The lobe of `roughness` (N = V = R: its shape is the same about every direction), with the
// source level each sample reads (Colbert & Krivanek: half log2 of the sample's solid angle over
// a source texel's; their +1 bias blurs a narrow lobe past what model-viewer shows, so it is
// left out).
std::vector<LobeSample> lobe(float roughness, std::uint32_t count, float texel_solid_angle) {
    const float alpha = std::max(roughness * roughness, 1e-4f);
    std::vector<LobeSample> out;
    for (std::uint32_t i = 0; i < count; ++i) {
        const Vec3f h = ggx_half_vector(i, count, alpha);
        const Vec3f l{2 * h[2] * h[0], 2 * h[2] * h[1], 2 * h[2] * h[2] - 1};
        if (l[2] <= 0) {
            continue;
        }
        const float pdf = ggx_d(h[2], alpha) / 4; // pdf_L = D(h) (N.H) / (4 V.H), N = V
        const float solid_angle = 1 / (float(count) * pdf);
        const float lod = std::max(0.0f, 0.5f * std::log2(solid_angle / texel_solid_angle));
        out.push_back({l, l[2], lod});
    }
    return out;
}

// Runs body(row) for rows [0, rows) on up to `threads` threads.
template <class F> void parallel_rows(int rows, int threads, const F &body) {
    threads = std::clamp(threads, 1, 16);
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) {
        pool.emplace_back([&, t] {
            for (int y = t; y < rows; y += threads) {
                body(y);
            }
        });
    }
    for (int y = 0; y < rows; y += threads) {
        body(y);
    }
    for (auto &th : pool) {
        th.join();
    }
}

EnvironmentImage prefilter_level(const Chain &chain, int level, int threads) {
    EnvironmentImage out;
    out.width = std::max(1, kSpecularWidth >> level);
    out.height = std::max(1, out.width / 2);
    out.rgb.resize(std::size_t(out.width) * std::size_t(out.height) * 3);
    const EnvironmentImage &source = chain.levels[0];
    const float roughness = kLevelRoughness * float(level) / float(kSpecularLevels - 1);
    const float texel = 4 * kPi / (float(source.width) * float(source.height));
    // A mirror reads the source filtered to the output's texel size: where a level of the chain
    // has the output's size, its texel centres are the output's, and it is the answer.
    const float mirror_lod = std::max(0.0f, std::log2(float(source.width) / float(out.width)));
    if (level == 0) {
        for (const EnvironmentImage &l : chain.levels) {
            if (l.width == out.width && l.height == out.height) {
                out.rgb = l.rgb;
                return out;
            }
        }
    }
    // Filtered importance sampling needs few samples for a narrow lobe read from a fine level,
    // more as the lobe widens: the large levels cost the most, so they get the fewest.
    constexpr std::uint32_t kSamples[kSpecularLevels] = {0, 24, 40, 64, 96, 128};
    const std::vector<LobeSample> samples =
        level == 0 ? std::vector<LobeSample>{} : lobe(roughness, kSamples[level], texel);
    float weight = 0;
    for (const LobeSample &s : samples) {
        weight += s.weight;
    }
    parallel_rows(out.height, threads, [&](int y) {
        const float v = (float(y) + 0.5f) / float(out.height);
        float *row = &out.rgb[std::size_t(y) * std::size_t(out.width) * 3];
        if (samples.empty()) {
            for (int x = 0; x < out.width; ++x) {
                const Vec3f c =
                    chain.sample(direction_of((float(x) + 0.5f) / float(out.width), v), mirror_lod);
                std::copy_n(c.data(), 3, row + std::size_t(x) * 3);
            }
            return;
        }
        // The lobe about the row's first texel, in the source's (u, v): turning about +Y only
        // moves u, so texel x reads the same positions moved by x / width across (the frame
        // below turns with the texel). Near a pole the frame's up changes; there each texel
        // places its own lobe.
        const Vec3f r0 = direction_of(0.5f / float(out.width), v);
        const bool turns = std::abs(r0[1]) < 0.999f;
        std::vector<std::array<float, 2>> at(samples.size());
        for (int x = 0; x < out.width; ++x) {
            if (x == 0 || !turns) {
                const Vec3f r = direction_of((float(x) + 0.5f) / float(out.width), v);
                const Vec3f up = std::abs(r[1]) < 0.999f ? Vec3f{0, 1, 0} : Vec3f{1, 0, 0};
                const Vec3f tx = normalizef(crossf(up, r));
                const Vec3f ty = crossf(r, tx);
                for (std::size_t k = 0; k < samples.size(); ++k) {
                    const Vec3f &l = samples[k].l;
                    const Vec3f d{tx[0] * l[0] + ty[0] * l[1] + r[0] * l[2],
                                  tx[1] * l[0] + ty[1] * l[1] + r[1] * l[2],
                                  tx[2] * l[0] + ty[2] * l[1] + r[2] * l[2]};
                    at[k] = Chain::uv_of(d);
                }
            }
            const float shift = turns ? float(x) / float(out.width) : 0;
            Vec3f sum{0, 0, 0};
            for (std::size_t k = 0; k < samples.size(); ++k) {
                float u = at[k][0] + shift;
                u = u >= 1 ? u - 1 : u;
                const Vec3f c = chain.sample(u, at[k][1], samples[k].lod);
                const float w = samples[k].weight;
                sum = {sum[0] + c[0] * w, sum[1] + c[1] * w, sum[2] + c[2] * w};
            }
            row[std::size_t(x) * 3] = sum[0] / weight;
            row[std::size_t(x) * 3 + 1] = sum[1] / weight;
            row[std::size_t(x) * 3 + 2] = sum[2] / weight;
        }
    });
    return out;
}

// Projects the radiance onto the nine harmonics (each texel weighted by its solid angle) and
// convolves with the clamped cosine: A0 = pi, A1 = 2 pi / 3, A2 = pi / 4 (Ramamoorthi &
// Hanrahan 2001, eq. 8), over pi.
std::array<Vec3f, 9> irradiance_sh(const EnvironmentImage &image) {
    std::array<double, 27> sum{};
    const double dphi = 2 * double(kPi) / image.width, dtheta = double(kPi) / image.height;
    for (int y = 0; y < image.height; ++y) {
        const float v = (float(y) + 0.5f) / float(image.height);
        const double solid_angle = dphi * dtheta * std::sin(double(kPi) * v);
        for (int x = 0; x < image.width; ++x) {
            const Vec3f d = direction_of((float(x) + 0.5f) / float(image.width), v);
            const auto basis = sh_basis(d);
            const float *p =
                &image.rgb[(std::size_t(y) * std::size_t(image.width) + std::size_t(x)) * 3];
            for (std::size_t i = 0; i < 9; ++i) {
                for (std::size_t c = 0; c < 3; ++c) {
                    sum[i * 3 + c] += double(p[c]) * basis[i] * solid_angle;
                }
            }
        }
    }
    constexpr double kBand[9] = {1, 2.0 / 3, 2.0 / 3, 2.0 / 3, 0.25, 0.25, 0.25, 0.25, 0.25};
    std::array<Vec3f, 9> out{};
    for (std::size_t i = 0; i < 9; ++i) {
        for (std::size_t c = 0; c < 3; ++c) {
            out[i][c] = float(sum[i * 3 + c] * kBand[i]); // A_l / pi
        }
    }
    return out;
}

// Smith height-correlated visibility V = G / (4 N.L N.V) (Heitz 2014, eq. 99; glTF 2.0
// Appendix B).
float visibility(float n_dot_v, float n_dot_l, float alpha) {
    const float a2 = alpha * alpha;
    const float gv = n_dot_l * std::sqrt(n_dot_v * n_dot_v * (1 - a2) + a2);
    const float gl = n_dot_v * std::sqrt(n_dot_l * n_dot_l * (1 - a2) + a2);
    return 0.5f / (gv + gl);
}

std::vector<float> make_dfg_table() {
    std::vector<float> out(std::size_t(kDfgSize) * kDfgSize * 2);
    constexpr std::uint32_t kSamples = 512;
    for (int y = 0; y < kDfgSize; ++y) {
        const float roughness = (float(y) + 0.5f) / kDfgSize;
        const float alpha = roughness * roughness;
        for (int x = 0; x < kDfgSize; ++x) {
            const float n_dot_v = (float(x) + 0.5f) / kDfgSize;
            const Vec3f v{std::sqrt(1 - n_dot_v * n_dot_v), 0, n_dot_v};
            double a = 0, b = 0;
            for (std::uint32_t i = 0; i < kSamples; ++i) {
                const Vec3f h = ggx_half_vector(i, kSamples, alpha);
                const float v_dot_h = dotf(v, h);
                const Vec3f l{2 * v_dot_h * h[0] - v[0], 2 * v_dot_h * h[1] - v[1],
                              2 * v_dot_h * h[2] - v[2]};
                if (l[2] <= 0 || v_dot_h <= 0) {
                    continue;
                }
                // f N.L / pdf with pdf_L = D N.H / (4 V.H): V F 4 N.L V.H / N.H.
                const float g = visibility(n_dot_v, l[2], alpha) * 4 * l[2] * v_dot_h / h[2];
                const float fc = std::pow(1 - v_dot_h, 5.0f);
                a += double((1 - fc) * g);
                b += double(fc * g);
            }
            const std::size_t at = (std::size_t(y) * kDfgSize + std::size_t(x)) * 2;
            out[at] = float(a / kSamples);
            out[at + 1] = float(b / kSamples);
        }
    }
    return out;
}

} // namespace

std::size_t PrefilteredEnvironment::bytes() const {
    std::size_t n = sizeof(*this);
    for (const auto &l : specular) {
        n += l.rgb.size() * sizeof(float);
    }
    return n;
}

EnvironmentImage neutral_environment(int width) {
    // A room seen from inside, the way model-viewer builds its "neutral" environment (a scene
    // rendered into a cube map): a white box 31.5 x 28.5 x 31.5 around the model, its floor 4.55
    // below it, lit by one point light (400 cd, cut off at 28, inverse square) over the model; a
    // few white boxes standing on the floor; emissive panels (radiance 80, 23, 16, ...) on the
    // walls. Every direction from the model is traced to the nearest surface: a panel gives its
    // radiance, a wall or box the point light's diffuse reflection (white, no shadows). 2 x 2
    // rays a texel. The whole is scaled by 1.3, the exposure model-viewer adds for it.
    struct Box {
        Vec3f centre, half;
        float turn;     // about +Y, radians (+X toward -Z)
        float emission; // 0: white diffuse
    };
    static const Box kBoxes[] = {
        {{-10.906f, -4.5f, 1.846f}, {1.164f, 3.953f, 2.326f}, -0.195f, 0},
        {{-5.607f, -4.254f, -0.758f}, {0.985f, 0.767f, 1.978f}, 0.994f, 0},
        {{6.167f, -3.66f, 7.803f}, {1.964f, 3.143f, 1.844f}, 0.561f, 0},
        {{-2.017f, -3.482f, 6.124f}, {1.001f, 2.283f, 1.032f}, 0.333f, 0},
        {{2.291f, -4.256f, -2.621f}, {0.773f, 0.776f, 0.748f}, -0.286f, 0},
        {{-2.193f, -3.869f, -5.547f}, {1.938f, 1.744f, 1.493f}, 0.516f, 0},
        {{-14.0f, 6.5f, 8.0f}, {0.05f, 1.25f, 1.25f}, 0, 80},
        {{-14.0f, 10.5f, -4.0f}, {0.05f, 1.25f, 1.25f}, 0, 80},
        {{14.0f, 8.5f, 0.0f}, {0.05f, 2.5f, 2.5f}, 0, 23},
        {{0.0f, 5.5f, 14.0f}, {2.5f, 2.5f, 0.05f}, 0, 16},
        {{7.0f, 4.5f, -14.0f}, {1.25f, 1.25f, 0.05f}, 0, 80},
        {{-7.0f, 12.5f, -14.0f}, {1.25f, 1.25f, 0.05f}, 0, 80},
    };
    const Vec3f room_centre{0, 9.7f, 0}, room_half{15.75f, 14.25f, 15.75f};
    const Vec3f lamp{0.5f, 10.5f, 0.5f};
    constexpr float kLampIntensity = 400, kLampCutoff = 28, kExposure = 1.3f;

    // Slab test in a box's frame (`which`: its index; the room's is kCount): the distance along d
    // from the model to the face the ray enters (inside the box: leaves) through, and that face's
    // normal in world space, outward (inside: inward, toward the model).
    struct Hit {
        float t;
        Vec3f normal;
    };
    constexpr std::size_t kCount = std::size(kBoxes);
    std::array<float, kCount + 1> cosines{}, sines{}; // of each box's turn; the room's last
    for (std::size_t i = 0; i < kCount; ++i) {
        cosines[i] = std::cos(kBoxes[i].turn);
        sines[i] = std::sin(kBoxes[i].turn);
    }
    cosines[kCount] = 1;
    const auto local = [&](std::size_t i, const Vec3f &v) {
        const float c = cosines[i], s = sines[i];
        return Vec3f{c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]};
    };
    const auto world = [&](std::size_t i, const Vec3f &v) {
        const float c = cosines[i], s = sines[i];
        return Vec3f{c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]};
    };
    const auto trace = [&](const Box &b, std::size_t which, const Vec3f &d,
                           bool inside) -> std::optional<Hit> {
        const Vec3f o = local(which, Vec3f{-b.centre[0], -b.centre[1], -b.centre[2]});
        const Vec3f dl = local(which, d);
        float t0 = -1e30f, t1 = 1e30f;
        int axis0 = 0, axis1 = 0;
        for (int k = 0; k < 3; ++k) {
            const auto i = std::size_t(k);
            if (std::abs(dl[i]) < 1e-12f) {
                if (std::abs(o[i]) > b.half[i]) {
                    return std::nullopt;
                }
                continue;
            }
            float a = (-b.half[i] - o[i]) / dl[i], c = (b.half[i] - o[i]) / dl[i];
            if (a > c) {
                std::swap(a, c);
            }
            if (a > t0) {
                t0 = a;
                axis0 = k;
            }
            if (c < t1) {
                t1 = c;
                axis1 = k;
            }
        }
        if (t0 > t1 || t1 <= 0 || (!inside && t0 <= 0)) {
            return std::nullopt;
        }
        const float t = inside ? t1 : t0;
        const int axis = inside ? axis1 : axis0;
        const auto ai = std::size_t(axis);
        Vec3f n{0, 0, 0};
        // Outward at the entry face; inward (toward the model) at the room's far wall.
        n[ai] = (o[ai] + t * dl[ai] > 0) == inside ? -1.0f : 1.0f;
        return Hit{t, world(which, n)};
    };
    const Box room{room_centre, room_half, 0, 0};
    const auto radiance_along = [&](const Vec3f &d) {
        std::optional<Hit> best = trace(room, kCount, d, true);
        float emission = 0;
        for (std::size_t i = 0; i < kCount; ++i) {
            const auto h = trace(kBoxes[i], i, d, false);
            if (h && (!best || h->t < best->t)) {
                best = h;
                emission = kBoxes[i].emission;
            }
        }
        if (!best) {
            return 0.0f;
        }
        if (emission > 0) {
            return emission;
        }
        const Vec3f p{d[0] * best->t, d[1] * best->t, d[2] * best->t};
        const Vec3f l = sub(lamp, p);
        const float dist = std::sqrt(dotf(l, l));
        const float cosine = std::max(0.0f, dotf(best->normal, l) / dist);
        const float q = dist / kLampCutoff;
        const float window = std::clamp(1 - q * q * q * q, 0.0f, 1.0f);
        return kLampIntensity * cosine / std::max(dist * dist, 0.01f) * window * window / kPi;
    };

    EnvironmentImage image;
    image.width = std::max(2, width);
    image.height = image.width / 2;
    image.rgb.resize(std::size_t(image.width) * std::size_t(image.height) * 3);
    // Two threads, as the prefilter that follows: the tracing is most of a cold neutral start.
    parallel_rows(image.height, 2, [&](int y) {
        for (int x = 0; x < image.width; ++x) {
            float radiance = 0;
            for (int k = 0; k < 4; ++k) {
                radiance += radiance_along(
                    direction_of((float(x) + 0.25f + 0.5f * float(k & 1)) / float(image.width),
                                 (float(y) + 0.25f + 0.5f * float(k >> 1)) / float(image.height)));
            }
            float *out =
                &image.rgb[(std::size_t(y) * std::size_t(image.width) + std::size_t(x)) * 3];
            out[0] = out[1] = out[2] = kExposure * radiance / 4;
        }
    });
    return image;
}

std::array<float, 9> sh_basis(const Vec3f &d) {
    const float x = d[0], y = d[1], z = d[2];
    return {0.282095f,
            0.488603f * y,
            0.488603f * z,
            0.488603f * x,
            1.092548f * x * y,
            1.092548f * y * z,
            0.315392f * (3 * z * z - 1),
            1.092548f * x * z,
            0.546274f * (x * x - y * y)};
}

PrefilteredEnvironment prefilter_environment(const EnvironmentImage &source, int threads) {
    const Chain chain(source);
    PrefilteredEnvironment out;
    for (int level = 0; level < kSpecularLevels; ++level) {
        out.specular.push_back(prefilter_level(chain, level, threads));
    }
    // The irradiance needs no more detail than a small level of the chain holds.
    std::size_t l = 0;
    while (l + 1 < chain.levels.size() && chain.levels[l].width > 128) {
        ++l;
    }
    out.sh = irradiance_sh(chain.levels[l]);
    return out;
}

namespace {

// The specular levels' sizes, which every prefiltered environment has, whatever its source's.
std::size_t packed_floats() {
    std::size_t n = 27;
    for (int level = 0; level < kSpecularLevels; ++level) {
        const int w = std::max(1, kSpecularWidth >> level), h = std::max(1, w / 2);
        n += std::size_t(w) * std::size_t(h) * 3;
    }
    return n;
}

// A prefiltered environment as the disk cache holds it: the harmonics, then each level's texels.
std::vector<float> pack(const PrefilteredEnvironment &env) {
    std::vector<float> out;
    out.reserve(packed_floats());
    for (const Vec3f &c : env.sh) {
        out.insert(out.end(), c.begin(), c.end());
    }
    for (const EnvironmentImage &level : env.specular) {
        out.insert(out.end(), level.rgb.begin(), level.rgb.end());
    }
    return out;
}

PrefilteredEnvironment unpack(const std::vector<float> &values) {
    PrefilteredEnvironment out;
    auto at = values.begin();
    for (Vec3f &c : out.sh) {
        std::copy_n(at, 3, c.begin());
        at += 3;
    }
    for (int level = 0; level < kSpecularLevels; ++level) {
        EnvironmentImage l;
        l.width = std::max(1, kSpecularWidth >> level);
        l.height = std::max(1, l.width / 2);
        const auto n = std::ptrdiff_t(l.width) * l.height * 3;
        l.rgb.assign(at, at + n);
        at += n;
        out.specular.push_back(std::move(l));
    }
    return out;
}

} // namespace

PrefilteredEnvironment prefilter_through_cache(const EnvironmentImage *image,
                                               const std::optional<std::filesystem::path> &dir) {
    return unpack(cached_floats(dir, "environment", environment_key(image), packed_floats(), [&] {
        return pack(prefilter_environment(image ? *image : neutral_environment(), 2));
    }));
}

const std::vector<float> &dfg_table() {
    static const std::vector<float> kTable =
        cached_floats(cache_directory(), "dfg", 0, std::size_t(kDfgSize) * kDfgSize * 2,
                      [] { return make_dfg_table(); });
    return kTable;
}

std::uint64_t environment_key(const EnvironmentImage *image) {
    if (image == nullptr) {
        return 0; // the built-in neutral studio
    }
    // FNV-1a over the size and the texels' bytes.
    std::uint64_t h = 1469598103934665603ull;
    const auto mix = [&](const void *data, std::size_t n) {
        const auto *p = static_cast<const unsigned char *>(data);
        for (std::size_t i = 0; i < n; ++i) {
            h = (h ^ p[i]) * 1099511628211ull;
        }
    };
    mix(&image->width, sizeof image->width);
    mix(&image->height, sizeof image->height);
    mix(image->rgb.data(), image->rgb.size() * sizeof(float));
    return h == 0 ? 1 : h;
}

namespace {

using Prefiltered = std::shared_ptr<const PrefilteredEnvironment>;

// The cache: each environment's prefilter as a future, most recently used last. The built-in
// studio (key 0) stays once made; at most kMaxUserImages user images are kept.
struct EnvironmentCache {
    std::mutex mutex;
    std::vector<std::pair<std::uint64_t, std::shared_future<Prefiltered>>> entries;
};

EnvironmentCache &environment_cache() {
    static EnvironmentCache cache;
    return cache;
}

// The entry for `image`, started on its own thread where there is none yet: one computation per
// environment however many requests ask at once, and a request that stops waiting at its
// deadline leaves it running for the next one. The image is copied into the thread only when it
// is a user's (its shared_ptr keeps it alive).
std::shared_future<Prefiltered>
environment_entry(const std::shared_ptr<const EnvironmentImage> &image) {
    constexpr std::size_t kMaxUserImages = 4;
    EnvironmentCache &cache = environment_cache();
    const std::uint64_t key = environment_key(image.get());
    const std::lock_guard<std::mutex> lock(cache.mutex);
    auto &entries = cache.entries;
    for (std::size_t i = 0; i < entries.size(); ++i) {
        if (entries[i].first == key) {
            auto found = entries[i].second;
            std::rotate(entries.begin() + std::ptrdiff_t(i),
                        entries.begin() + std::ptrdiff_t(i) + 1, entries.end());
            return found;
        }
    }
    std::shared_future<Prefiltered> made =
        std::async(std::launch::async, [image] {
            return Prefiltered(std::make_shared<const PrefilteredEnvironment>(
                prefilter_through_cache(image.get(), cache_directory())));
        }).share();
    entries.emplace_back(key, made);
    // Evict the least recently used finished user image: one still being made is waited on by
    // someone, and dropping the last reference to it here would wait for it under the lock.
    std::size_t users = 0;
    for (const auto &entry : entries) {
        users += entry.first != 0 ? 1 : 0;
    }
    for (std::size_t i = 0; i < entries.size() && users > kMaxUserImages; ++i) {
        if (entries[i].first != 0 &&
            entries[i].second.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
            entries.erase(entries.begin() + std::ptrdiff_t(i));
            break;
        }
    }
    return made;
}

} // namespace

std::shared_ptr<const PrefilteredEnvironment>
cached_environment(const std::shared_ptr<const EnvironmentImage> &image,
                   std::chrono::steady_clock::time_point deadline) {
    const std::shared_future<Prefiltered> entry = environment_entry(image);
    if (entry.wait_until(deadline) != std::future_status::ready) {
        return nullptr;
    }
    return entry.get();
}

} // namespace dot3::detail

namespace dot3 {

void warm_neutral_environment() {
    (void)detail::environment_entry(nullptr);
}

} // namespace dot3
