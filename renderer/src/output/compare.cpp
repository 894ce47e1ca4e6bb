// Image comparison metrics (dot3/compare.hpp): RMSE, SSIM (Wang et al. 2004) and a FLIP-style
// error written from Andersson et al. 2020. Every filter is separable and repeats the image's
// edge pixels outward.

#include "dot3/compare.hpp"

#include "srgb.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace dot3 {

namespace {

/// One float a pixel.
struct Plane {
    int width = 0, height = 0;
    std::vector<float> v;
    Plane(int w, int h) : width(w), height(h), v(std::size_t(w) * h, 0.0f) {}
    float &at(int x, int y) { return v[std::size_t(y) * width + x]; }
    float at(int x, int y) const { return v[std::size_t(y) * width + x]; }
};

// Convolves with `kx` along x, then `ky` along y (odd lengths, centred), edges repeated.
Plane convolve(const Plane &in, const std::vector<float> &kx, const std::vector<float> &ky) {
    Plane tmp(in.width, in.height), out(in.width, in.height);
    const int rx = int(kx.size() / 2), ry = int(ky.size() / 2);
    for (int y = 0; y < in.height; ++y) {
        for (int x = 0; x < in.width; ++x) {
            float s = 0;
            for (int i = -rx; i <= rx; ++i) {
                s += kx[std::size_t(i + rx)] * in.at(std::clamp(x + i, 0, in.width - 1), y);
            }
            tmp.at(x, y) = s;
        }
    }
    for (int y = 0; y < in.height; ++y) {
        for (int x = 0; x < in.width; ++x) {
            float s = 0;
            for (int i = -ry; i <= ry; ++i) {
                s += ky[std::size_t(i + ry)] * tmp.at(x, std::clamp(y + i, 0, in.height - 1));
            }
            out.at(x, y) = s;
        }
    }
    return out;
}

Plane product(const Plane &a, const Plane &b) {
    Plane out(a.width, a.height);
    for (std::size_t i = 0; i < out.v.size(); ++i) {
        out.v[i] = a.v[i] * b.v[i];
    }
    return out;
}

// The straight 8-bit colour composited over black, channel c of pixel p, 0..255.
float over_black(const Image &image, std::size_t p, int c) {
    const std::uint8_t *t = image.rgba.data() + p * 4;
    return float(t[c]) * float(t[3]) / 255.0f;
}

std::vector<float> gaussian(float sigma, int radius) {
    std::vector<float> k(std::size_t(2 * radius + 1));
    float sum = 0;
    for (int i = -radius; i <= radius; ++i) {
        sum += k[std::size_t(i + radius)] = std::exp(-float(i * i) / (2 * sigma * sigma));
    }
    for (float &w : k) {
        w /= sum;
    }
    return k;
}

// --- FLIP (Andersson et al. 2020) ------------------------------------------------------------

using Vec3 = std::array<float, 3>;

// D65 white in XYZ, sRGB's.
constexpr Vec3 kWhite = {0.950428545f, 1.0f, 1.088900371f};

Vec3 linear_rgb_to_xyz(const Vec3 &c) {
    return {0.4124564f * c[0] + 0.3575761f * c[1] + 0.1804375f * c[2],
            0.2126729f * c[0] + 0.7151522f * c[1] + 0.0721750f * c[2],
            0.0193339f * c[0] + 0.1191920f * c[1] + 0.9503041f * c[2]};
}

Vec3 xyz_to_linear_rgb(const Vec3 &c) {
    return {3.2404542f * c[0] - 1.5371385f * c[1] - 0.4985314f * c[2],
            -0.9692660f * c[0] + 1.8760108f * c[1] + 0.0415560f * c[2],
            0.0556434f * c[0] - 0.2040259f * c[1] + 1.0572252f * c[2]};
}

// YyCxCz: CIELAB without its cube root (the paper's linearized opponent space).
Vec3 xyz_to_ycxcz(const Vec3 &c) {
    const float y = c[1] / kWhite[1];
    return {116 * y - 16, 500 * (c[0] / kWhite[0] - y), 200 * (y - c[2] / kWhite[2])};
}

Vec3 ycxcz_to_xyz(const Vec3 &c) {
    const float y = (c[0] + 16) / 116;
    return {(c[1] / 500 + y) * kWhite[0], y * kWhite[1], (y - c[2] / 200) * kWhite[2]};
}

Vec3 xyz_to_lab(const Vec3 &c) {
    const auto f = [](float t) {
        constexpr float kD = 6.0f / 29.0f;
        return t > kD * kD * kD ? std::cbrt(t) : t / (3 * kD * kD) + 4.0f / 29.0f;
    };
    const float fx = f(c[0] / kWhite[0]), fy = f(c[1] / kWhite[1]), fz = f(c[2] / kWhite[2]);
    return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
}

// Hunt adjustment (the paper's eq. 4): chroma scaled with lightness.
Vec3 hunt(const Vec3 &lab) {
    return {lab[0], 0.01f * lab[0] * lab[1], 0.01f * lab[0] * lab[2]};
}

// HyAB distance (Abasi et al. 2020): city block in L, Euclidean in a, b.
float hyab(const Vec3 &a, const Vec3 &b) {
    return std::abs(a[0] - b[0]) + std::hypot(a[1] - b[1], a[2] - b[2]);
}

// One contrast sensitivity filter as the paper's sum of two Gaussians in the spatial domain,
// S(x) = sum_i a_i sqrt(pi / b_i) exp(-pi^2 x^2 / b_i), x in degrees, normalized to sum 1.
std::vector<float> csf_kernel(float a1, float b1, float a2, float b2, double ppd, int radius) {
    const float pi = std::numbers::pi_v<float>;
    std::vector<float> k(std::size_t(2 * radius + 1));
    float sum = 0;
    for (int i = -radius; i <= radius; ++i) {
        const float x = float(i / ppd), x2 = x * x;
        const float v = a1 * std::sqrt(pi / b1) * std::exp(-pi * pi * x2 / b1) +
                        a2 * std::sqrt(pi / b2) * std::exp(-pi * pi * x2 / b2);
        sum += k[std::size_t(i + radius)] = v;
    }
    for (float &w : k) {
        w /= sum;
    }
    return k;
}

// The feature detectors' kernels (the paper's section 4.2): first and second derivatives of a
// Gaussian with sigma 0.5 * 0.082 degrees; the first's positive weights sum to 1 (negative to
// -1), the second is made zero-sum, then scaled likewise.
struct FeatureKernels {
    std::vector<float> g, dg, ddg;
};

FeatureKernels feature_kernels(double ppd) {
    const float sigma = float(0.5 * 0.082 * ppd);
    const int radius = int(std::ceil(3 * sigma));
    FeatureKernels k;
    k.g = gaussian(sigma, radius);
    for (int i = -radius; i <= radius; ++i) {
        const float x = float(i), g = k.g[std::size_t(i + radius)];
        k.dg.push_back(-x * g);
        k.ddg.push_back((x * x / (sigma * sigma) - 1) * g);
    }
    float mean = 0;
    for (float w : k.ddg) {
        mean += w / float(k.ddg.size());
    }
    for (float &w : k.ddg) {
        w -= mean;
    }
    for (auto *kernel : {&k.dg, &k.ddg}) {
        float pos = 0;
        for (float w : *kernel) {
            pos += std::max(w, 0.0f);
        }
        for (float &w : *kernel) {
            w /= pos;
        }
    }
    return k;
}

// Edge and point strengths of a luminance plane: |(dG_x, dG_y) * Y| and |(ddG_x, ddG_y) * Y|.
std::pair<Plane, Plane> features(const Plane &y, const FeatureKernels &k) {
    const Plane ex = convolve(y, k.dg, k.g), ey = convolve(y, k.g, k.dg);
    const Plane px = convolve(y, k.ddg, k.g), py = convolve(y, k.g, k.ddg);
    Plane edges(y.width, y.height), points(y.width, y.height);
    for (std::size_t i = 0; i < y.v.size(); ++i) {
        edges.v[i] = std::hypot(ex.v[i], ey.v[i]);
        points.v[i] = std::hypot(px.v[i], py.v[i]);
    }
    return {edges, points};
}

// An image's three YyCxCz planes, CSF-filtered, back in CIELAB with the Hunt adjustment; and
// its normalized luminance (Yy + 16) / 116 for the feature pipeline.
struct FlipInput {
    std::vector<Vec3> lab;
    Plane luminance;
};

FlipInput flip_input(const Image &image, double ppd) {
    const int w = image.width, h = image.height;
    std::array<Plane, 3> opp{Plane(w, h), Plane(w, h), Plane(w, h)};
    FlipInput in{{}, Plane(w, h)};
    const std::size_t pixels = std::size_t(w) * h;
    for (std::size_t p = 0; p < pixels; ++p) {
        Vec3 rgb;
        for (int c = 0; c < 3; ++c) {
            rgb[std::size_t(c)] = detail::srgb_to_linear(over_black(image, p, c) / 255.0f);
        }
        const Vec3 o = xyz_to_ycxcz(linear_rgb_to_xyz(rgb));
        for (std::size_t c = 0; c < 3; ++c) {
            opp[c].v[p] = o[c];
        }
        in.luminance.v[p] = (o[0] + 16) / 116;
    }
    // The paper's CSF parameters: achromatic, red-green, blue-yellow (a1, b1, a2, b2).
    constexpr float kCsf[3][4] = {
        {1, 0.0047f, 0, 1e-5f}, {1, 0.0053f, 0, 1e-5f}, {34.1f, 0.04f, 13.5f, 0.025f}};
    const float pi = std::numbers::pi_v<float>;
    const int radius = int(std::ceil(3 * std::sqrt(0.04f / (2 * pi * pi)) * float(ppd)));
    for (std::size_t c = 0; c < 3; ++c) {
        const auto k = csf_kernel(kCsf[c][0], kCsf[c][1], kCsf[c][2], kCsf[c][3], ppd, radius);
        opp[c] = convolve(opp[c], k, k);
    }
    in.lab.resize(pixels);
    for (std::size_t p = 0; p < pixels; ++p) {
        Vec3 rgb = xyz_to_linear_rgb(ycxcz_to_xyz({opp[0].v[p], opp[1].v[p], opp[2].v[p]}));
        for (float &v : rgb) {
            v = std::clamp(v, 0.0f, 1.0f);
        }
        in.lab[p] = hunt(xyz_to_lab(linear_rgb_to_xyz(rgb)));
    }
    return in;
}

} // namespace

