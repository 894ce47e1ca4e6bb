// Keyframes, node poses and CPU deformation (see animation.hpp).

#include "dot3/animation.hpp"

#include "math.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace dot3 {

namespace {

using detail::inverse_affine;
using detail::multiply;
using detail::trs;
Mat4d identity() {
    return detail::identity4d();
}

Mat4f to_float(const Mat4d &m) {
    Mat4f r;
    for (std::size_t i = 0; i < 16; ++i)
        r[i] = float(m[i]);
    return r;
}

// Key interval of t: k with times[k] <= t < times[k+1], and the fraction u in it.
std::pair<std::size_t, float> interval(const std::vector<float> &times, float t) {
    const auto it = std::upper_bound(times.begin(), times.end(), t);
    const std::size_t k = std::size_t(std::max<std::ptrdiff_t>(it - times.begin() - 1, 0));
    const float dt = times[k + 1] - times[k];
    return {k, dt > 0 ? (t - times[k]) / dt : 0.0f};
}

void normalize4(float *q) {
    const float l = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (l > 0) {
        for (int i = 0; i < 4; ++i)
            q[i] /= l;
    }
}

// The blended matrix of a vertex (skinned) or the one matrix.
Mat4f blended(const Primitive &p, const PrimitivePose &pose, std::size_t v) {
    if (!pose.skinned) {
        return pose.matrices.empty() ? to_float(identity()) : pose.matrices[0];
    }
    Mat4f m{};
    for (int k = 0; k < 4; ++k) {
        const float w = p.weights[v * 4 + std::size_t(k)];
        if (w == 0)
            continue;
        const std::size_t j = std::size_t(p.joints[v * 4 + std::size_t(k)]);
        const Mat4f &jm = pose.matrices[std::min(j, pose.matrices.size() - 1)];
        for (std::size_t i = 0; i < 16; ++i)
            m[i] += w * jm[i];
    }
    return m;
}

std::array<float, 3> morphed(const Primitive &p, const PrimitivePose &pose, std::size_t v,
                             int which) {
    const std::vector<float> &base = which == 0 ? p.positions : p.normals;
    std::array<float, 3> r{base[v * 3], base[v * 3 + 1], base[v * 3 + 2]};
    for (std::size_t t = 0; t < p.targets.size() && t < pose.morph_weights.size(); ++t) {
        const float w = pose.morph_weights[t];
        const std::vector<float> &d = which == 0 ? p.targets[t].positions : p.targets[t].normals;
        if (w == 0 || d.empty())
            continue;
        for (int k = 0; k < 3; ++k)
            r[std::size_t(k)] += w * d[v * 3 + std::size_t(k)];
    }
    return r;
}

} // namespace

std::array<double, 4> slerp(std::array<double, 4> a, std::array<double, 4> b, double u) {
    double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    if (d < 0) {
        for (auto &c : b)
            c = -c;
        d = -d;
    }
    double wa = 1 - u, wb = u;
    if (d < 0.9995) {
        const double theta = std::acos(std::min(d, 1.0));
        const double s = std::sin(theta);
        wa = std::sin((1 - u) * theta) / s;
        wb = std::sin(u * theta) / s;
    }
    std::array<double, 4> r;
    double l = 0;
    for (int i = 0; i < 4; ++i) {
        r[std::size_t(i)] = wa * a[std::size_t(i)] + wb * b[std::size_t(i)];
        l += r[std::size_t(i)] * r[std::size_t(i)];
    }
    l = std::sqrt(l);
    for (auto &c : r)
        c = l > 0 ? c / l : c;
    return r;
}

std::array<float, 3> interpolate_basis_vector(std::array<float, 3> a, std::array<float, 3> b,
                                              float u) {
    std::array<float, 3> r;
    float l2 = 0;
    for (int i = 0; i < 3; ++i) {
        r[std::size_t(i)] = (1 - u) * a[std::size_t(i)] + u * b[std::size_t(i)];
        l2 += r[std::size_t(i)] * r[std::size_t(i)];
    }
    const float la = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    const float lb = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    const float length = (1 - u) * la + u * lb;
    const float l = std::sqrt(l2);
    for (auto &c : r)
        c = l > 0 ? c / l * length : 0.0f;
    return r;
}

