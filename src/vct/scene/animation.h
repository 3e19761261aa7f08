// Keyframe animation of meshes, lights and the camera (docs/scene-format.md, "animation"): the
// scene at an instant t (seconds) is the scene description with every animated channel replaced
// by its value at t.
//
// Channels: meshes `translate` (m), `rotate_deg` (XYZ Euler angles, degrees, R = Rz·Ry·Rx as for
// a mesh's own rotate_deg), `scale` (per axis); lights `position` (m), `direction` (unit, from
// the light into the scene), `intensity` (W/sr), `irradiance` (W/m²); the camera `position`,
// `target` (m). A key that lacks a channel holds the object's own value there. Between two keys:
// linear, rotations by slerp of their quaternions, directions by slerp; before the first and after
// the last key the end key's value, unless `loop`: then t is taken modulo the keys' span.
//
// Meshes may also carry a full `matrix` per key, applied after the placement (T·R·S·
// placement.fileFromObject·matrix): glTF node animations (load_gltf.cpp) resample each animated
// node's transform in its file into these keys. Between keys it follows interpolateAffine.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "vct/core/math.h"

namespace vct {

struct AnimationKey {
    float t = 0.0f;                                   // seconds; strictly increasing along Animation::keys
    std::optional<vec3> translate, rotateDeg, scale;  // meshes
    std::optional<vec3> position, direction, intensity, irradiance;  // lights (position: camera too)
    std::optional<vec3> target;                                      // camera
    // Meshes: an affine transform applied after the placement's fileFromObject (the glTF node's
    // world transform in its file at t); a key without it holds the identity there.
    std::optional<mat4> matrix;
};

struct Animation {
    std::vector<AnimationKey> keys;  // at least one
    bool loop = false;
    float start() const { return keys.front().t; }
    float end() const { return keys.back().t; }
};

/// Where a mesh sits: T·R·S (its scene-file translate, rotate_deg, scale) applied on top of the
/// transforms inside its model file (glTF node transforms; identity for OBJ).
struct Placement {
    vec3 translate{0.0f};
    vec3 rotateDeg{0.0f};
    vec3 scale{1.0f};
    mat4 fileFromObject{1.0f};
};

/// R = Rz·Ry·Rx for XYZ Euler angles in degrees (exact for multiples of 90°).
mat3 rotationFromEulerDeg(vec3 deg);

/// worldFromObject of a placement: T·R·S·fileFromObject.
mat4 placementMatrix(const Placement& placement);

/// worldFromObject at time t: the animation's translate/rotate/scale channels over `base`
/// (rotations slerped between keys; exactly placementMatrix of a key's values at its time),
/// times the keys' `matrix` channel where they have one (interpolateAffine between keys).
mat4 animatedWorldFromObject(const Placement& base, const Animation& animation, float t);

/// Between two affine transforms: a at f ≤ 0 and b at f ≥ 1, exactly. The translations are
/// interpolated linearly; the 3×3 parts are split into rotation·stretch (polar decomposition
/// A = U·P, P symmetric), the rotations slerped (the shorter way) and the stretches interpolated
/// linearly, so that a pure rotation is a rotation at every f. Where the split does not apply (a
/// singular 3×3 part, or a and b of opposite handedness) the matrices are interpolated linearly.
mat4 interpolateAffine(const mat4& a, const mat4& b, float f);

/// A vector channel (position, direction, intensity, irradiance, target) at time t; `base` where
/// keys lack it. Directions are interpolated on the sphere and returned unit length.
vec3 animatedValue(const Animation& animation, std::optional<vec3> AnimationKey::*channel, vec3 base, float t,
                   bool isDirection = false);

struct Scene;
struct Light;

/// True when some mesh, light or the camera has an animation.
bool hasAnimation(const Scene& scene);

/// The scene at time t: the animated meshes' worldFromObject, the lights and the camera. Meshes
/// are not copied; only the animated fields change. `base` is the scene as loaded (t-independent).
void applyAnimation(const Scene& base, float t, struct Scene& out);

/// The same for lights alone (`vct bench` moves the lights and holds the rest still): `out` is
/// `base` at time t.
void applyLightAnimation(const std::vector<Light>& base, float t, std::vector<Light>& out);

/// World bounds of the meshes over their whole animation (sampled at every key and 16 times
/// between consecutive keys, each mesh's object-space box transformed), so that every frame of a
/// sequence fits one voxel region.
struct Bounds animatedWorldBounds(const Scene& scene);

}  // namespace vct
