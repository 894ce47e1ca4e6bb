#pragma once
// Image comparison metrics for `dot3 diff`: RMSE, SSIM and a FLIP-style perceptual error, each
// with a per-pixel map. Pure CPU; docs/diff-metrics.md says what each computes and why.

#include "dot3/image.hpp"

#include <vector>

namespace dot3 {

/// A metric's answer: the image-wide value and one value a pixel (rows top to bottom).
struct ComparisonMap {
    double value = 0;       ///< rmse: 8-bit levels; ssim: the mean SSIM; flip: the mean error
    std::vector<float> map; ///< rmse: per-pixel largest channel difference / 255; ssim: local
                            ///< SSIM (-1..1); flip: the per-pixel error (0..1)
};

/// Root mean square difference over every channel (RGBA) in 8-bit levels; map as above.
/// Precondition (asserted by the caller): same size.
ComparisonMap compare_rmse(const Image &a, const Image &b);

/// SSIM (Wang, Bovik, Sheikh, Simoncelli 2004, "Image Quality Assessment: From Error Visibility
/// to Structural Similarity", eq. 13 with C1 = (0.01 * 255)^2, C2 = (0.03 * 255)^2) on luma
/// Y = 0.299 R + 0.587 G + 0.114 B of the 8-bit values after compositing over black (R * alpha),
/// with the paper's 11 x 11 Gaussian window, sigma 1.5, normalized; the image's edge pixels are
/// repeated outward so that every pixel has a window. value: the mean over all pixels.
/// Precondition: same size.
ComparisonMap compare_ssim(const Image &a, const Image &b);

/// A FLIP-style error (Andersson, Nilsson, Akenine-Moller, Oskarsson, Astrom, Fairchild 2020,
/// "FLIP: A Difference Evaluator for Alternating Images"), LDR, at `pixels_per_degree` (67: a
/// 0.7 m wide 4K monitor seen from 0.7 m): the colour pipeline (sRGB to YyCxCz, the three
/// contrast sensitivity filters as sums of Gaussians, CIELAB, Hunt adjustment, HyAB distance,
/// the paper's redistribution with qc 0.7, pc 0.4, pt 0.95) and the feature pipeline (edges and
/// points from first and second Gaussian derivatives of the luminance, qf 0.5), combined as
/// dE_c ^ (1 - dE_f). Images composited over black first, as compare_ssim. Precondition: same
/// size.
ComparisonMap compare_flip(const Image &a, const Image &b, double pixels_per_degree = 67.0);

/// A heat map of `map` (width * height values): black at 0 through red to yellow at `full`.
Image heat_map(const std::vector<float> &map, int width, int height, float full);

} // namespace dot3
