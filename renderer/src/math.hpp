#pragma once
// The vector and matrix types and helpers of dot3's CPU code, in one place: a float 3-vector
// struct for the bases, float arrays (Vec3f, the scene's own type) for preparing and framing, and
// double-precision column-major 4x4 transforms (Mat4d, glTF's layout) for the node forest and
// animation, with the cofactor matrix (for normals, and the affine inverse) and the products of
// points and directions with a transform.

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

/// a * b, column-major 4x4 (Mat4d, or the float camera matrices of prepare/).
template <class T>
std::array<T, 16> multiply(const std::array<T, 16> &a, const std::array<T, 16> &b) {
    std::array<T, 16> r{};
    for (std::size_t c = 0; c < 4; ++c) {
        for (std::size_t row = 0; row < 4; ++row) {
            T s = 0;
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

/// The cofactor matrix C of the upper 3x3, row-major, laid out so that n' = C n: det3(m) times
/// its inverse transpose.
inline std::array<double, 9> cofactors(const Mat4d &m) {
    const double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6],
                 i = m[10];
    return {e * i - f * h, f * g - d * i, d * h - e * g, c * h - b * i, a * i - c * g,
            b * g - a * h, b * f - c * e, c * d - a * f, a * e - b * d};
}

/// Inverse transpose of the upper 3x3 (for normals), up to a positive scale: the cofactor matrix,
/// negated where the matrix mirrors.
inline std::array<double, 9> normal_matrix(const Mat4d &m) {
    const double s = det3(m) < 0 ? -1 : 1;
    std::array<double, 9> c = cofactors(m);
    for (double &x : c) {
        x = s * x;
    }
    return c;
}

/// Inverse of an affine matrix (linear part inverted through its cofactors, translation
/// carried); identity if singular.
inline Mat4d inverse_affine(const Mat4d &m) {
    const double det = det3(m);
    if (!(std::fabs(det) > 1e-30)) {
        return identity4d();
    }
    const double r = 1 / det;
    const std::array<double, 9> c = cofactors(m);
    // The inverse is C transposed over det: row-major entries, stored column-major.
    const double i00 = c[0] * r, i01 = c[3] * r, i02 = c[6] * r;
    const double i10 = c[1] * r, i11 = c[4] * r, i12 = c[7] * r;
    const double i20 = c[2] * r, i21 = c[5] * r, i22 = c[8] * r;
    const double tx = m[12], ty = m[13], tz = m[14];
    return {i00,
            i10,
            i20,
            0,
            i01,
            i11,
            i21,
            0,
            i02,
            i12,
            i22,
            0,
            -(i00 * tx + i01 * ty + i02 * tz),
            -(i10 * tx + i11 * ty + i12 * tz),
            -(i20 * tx + i21 * ty + i22 * tz),
            1};
}

/// The point (x, y, z) through m.
inline std::array<double, 3> transform_point(const Mat4d &m, double x, double y, double z) {
    return {m[0] * x + m[4] * y + m[8] * z + m[12], m[1] * x + m[5] * y + m[9] * z + m[13],
            m[2] * x + m[6] * y + m[10] * z + m[14]};
}

/// The direction (x, y, z) through m's linear part.
inline std::array<double, 3> transform_vector(const Mat4d &m, double x, double y, double z) {
    return {m[0] * x + m[4] * y + m[8] * z, m[1] * x + m[5] * y + m[9] * z,
            m[2] * x + m[6] * y + m[10] * z};
}

/// (x, y, z) through a row-major 3x3 (a normal_matrix).
inline std::array<double, 3> transform_vector(const std::array<double, 9> &c, double x, double y,
                                              double z) {
    return {c[0] * x + c[1] * y + c[2] * z, c[3] * x + c[4] * y + c[5] * z,
            c[6] * x + c[7] * y + c[8] * z};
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
