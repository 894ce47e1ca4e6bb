#pragma once
// The vector and matrix types and helpers of dot3's CPU code, in one place: a float 3-vector
// struct for the bases, float arrays (Vec3f, the scene's own type) for preparing and framing, and
// double-precision column-major 4x4 transforms (Mat4d, glTF's layout) for the node forest and
// animation, with the normal (cofactor) matrix.

#include "dot3/scene.hpp"

#include <array>
#include <cmath>

namespace dot3 {

struct Vec3 {
    float x = 0, y = 0, z = 0;
};

inline Vec3 load3(const float *p) {
    return {p[0], p[1], p[2]};
}
inline Vec3 operator+(Vec3 a, Vec3 b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline Vec3 operator-(Vec3 a, Vec3 b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline Vec3 operator*(float s, Vec3 a) {
    return {s * a.x, s * a.y, s * a.z};
}
inline Vec3 operator-(Vec3 a) {
    return {-a.x, -a.y, -a.z};
}
inline Vec3 &operator+=(Vec3 &a, Vec3 b) {
    a = a + b;
    return a;
}
inline float dot(Vec3 a, Vec3 b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(Vec3 a) {
    return std::sqrt(dot(a, a));
}
inline bool finite(Vec3 a) {
    return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}

} // namespace dot3

namespace dot3::detail {

inline Mat4d identity4d() {
    return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
}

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
inline Mat4d trs(const std::array<double, 3> &t, std::array<double, 4> q,
                 const std::array<double, 3> &s) {
    const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (len > 0) {
        for (auto &c : q)
            c /= len;
    } else {
        q = {0, 0, 0, 1};
    }
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    const double xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z, wx = w * x,
                 wy = w * y, wz = w * z;
    return {s[0] * (1 - 2 * (yy + zz)),
            s[0] * 2 * (xy + wz),
            s[0] * 2 * (xz - wy),
            0,
            s[1] * 2 * (xy - wz),
            s[1] * (1 - 2 * (xx + zz)),
            s[1] * 2 * (yz + wx),
            0,
            s[2] * 2 * (xz + wy),
            s[2] * 2 * (yz - wx),
            s[2] * (1 - 2 * (xx + yy)),
            0,
            t[0],
            t[1],
            t[2],
            1};
}

inline double det3(const Mat4d &m) {
    return m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) +
           m[8] * (m[1] * m[6] - m[5] * m[2]);
}

// Inverse transpose of the upper 3x3 (for normals), up to a positive scale: the cofactor matrix.
inline std::array<double, 9> normal_matrix(const Mat4d &m) {
    const double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6],
                 i = m[10];
    const double s = det3(m) < 0 ? -1 : 1;
    // cofactors, laid out so that n' = C n (row-major 3x3)
    return {s * (e * i - f * h), s * (f * g - d * i), s * (d * h - e * g),
            s * (c * h - b * i), s * (a * i - c * g), s * (b * g - a * h),
            s * (b * f - c * e), s * (c * d - a * f), s * (a * e - b * d)};
}

inline Vec3f sub(Vec3f a, Vec3f b) {
    return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Vec3f crossf(Vec3f a, Vec3f b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline float dotf(Vec3f a, Vec3f b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline Vec3f normalizef(Vec3f a) {
    const float l = std::sqrt(dotf(a, a));
    return l > 0 ? Vec3f{a[0] / l, a[1] / l, a[2] / l} : Vec3f{0, 0, 1};
}

} // namespace dot3::detail