void sample(const AnimationSampler &s, float t, bool quaternion, float *out) {
    const std::size_t w = std::size_t(s.width);
    const bool cubic = s.interpolation == AnimationSampler::Interpolation::cubic_spline;
    const std::size_t stride = cubic ? w * 3 : w;
    const std::size_t value_at = cubic ? w : 0; // a cubic key is in-tangent, value, out-tangent
    const std::size_t keys = s.times.size();
    if (keys == 0 || s.values.size() < keys * stride) {
        std::fill_n(out, w, 0.0f);
        return;
    }
    if (keys == 1 || t <= s.times.front() || t >= s.times.back()) {
        const std::size_t k = keys == 1 || t <= s.times.front() ? 0 : keys - 1;
        std::copy_n(&s.values[k * stride + value_at], w, out);
    } else {
        const auto [k, u] = interval(s.times, t);
        const float *a = &s.values[k * stride], *b = &s.values[(k + 1) * stride];
        switch (s.interpolation) {
        case AnimationSampler::Interpolation::step: std::copy_n(a, w, out); break;
        case AnimationSampler::Interpolation::linear:
            if (quaternion && w == 4) {
                const auto q = slerp({a[0], a[1], a[2], a[3]}, {b[0], b[1], b[2], b[3]}, u);
                for (int i = 0; i < 4; ++i)
                    out[i] = float(q[std::size_t(i)]);
            } else {
                for (std::size_t i = 0; i < w; ++i)
                    out[i] = (1 - u) * a[i] + u * b[i];
            }
            break;
        case AnimationSampler::Interpolation::cubic_spline: {
            // Hermite: value_k, out-tangent_k * dt, value_k+1, in-tangent_k+1 * dt (glTF 2.0 App.
            // C).
            const float dt = s.times[k + 1] - s.times[k];
            const float u2 = u * u, u3 = u2 * u;
            const float h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2,
                        h11 = u3 - u2;
            for (std::size_t i = 0; i < w; ++i) {
                out[i] =
                    h00 * a[w + i] + h10 * dt * a[2 * w + i] + h01 * b[w + i] + h11 * dt * b[i];
            }
            break;
        }
        }
    }
    if (quaternion && w == 4) {
        normalize4(out);
    }
}

Pose evaluate_pose(const Rig &rig, int animation, float time) {
    const std::size_t n = rig.nodes.size();
    std::vector<std::array<double, 3>> t(n), s(n);
    std::vector<std::array<double, 4>> r(n);
    for (std::size_t i = 0; i < n; ++i) {
        t[i] = rig.nodes[i].translation;
        r[i] = rig.nodes[i].rotation;
        s[i] = rig.nodes[i].scale;
    }
    Pose pose;
    pose.weights.resize(n);
    std::vector<std::uint8_t> animated(n, 0);
    if (animation >= 0 && std::size_t(animation) < rig.animations.size()) {
        const Animation &a = rig.animations[std::size_t(animation)];
        for (const AnimationChannel &c : a.channels) {
            if (c.node < 0 || std::size_t(c.node) >= n || c.sampler < 0 ||
                std::size_t(c.sampler) >= a.samplers.size()) {
                continue;
            }
            const AnimationSampler &sm = a.samplers[std::size_t(c.sampler)];
            std::vector<float> v(std::size_t(std::max(sm.width, 1)));
            sample(sm, time, c.path == AnimationChannel::Path::rotation, v.data());
            const std::size_t node = std::size_t(c.node);
            switch (c.path) {
            case AnimationChannel::Path::translation:
                if (v.size() == 3)
                    t[node] = {v[0], v[1], v[2]}, animated[node] = 1;
                break;
            case AnimationChannel::Path::rotation:
                if (v.size() == 4)
                    r[node] = {v[0], v[1], v[2], v[3]}, animated[node] = 1;
                break;
            case AnimationChannel::Path::scale:
                if (v.size() == 3)
                    s[node] = {v[0], v[1], v[2]}, animated[node] = 1;
                break;
            case AnimationChannel::Path::weights: pose.weights[node] = v; break;
            }
        }
    }
    // World matrices, parents first: resolve each node's chain iteratively (the loader checked
    // that chains end).
    pose.world.assign(n, identity());
    std::vector<std::uint8_t> done(n, 0);
    std::vector<std::size_t> chain;
    for (std::size_t i = 0; i < n; ++i) {
        chain.clear();
        for (std::size_t c = i; !done[c];) {
            chain.push_back(c);
            const int p = rig.nodes[c].parent;
            if (p < 0)
                break;
            c = std::size_t(p);
        }
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
            const std::size_t c = *it;
            const Node &node = rig.nodes[c];
            // A node given by a matrix cannot be animated (glTF); an animated one uses its TRS.
            const Mat4d local = node.matrix && !animated[c] ? *node.matrix : trs(t[c], r[c], s[c]);
            pose.world[c] =
                node.parent >= 0 ? multiply(pose.world[std::size_t(node.parent)], local) : local;
            done[c] = 1;
        }
    }
    return pose;
}