ComparisonMap compare_rmse(const Image &a, const Image &b) {
    ComparisonMap out;
    const std::size_t pixels = std::size_t(a.width) * a.height;
    out.map.resize(pixels);
    double sum = 0;
    for (std::size_t p = 0; p < pixels; ++p) {
        int largest = 0;
        for (std::size_t c = 0; c < 4; ++c) {
            const int d = std::abs(int(a.rgba[p * 4 + c]) - int(b.rgba[p * 4 + c]));
            sum += double(d) * d;
            largest = std::max(largest, d);
        }
        out.map[p] = float(largest) / 255.0f;
    }
    out.value = pixels == 0 ? 0 : std::sqrt(sum / double(pixels * 4));
    return out;
}

ComparisonMap compare_ssim(const Image &a, const Image &b) {
    const int w = a.width, h = a.height;
    Plane x(w, h), y(w, h);
    const std::size_t pixels = std::size_t(w) * h;
    for (std::size_t p = 0; p < pixels; ++p) {
        const auto luma = [p](const Image &image) {
            return 0.299f * over_black(image, p, 0) + 0.587f * over_black(image, p, 1) +
                   0.114f * over_black(image, p, 2);
        };
        x.v[p] = luma(a);
        y.v[p] = luma(b);
    }
    const auto k = gaussian(1.5f, 5);
    const Plane mx = convolve(x, k, k), my = convolve(y, k, k);
    const Plane xx = convolve(product(x, x), k, k), yy = convolve(product(y, y), k, k),
                xy = convolve(product(x, y), k, k);
    constexpr double kC1 = (0.01 * 255) * (0.01 * 255), kC2 = (0.03 * 255) * (0.03 * 255);
    ComparisonMap out;
    out.map.resize(pixels);
    double sum = 0;
    for (std::size_t p = 0; p < pixels; ++p) {
        const double ux = mx.v[p], uy = my.v[p];
        const double vx = std::max(0.0, xx.v[p] - ux * ux), vy = std::max(0.0, yy.v[p] - uy * uy);
        const double cxy = xy.v[p] - ux * uy;
        const double s =
            ((2 * ux * uy + kC1) * (2 * cxy + kC2)) / ((ux * ux + uy * uy + kC1) * (vx + vy + kC2));
        out.map[p] = float(s);
        sum += s;
    }
    out.value = pixels == 0 ? 1 : sum / double(pixels);
    return out;
}

