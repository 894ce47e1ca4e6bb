#pragma once
// Animation on the CPU: keyframe sampling (LINEAR with quaternion slerp, STEP, CUBICSPLINE), the
// node forest at a time t, each primitive's bone matrices and morph weights at that pose, and the
// basis interpolation of NVIDIA's deck (lerp, normalize, rescale by the lerped length). The GPU
// applies the matrices and weights in the vertex shader; deform() is the same on the CPU, for
// the "recompute" path, framing and tests.

#include "dot3/result.hpp"
#include "dot3/scene.hpp"

#include <array>
#include <string_view>
#include <vector>

namespace dot3 {

using Mat4f = std::array<float, 16>; ///< column-major

/// Samples `sampler` at time t into out (sampler.width floats). Before the first key and after
/// the last, the end values hold. `quaternion`: LINEAR slerps along the shorter arc, and every
/// mode's result is normalized.
void sample(const AnimationSampler &sampler, float t, bool quaternion, float *out);

/// Spherical linear interpolation of unit quaternions (x, y, z, w) along the shorter arc.
std::array<double, 4> slerp(std::array<double, 4> a, std::array<double, 4> b, double u);

/// The deck's keyframe interpolation of a basis vector: the direction of lerp(a, b, u),
/// normalized, rescaled by the lerped length (1 - u)|a| + u|b| (so a stretched mapping keeps its
/// magnitude between keys). Zero where the lerp vanishes.
std::array<float, 3> interpolate_basis_vector(std::array<float, 3> a, std::array<float, 3> b,
                                              float u);

/// Node world matrices and animated morph weights at a time.
struct Pose {
    std::vector<Mat4d> world;                ///< one a node
    std::vector<std::vector<float>> weights; ///< per node: animated morph weights, or empty
};

/// The rig at `time` in animation `animation`, or its rest pose where animation < 0.
Pose evaluate_pose(const Rig &rig, int animation, float time);

/// A primitive's deformation at a pose: the matrices that take its stored attributes to world
/// space (one a joint for a skinned primitive, else one: world(t) * inverse(rest world)) and the
/// morph weights.
struct PrimitivePose {
    std::vector<Mat4f> matrices;
    std::vector<float> morph_weights;
    bool skinned = false;
};
PrimitivePose primitive_pose(const Rig &rig, const Pose &pose, const Pose &rest,
                             const Primitive &primitive);

/// The primitive morphed and skinned on the CPU: positions through the blended matrix, normals
/// through its cofactor (the inverse transpose up to scale), TANGENT (and its deltas) through the
/// matrix; the result is a static primitive (no joints, no targets).
Primitive deform(const Primitive &primitive, const PrimitivePose &pose);

/// Positions only (for framing).
void deform_positions(const Primitive &primitive, const PrimitivePose &pose,
                      std::vector<float> &out);

/// An animation chosen by index ("0") or name; not_found naming the choices otherwise.
Result<int> find_animation(const Rig &rig, std::string_view choice);

/// The times of an N-frame sheet: evenly spaced over [start, end], both ends included (one frame:
/// the start).
std::vector<float> frame_times(const Animation &animation, int frames);

} // namespace dot3