PrimitivePose primitive_pose(const Rig &rig, const Pose &pose, const Pose &rest,
                             const Primitive &p) {
    PrimitivePose out;
    if (p.skin >= 0 && std::size_t(p.skin) < rig.skins.size() && !p.joints.empty()) {
        const Skin &skin = rig.skins[std::size_t(p.skin)];
        out.skinned = true;
        out.matrices.reserve(skin.joints.size());
        for (std::size_t j = 0; j < skin.joints.size(); ++j) {
            out.matrices.push_back(to_float(
                multiply(pose.world[std::size_t(skin.joints[j])], skin.inverse_bind_matrices[j])));
        }
    } else if (p.node >= 0 && std::size_t(p.node) < pose.world.size()) {
        out.matrices.push_back(to_float(multiply(pose.world[std::size_t(p.node)],
                                                 inverse_affine(rest.world[std::size_t(p.node)]))));
    } else {
        out.matrices.push_back(to_float(identity()));
    }
    out.morph_weights = p.morph_weights;
    if (p.node >= 0 && std::size_t(p.node) < pose.weights.size() &&
        !pose.weights[std::size_t(p.node)].empty()) {
        const auto &w = pose.weights[std::size_t(p.node)];
        for (std::size_t i = 0; i < out.morph_weights.size() && i < w.size(); ++i) {
            out.morph_weights[i] = w[i];
        }
    }
    return out;
}

namespace {
// Position v through the blended matrix m, after the morph targets.
void deform_position(const Primitive &p, const PrimitivePose &pose, std::size_t v, const Mat4f &m,
                     float *out) {
    const auto q = morphed(p, pose, v, 0);
    for (std::size_t k = 0; k < 3; ++k) {
        out[k] = m[k] * q[0] + m[4 + k] * q[1] + m[8 + k] * q[2] + m[12 + k];
    }
}
} // namespace

void deform_positions(const Primitive &p, const PrimitivePose &pose, std::vector<float> &out) {
    const std::size_t n = p.vertex_count();
    out.resize(n * 3);
    for (std::size_t v = 0; v < n; ++v) {
        deform_position(p, pose, v, blended(p, pose, v), &out[v * 3]);
    }
}