ComparisonMap compare_flip(const Image &a, const Image &b, double ppd) {
    const FlipInput ra = flip_input(a, ppd), rb = flip_input(b, ppd);
    const FeatureKernels k = feature_kernels(ppd);
    const auto [edges_a, points_a] = features(ra.luminance, k);
    const auto [edges_b, points_b] = features(rb.luminance, k);
    // The paper's colour normalization: the HyAB distance between Hunt-adjusted green and blue,
    // both raised to qc, is the largest colour difference.
    constexpr float kQc = 0.7f, kPc = 0.4f, kPt = 0.95f, kQf = 0.5f;
    const Vec3 green = hunt(xyz_to_lab(linear_rgb_to_xyz({0, 1, 0})));
    const Vec3 blue = hunt(xyz_to_lab(linear_rgb_to_xyz({0, 0, 1})));
    const float cmax = std::pow(hyab(green, blue), kQc);
    ComparisonMap out;
    out.map.resize(ra.lab.size());
    double sum = 0;
    for (std::size_t p = 0; p < ra.lab.size(); ++p) {
        const float e = std::pow(hyab(ra.lab[p], rb.lab[p]), kQc);
        const float colour = e < kPc * cmax
                                 ? kPt / (kPc * cmax) * e
                                 : kPt + (e - kPc * cmax) / (cmax - kPc * cmax) * (1 - kPt);
        const float feature = std::pow(std::max(std::abs(edges_a.v[p] - edges_b.v[p]),
                                                std::abs(points_a.v[p] - points_b.v[p])) /
                                           std::numbers::sqrt2_v<float>,
                                       kQf);
        // pow(0, 0) is 1: a pixel with no colour difference has no error, whatever its features.
        const float flip = colour == 0 ? 0 : std::pow(colour, 1 - std::min(feature, 1.0f));
        out.map[p] = flip;
        sum += flip;
    }
    out.value = out.map.empty() ? 0 : sum / double(out.map.size());
    return out;
}

Image heat_map(const std::vector<float> &map, int width, int height, float full) {
    Image heat;
    heat.width = width;
    heat.height = height;
    heat.rgba.resize(map.size() * 4);
    for (std::size_t p = 0; p < map.size(); ++p) {
        const float t = std::clamp(map[p] / full, 0.0f, 1.0f);
        heat.rgba[p * 4] = std::uint8_t(std::min(255.0f, t * 2 * 255));
        heat.rgba[p * 4 + 1] = std::uint8_t(std::max(0.0f, t * 2 - 1) * 255);
        heat.rgba[p * 4 + 2] = 0;
        heat.rgba[p * 4 + 3] = 255;
    }
    return heat;
}

} // namespace dot3
