// Keyframe animation (scene/animation.h): interpolation of each channel, clamping and looping,
// slerp of rotations and directions, the per-key matrix channel (glTF node animations) and its
// interpolation, and the voxel region's bounds over a whole animation.
#include "vct/scene/animation.h"

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include <gtest/gtest.h>

#include "vct/scene/scene.h"

namespace vct {
namespace {

// Exact where the arithmetic is (lerp at f = 0, ½, 1 of small integers); 1e-5 where sines,
// slerps and matrix products of floats are involved.
constexpr float kTol = 1e-5f;

void expectNear(vec3 a, vec3 b, float tol = kTol) {
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << "component " << i;
}

vec3 apply(const mat4& m, vec3 p) {
    return vec3(m * vec4(p, 1.0f));
}

TEST(Animation, TranslateIsLinearAndClampedOutsideTheKeys) {
    Animation a;
    a.keys = {{.t = 1.0f, .translate = vec3(0, 0, 0)}, {.t = 3.0f, .translate = vec3(4, 2, 0)}};
    const Placement base;
    expectNear(apply(animatedWorldFromObject(base, a, 2.0f), vec3(0)), vec3(2, 1, 0));
    expectNear(apply(animatedWorldFromObject(base, a, 2.5f), vec3(0)), vec3(3, 1.5f, 0));
    // Clamped: before the first key the first key's value, after the last the last's.
    expectNear(apply(animatedWorldFromObject(base, a, -5.0f), vec3(0)), vec3(0));
    expectNear(apply(animatedWorldFromObject(base, a, 9.0f), vec3(0)), vec3(4, 2, 0));
}

TEST(Animation, LoopWrapsTimeIntoTheKeysSpan) {
    Animation a;
    a.loop = true;
    a.keys = {{.t = 0.0f, .translate = vec3(0)}, {.t = 2.0f, .translate = vec3(2, 0, 0)}};
    const Placement base;
    // t = 2.5 and 4.5 are t = 0.5 of the loop; negative times wrap too.
    expectNear(apply(animatedWorldFromObject(base, a, 2.5f), vec3(0)), vec3(0.5f, 0, 0));
    expectNear(apply(animatedWorldFromObject(base, a, 4.5f), vec3(0)), vec3(0.5f, 0, 0));
    expectNear(apply(animatedWorldFromObject(base, a, -1.5f), vec3(0)), vec3(0.5f, 0, 0));
}

TEST(Animation, MissingChannelsKeepTheObjectsOwnValue) {
    // The base is scaled 2× and moved up 1 m; the keys animate the rotation only.
    Placement base;
    base.translate = vec3(0, 1, 0);
    base.scale = vec3(2.0f);
    Animation a;
    a.keys = {{.t = 0.0f, .rotateDeg = vec3(0)}, {.t = 1.0f, .rotateDeg = vec3(0, 90, 0)}};
    // At t = 1: a quarter turn about +Y takes +X to −Z; then scale 2 and the base translation.
    expectNear(apply(animatedWorldFromObject(base, a, 1.0f), vec3(1, 0, 0)), vec3(0, 1, -2));
    // Halfway: slerp gives 45° (a lerp of the matrices would shrink the vector to 0.707·2).
    const vec3 half = apply(animatedWorldFromObject(base, a, 0.5f), vec3(1, 0, 0));
    expectNear(half, vec3(2.0f * std::sqrt(0.5f), 1, -2.0f * std::sqrt(0.5f)));
}

TEST(Animation, AKeyAtItsTimeIsExactlyThePlacement) {
    Placement base;
    base.translate = vec3(0.5f, 0, 0);
    Animation a;
    a.keys = {{.t = 0.0f, .rotateDeg = vec3(10, 20, 30), .scale = vec3(1, 2, 3)}, {.t = 1.0f}};
    Placement key = base;
    key.rotateDeg = vec3(10, 20, 30);
    key.scale = vec3(1, 2, 3);
    EXPECT_EQ(animatedWorldFromObject(base, a, 0.0f), placementMatrix(key));
    // The second key has no channels: the base's own values.
    EXPECT_EQ(animatedWorldFromObject(base, a, 1.0f), placementMatrix(base));
}

TEST(Animation, DirectionsAreSlerpedAndStayUnit) {
    Animation a;
    a.keys = {{.t = 0.0f, .direction = vec3(1, 0, 0)}, {.t = 1.0f, .direction = vec3(0, -1, 0)}};
    const vec3 mid = animatedValue(a, &AnimationKey::direction, vec3(0, -1, 0), 0.5f, true);
    expectNear(mid, vec3(std::sqrt(0.5f), -std::sqrt(0.5f), 0));
    const vec3 q = animatedValue(a, &AnimationKey::direction, vec3(0, -1, 0), 0.25f, true);
    EXPECT_NEAR(glm::length(q), 1.0f, kTol);
    // 22.5° from +X towards −Y.
    expectNear(q, vec3(std::cos(glm::radians(22.5f)), -std::sin(glm::radians(22.5f)), 0));
    // Intensity: linear.
    Animation b;
    b.keys = {{.t = 0.0f, .intensity = vec3(0)}, {.t = 2.0f, .intensity = vec3(10, 20, 30)}};
    expectNear(animatedValue(b, &AnimationKey::intensity, vec3(1), 1.0f), vec3(5, 10, 15));
}

TEST(Animation, ApplyAnimationMovesMeshesLightsAndCamera) {
    Scene base;
    Mesh m;
    m.positions = {vec3(0), vec3(1, 0, 0), vec3(0, 1, 0)};
    m.indices = {0, 1, 2};
    m.materialIds = {0};
    auto anim = std::make_shared<Animation>();
    anim->keys = {{.t = 0.0f, .translate = vec3(0)}, {.t = 1.0f, .translate = vec3(0, 0, 4)}};
    m.animation = anim;
    m.dynamic = true;
    base.meshes.push_back(m);
    Light l;
    l.position = vec3(0, 5, 0);
    auto lightAnim = std::make_shared<Animation>();
    lightAnim->keys = {{.t = 0.0f}, {.t = 1.0f, .position = vec3(0, 5, 10)}};
    l.animation = lightAnim;
    base.lights.push_back(l);
    auto camAnim = std::make_shared<Animation>();
    camAnim->keys = {{.t = 0.0f}, {.t = 1.0f, .target = vec3(0, 0, -4)}};
    base.camera.animation = camAnim;
    base.camera.target = vec3(0, 0, 0);
    EXPECT_TRUE(hasAnimation(base));

    Scene now = base;
    applyAnimation(base, 0.5f, now);
    expectNear(apply(now.meshes[0].worldFromObject, vec3(1, 0, 0)), vec3(1, 0, 2));
    expectNear(now.lights[0].position, vec3(0, 5, 5));
    expectNear(now.camera.target, vec3(0, 0, -2));
    // Unanimated fields are untouched.
    expectNear(now.camera.position, base.camera.position);

    // The bounds cover the whole path: z from 0 to 4 (+ the triangle).
    const Bounds b = animatedWorldBounds(base);
    expectNear(b.min, vec3(0, 0, 0));
    expectNear(b.max, vec3(1, 1, 4));
}

mat4 rotationY(float deg) {
    return glm::rotate(mat4(1.0f), glm::radians(deg), vec3(0, 1, 0));
}

TEST(Animation, InterpolateAffineIsExactAtTheEnds) {
    const mat4 a = glm::translate(mat4(1.0f), vec3(1, 2, 3)) * rotationY(30.0f) *
                   glm::scale(mat4(1.0f), vec3(2, 1, 1));
    const mat4 b = glm::translate(mat4(1.0f), vec3(-1, 0, 5)) * rotationY(100.0f);
    EXPECT_EQ(interpolateAffine(a, b, 0.0f), a);
    EXPECT_EQ(interpolateAffine(a, b, 1.0f), b);
    EXPECT_EQ(interpolateAffine(a, b, -3.0f), a);
    EXPECT_EQ(interpolateAffine(a, b, 7.0f), b);
}

TEST(Animation, InterpolateAffineTurnsRotationsAndLerpsTheRest) {
    // A rotation from 0° to 90° about +Y while moving 4 m along +X: halfway the 45° rotation (a
    // lerp of the matrices would shrink +X to 0.707), the translation halfway.
    const mat4 a(1.0f);
    const mat4 b = glm::translate(mat4(1.0f), vec3(4, 0, 0)) * rotationY(90.0f);
    const mat4 mid = interpolateAffine(a, b, 0.5f);
    const float h = std::sqrt(0.5f);
    expectNear(apply(mid, vec3(1, 0, 0)), vec3(2.0f + h, 0, -h));
    // Scale: the stretch is interpolated linearly, the rotation still slerped.
    const mat4 c = rotationY(90.0f) * glm::scale(mat4(1.0f), vec3(3, 1, 1));
    expectNear(apply(interpolateAffine(a, c, 0.5f), vec3(1, 0, 0)), 2.0f * vec3(h, 0, -h));
    // A mirror at both ends (det < 0): the rotation between them is still a rotation.
    const mat4 m = glm::scale(mat4(1.0f), vec3(-1, 1, 1));
    const mat4 mirroredMid = interpolateAffine(m, rotationY(90.0f) * m, 0.5f);
    expectNear(apply(mirroredMid, vec3(1, 0, 0)), -vec3(h, 0, -h));
    // A singular end (scale 0 hides a mesh): linear.
    const mat4 zero = glm::scale(mat4(1.0f), vec3(0.0f));
    expectNear(apply(interpolateAffine(zero, mat4(1.0f), 0.25f), vec3(2, 0, 0)), vec3(0.5f, 0, 0));
}

TEST(Animation, MatrixKeysApplyAfterThePlacement) {
    // worldFromObject = T·R·S·fileFromObject·matrix.
    Placement base;
    base.translate = vec3(0, 1, 0);
    base.rotateDeg = vec3(0, 90, 0);
    base.fileFromObject = glm::scale(mat4(1.0f), vec3(2.0f));
    Animation a;
    a.keys = {{.t = 0.0f, .matrix = glm::translate(mat4(1.0f), vec3(1, 0, 0))},
              {.t = 1.0f, .matrix = glm::translate(mat4(1.0f), vec3(3, 0, 0))},
              {.t = 2.0f}};
    // At t = 0: object (0) → (1, 0, 0) → ×2 → (2, 0, 0) → +X to −Z → (0, 0, −2) → up 1.
    EXPECT_EQ(apply(animatedWorldFromObject(base, a, 0.0f), vec3(0)), vec3(0, 1, -2));
    expectNear(apply(animatedWorldFromObject(base, a, 0.5f), vec3(0)), vec3(0, 1, -4));
    // A key without a matrix holds the identity.
    expectNear(apply(animatedWorldFromObject(base, a, 2.0f), vec3(0)), vec3(0, 1, 0));
    expectNear(apply(animatedWorldFromObject(base, a, 1.5f), vec3(0)), vec3(0, 1, -3));
    // Keys without matrices are unchanged by the channel's existence.
    Animation plain;
    plain.keys = {{.t = 0.0f, .translate = vec3(1, 0, 0)}, {.t = 1.0f, .translate = vec3(3, 0, 0)}};
    EXPECT_EQ(animatedWorldFromObject(base, plain, 0.5f), glm::translate(mat4(1.0f), vec3(2, 0, 0)) *
                                                                  mat4(rotationFromEulerDeg(vec3(0, 90, 0))) *
                                                                  base.fileFromObject);
}

TEST(Animation, BoundsFollowMatrixKeys) {
    Scene scene;
    Mesh m;
    m.positions = {vec3(0), vec3(1, 0, 0), vec3(0, 1, 0)};
    m.indices = {0, 1, 2};
    m.materialIds = {0};
    auto anim = std::make_shared<Animation>();
    // A quarter turn about +Y: the +X corner sweeps to −Z through (0.707, 0, −0.707).
    anim->keys = {{.t = 0.0f, .matrix = mat4(1.0f)}, {.t = 1.0f, .matrix = rotationY(90.0f)}};
    m.animation = anim;
    m.dynamic = true;
    scene.meshes.push_back(m);
    const Bounds b = animatedWorldBounds(scene);
    expectNear(b.min, vec3(0, 0, -1));
    // The box corner (1, 1, 0) at 45° reaches x = 0.707 (bounds sampled 16 times per interval).
    EXPECT_NEAR(b.max.x, 1.0f, kTol);
    EXPECT_NEAR(b.max.y, 1.0f, kTol);
    EXPECT_GE(b.max.z, 0.0f);
}

}  // namespace
}  // namespace vct
