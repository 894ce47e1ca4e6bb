#pragma once
// Double-precision 4x4 transforms of the node forest (column-major, as glTF): shared by the glTF
// loader and the animation code.

#include "dot3/scene.hpp"

#include <cmath>

namespace dot3::detail {

inline Mat4d identity4d() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

inline Mat4d multiply(const Mat4d &a, const Mat4d &b) {
    Mat4d r{};
    for (std::size_t c = 0; c < 4; ++c) {
        for (std::size_t row = 0; row < 4; ++row) {
            double s = 0;
            for (std::size_t k = 0; k < 4; ++k) {
                s += a[k * 4 + row] * b[c * 4 + k];
            }
            r[c * 4 + row] = s;
        }
    }
    return r;
}

/// T * R * S from a translation, a quaternion (x, y, z, w; normalized here, identity if zero) and
/// a scale, as glTF composes a node's TRS.
inline Mat4d trs(const std::array<double, 3> &t, std::array<double, 4> q, const std::array<double, 3> &s) {
    const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (len > 0) {
        for (auto &c : q) c /= len;
    } else {
        q = {0, 0, 0, 1};
    }
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    const double xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
    return {s[0] * (1 - 2 * (yy + zz)), s[0] * 2 * (xy + wz), s[0] * 2 * (xz - wy), 0,
            s[1] * 2 * (xy - wz), s[1] * (1 - 2 * (xx + zz)), s[1] * 2 * (yz + wx), 0,
            s[2] * 2 * (xz + wy), s[2] * 2 * (yz - wx), s[2] * (1 - 2 * (xx + yy)), 0,
            t[0], t[1], t[2], 1};
}

} // namespace dot3::detail