Primitive deform(const Primitive &p, const PrimitivePose &pose) {
    Primitive out = p;
    out.joints.clear();
    out.weights.clear();
    out.targets.clear();
    out.morph_weights.clear();
    out.skin = -1;
    const std::size_t n = p.vertex_count();
    for (std::size_t v = 0; v < n; ++v) {
        const Mat4f m = blended(p, pose, v); // once a vertex: position, normal and tangent
        deform_position(p, pose, v, m, &out.positions[v * 3]);
        const std::array<float, 3> c0{m[0], m[1], m[2]}, c1{m[4], m[5], m[6]},
            c2{m[8], m[9], m[10]};
        const auto crossv = [](std::array<float, 3> a, std::array<float, 3> b) {
            return std::array<float, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                                        a[0] * b[1] - a[1] * b[0]};
        };
        const auto apply = [](const std::array<float, 3> &x, const std::array<float, 3> &y,
                              const std::array<float, 3> &z, const std::array<float, 3> &d) {
            return std::array<float, 3>{x[0] * d[0] + y[0] * d[1] + z[0] * d[2],
                                        x[1] * d[0] + y[1] * d[1] + z[1] * d[2],
                                        x[2] * d[0] + y[2] * d[1] + z[2] * d[2]};
        };
        const auto unit = [](std::array<float, 3> a) {
            const float l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
            return l > 0 ? std::array<float, 3>{a[0] / l, a[1] / l, a[2] / l} : a;
        };
        // Cofactor columns: cross(c1, c2), cross(c2, c0), cross(c0, c1) = det * inverse transpose;
        // in float from the blended float matrix, not math.hpp's double cofactors(), whose other
        // rounding would move every recomputed frame.
        const auto k0 = crossv(c1, c2), k1 = crossv(c2, c0), k2 = crossv(c0, c1);
        const float det = c0[0] * k0[0] + c0[1] * k0[1] + c0[2] * k0[2];
        const float sign = det < 0 ? -1.0f : 1.0f;
        if (!p.normals.empty()) {
            auto nv = unit(apply(k0, k1, k2, morphed(p, pose, v, 1)));
            for (int k = 0; k < 3; ++k)
                out.normals[v * 3 + std::size_t(k)] = sign * nv[std::size_t(k)];
        }
        if (!p.tangents.empty()) {
            std::array<float, 3> t{p.tangents[v * 4], p.tangents[v * 4 + 1], p.tangents[v * 4 + 2]};
            for (std::size_t ti = 0; ti < p.targets.size() && ti < pose.morph_weights.size();
                 ++ti) {
                if (p.targets[ti].tangents.empty())
                    continue;
                for (int k = 0; k < 3; ++k)
                    t[std::size_t(k)] +=
                        pose.morph_weights[ti] * p.targets[ti].tangents[v * 3 + std::size_t(k)];
            }
            const auto tv = unit(apply(c0, c1, c2, t));
            for (int k = 0; k < 3; ++k)
                out.tangents[v * 4 + std::size_t(k)] = tv[std::size_t(k)];
        }
    }
    return out;
}

Result<int> find_animation(const Rig &rig, std::string_view choice) {
    if (!choice.empty() &&
        std::all_of(choice.begin(), choice.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        const std::size_t i = choice.size() > 6 ? rig.animations.size()
                                                : std::size_t(std::stoul(std::string(choice)));
        if (i < rig.animations.size()) {
            return int(i);
        }
    }
    for (std::size_t i = 0; i < rig.animations.size(); ++i) {
        if (rig.animations[i].name == choice) {
            return int(i);
        }
    }
    std::string names;
    for (std::size_t i = 0; i < rig.animations.size() && i < 16; ++i) {
        names += (i ? ", " : "") + std::to_string(i) +
                 (rig.animations[i].name.empty() ? "" : " (\"" + rig.animations[i].name + "\")");
    }
    return Error{ErrorCode::invalid_argument,
                 "animation '" + std::string(choice) + "' is not in the asset" +
                     (names.empty() ? " (it has none)" : "; it has " + names)};
}

std::vector<float> frame_times(const Animation &a, int frames) {
    std::vector<float> t;
    t.reserve(std::size_t(std::max(frames, 0)));
    for (int i = 0; i < frames; ++i) {
        t.push_back(frames == 1 ? a.start
                                : a.start + (a.end - a.start) * float(i) / float(frames - 1));
    }
    return t;
}

} // namespace dot3
