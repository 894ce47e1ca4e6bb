#include "meshes.hpp"

#include <cmath>

namespace dot3::test {

namespace {
constexpr float kPi = 3.14159265358979f;

void grid_indices(TestMesh &m, int cols, int rows) {
    // (cols+1) x (rows+1) vertices, row-major; CCW seen from the outside/front.
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            const std::uint32_t a = std::uint32_t(r * (cols + 1) + c), b = a + 1;
            const std::uint32_t d = a + std::uint32_t(cols + 1), e = d + 1;
            m.indices.insert(m.indices.end(), {a, d, b, b, d, e});
        }
    }
}
} // namespace

TestMesh plane(int n, const std::function<void(float, float, float &, float &)> &uv) {
    TestMesh m;
    for (int r = 0; r <= n; ++r) {
        for (int c = 0; c <= n; ++c) {
            const float x = -1 + 2.0f * c / n, y = 1 - 2.0f * r / n;
            m.positions.insert(m.positions.end(), {x, y, 0});
            m.normals.insert(m.normals.end(), {0, 0, 1});
            float u = (x + 1) / 2, v = (1 - y) / 2;
            if (uv) {
                uv(x, y, u, v);
            }
            m.uvs.insert(m.uvs.end(), {u, v});
        }
    }
    // Row r+1 is below row r: a(r,c), d(r+1,c), b(r,c+1) is CCW seen from +Z.
    grid_indices(m, n, n);
    return m;
}

TestMesh cylinder(int segments, int rings) {
    TestMesh m;
    for (int r = 0; r <= rings; ++r) {
        const float y = 1 - 2.0f * r / rings;
        for (int s = 0; s <= segments; ++s) {
            // u grows with the angle; angle 0 at +Z, turning toward +X, so that with v down the
            // height, the mapping is unmirrored seen from outside.
            const float a = 2 * kPi * s / segments;
            const float x = std::sin(a), z = std::cos(a);
            m.positions.insert(m.positions.end(), {x, y, z});
            m.normals.insert(m.normals.end(), {x, 0, z});
            m.uvs.insert(m.uvs.end(), {float(s) / segments, float(r) / rings});
        }
    }
    grid_indices(m, segments, rings);
    return m;
}

TestMesh sphere(int segments, int rings, float radius) {
    TestMesh m;
    for (int r = 0; r <= rings; ++r) {
        const float phi = kPi * r / rings; // 0 at the top
        for (int s = 0; s <= segments; ++s) {
            const float a = 2 * kPi * s / segments;
            const float x = std::sin(phi) * std::sin(a), y = std::cos(phi),
                        z = std::sin(phi) * std::cos(a);
            m.positions.insert(m.positions.end(), {radius * x, radius * y, radius * z});
            m.normals.insert(m.normals.end(), {x, y, z});
            m.uvs.insert(m.uvs.end(), {float(s) / segments, float(r) / rings});
        }
    }
    grid_indices(m, segments, rings);
    return m;
}

TestMesh torus(int segments, int sides, float major, float minor) {
    TestMesh m;
    for (int r = 0; r <= sides; ++r) {
        const float b = -2 * kPi * r / sides; // v grows downward on the outside
        for (int s = 0; s <= segments; ++s) {
            const float a = 2 * kPi * s / segments;
            const float nx = std::cos(b) * std::sin(a), ny = std::sin(b),
                        nz = std::cos(b) * std::cos(a);
            const float cx = major * std::sin(a), cz = major * std::cos(a);
            m.positions.insert(m.positions.end(), {cx + minor * nx, minor * ny, cz + minor * nz});
            m.normals.insert(m.normals.end(), {nx, ny, nz});
            m.uvs.insert(m.uvs.end(), {float(s) / segments, float(r) / sides});
        }
    }
    grid_indices(m, segments, sides);
    return m;
}

void transform(TestMesh &m, float ax, float ay, float az, float angle, float sx, float sy,
               float sz) {
    const float len = std::sqrt(ax * ax + ay * ay + az * az);
    ax /= len, ay /= len, az /= len;
    const float c = std::cos(angle), s = std::sin(angle), t = 1 - c;
    const float rot[3][3] = {{t * ax * ax + c, t * ax * ay - s * az, t * ax * az + s * ay},
                             {t * ax * ay + s * az, t * ay * ay + c, t * ay * az - s * ax},
                             {t * ax * az - s * ay, t * ay * az + s * ax, t * az * az + c}};
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        float *p = &m.positions[v * 3];
        float q[3] = {p[0] * sx, p[1] * sy, p[2] * sz};
        for (int i = 0; i < 3; ++i) {
            p[i] = rot[i][0] * q[0] + rot[i][1] * q[1] + rot[i][2] * q[2];
        }
        // Normals transform by the inverse transpose: divide by the scale, rotate, normalize.
        float *n = &m.normals[v * 3];
        float k[3] = {n[0] / sx, n[1] / sy, n[2] / sz};
        float out[3];
        for (int i = 0; i < 3; ++i) {
            out[i] = rot[i][0] * k[0] + rot[i][1] * k[1] + rot[i][2] * k[2];
        }
        const float l = std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
        for (int i = 0; i < 3; ++i) {
            n[i] = out[i] / l;
        }
    }
}

} // namespace dot3::test
