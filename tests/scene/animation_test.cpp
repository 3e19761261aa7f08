// Keyframe animation (scene/animation.h): interpolation of each channel, clamping and looping,
// slerp of rotations and directions, and the voxel region's bounds over a whole animation.
#include "vct/scene/animation.h"

#include <cmath>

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

}  // namespace
}  // namespace vct
