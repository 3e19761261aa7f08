#include "vct/scene/animation.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "vct/core/check.h"
#include "vct/scene/scene.h"

namespace vct {
namespace {

// sin and cos of an angle in degrees, exact at multiples of 90° (so that a quarter turn of an
// axis-aligned mesh stays axis-aligned to the bit).
void sinCosDeg(double deg, double& s, double& c) {
    double reduced = std::fmod(deg, 360.0);
    if (reduced < 0.0) reduced += 360.0;
    if (reduced == 0.0)
        s = 0.0, c = 1.0;
    else if (reduced == 90.0)
        s = 1.0, c = 0.0;
    else if (reduced == 180.0)
        s = 0.0, c = -1.0;
    else if (reduced == 270.0)
        s = -1.0, c = 0.0;
    else {
        const double radians = reduced * (3.14159265358979323846 / 180.0);
        s = std::sin(radians);
        c = std::cos(radians);
    }
}

// The segment of the keys around t: keys[i] and keys[i + 1] with weight f of the second, after
// clamping (or wrapping, with loop) t to the keys' span.
struct Segment {
    size_t i = 0;
    float f = 0.0f;
};

Segment segmentAt(const Animation& a, float t) {
    VCT_CHECK(!a.keys.empty());
    const float t0 = a.start(), t1 = a.end();
    if (a.loop && t1 > t0) {
        t = t0 + std::fmod(t - t0, t1 - t0);
        if (t < t0) t += t1 - t0;
    }
    if (!(t > t0)) return {0, 0.0f};
    if (t >= t1) return {a.keys.size() - 1, 0.0f};
    const auto it = std::upper_bound(a.keys.begin(), a.keys.end(), t,
                                     [](float v, const AnimationKey& k) { return v < k.t; });
    const size_t i = size_t(it - a.keys.begin()) - 1;
    return {i, (t - a.keys[i].t) / (a.keys[i + 1].t - a.keys[i].t)};
}

template <typename T>
T channelAt(const AnimationKey& k, std::optional<T> AnimationKey::*channel, T base) {
    const std::optional<T>& v = k.*channel;
    return v ? *v : base;
}

}  // namespace

namespace {
glm::quat quatFromEulerDeg(vec3 deg) {
    return glm::normalize(glm::quat_cast(rotationFromEulerDeg(deg)));
}

mat4 trsMatrix(vec3 translate, const mat3& r, vec3 scale) {
    mat4 m(1.0f);
    for (int col = 0; col < 3; ++col) m[col] = vec4(r[col] * scale[col], 0.0f);
    m[3] = vec4(translate, 1.0f);
    return m;
}
}  // namespace

mat3 rotationFromEulerDeg(vec3 deg) {
    double sx, cx, sy, cy, sz, cz;
    sinCosDeg(deg.x, sx, cx);
    sinCosDeg(deg.y, sy, cy);
    sinCosDeg(deg.z, sz, cz);
    // glm matrices are built from columns.
    const glm::dmat3 rx(glm::dvec3(1, 0, 0), glm::dvec3(0, cx, sx), glm::dvec3(0, -sx, cx));
    const glm::dmat3 ry(glm::dvec3(cy, 0, -sy), glm::dvec3(0, 1, 0), glm::dvec3(sy, 0, cy));
    const glm::dmat3 rz(glm::dvec3(cz, sz, 0), glm::dvec3(-sz, cz, 0), glm::dvec3(0, 0, 1));
    return mat3(rz * ry * rx);
}

mat4 placementMatrix(const Placement& p) {
    return trsMatrix(p.translate, rotationFromEulerDeg(p.rotateDeg), p.scale) * p.fileFromObject;
}

mat4 animatedWorldFromObject(const Placement& base, const Animation& a, float t) {
    const Segment s = segmentAt(a, t);
    const AnimationKey& k0 = a.keys[s.i];
    Placement p = base;
    p.translate = channelAt(k0, &AnimationKey::translate, base.translate);
    p.scale = channelAt(k0, &AnimationKey::scale, base.scale);
    p.rotateDeg = channelAt(k0, &AnimationKey::rotateDeg, base.rotateDeg);
    if (s.f == 0.0f) return k0.matrix ? placementMatrix(p) * *k0.matrix : placementMatrix(p);
    const AnimationKey& k1 = a.keys[s.i + 1];
    p.translate = glm::mix(p.translate, channelAt(k1, &AnimationKey::translate, base.translate), s.f);
    p.scale = glm::mix(p.scale, channelAt(k1, &AnimationKey::scale, base.scale), s.f);
    const vec3 r1 = channelAt(k1, &AnimationKey::rotateDeg, base.rotateDeg);
    const mat3 r =
            r1 == p.rotateDeg
                    ? rotationFromEulerDeg(r1)
                    : glm::mat3_cast(glm::slerp(quatFromEulerDeg(p.rotateDeg), quatFromEulerDeg(r1), s.f));
    const mat4 placed = trsMatrix(p.translate, r, p.scale) * p.fileFromObject;
    if (!k0.matrix && !k1.matrix) return placed;
    return placed * interpolateAffine(k0.matrix.value_or(mat4(1.0f)), k1.matrix.value_or(mat4(1.0f)), s.f);
}

namespace {

double frobenius(const glm::dmat3& m) {
    double sum = 0.0;
    for (int c = 0; c < 3; ++c) sum += glm::dot(m[c], m[c]);
    return std::sqrt(sum);
}

// A = U·P with U a rotation and P symmetric, for det A > 0: the scaled Newton iteration
// U ← (γU + U⁻ᵀ/γ)/2, γ = (‖U⁻¹‖/‖U‖)^½ (Higham 1986), which converges quadratically. False
// for a (nearly) singular A.
bool polarDecompose(const glm::dmat3& a, glm::dmat3& u, glm::dmat3& p) {
    const double norm = frobenius(a);
    const double det = glm::determinant(a);
    if (!std::isfinite(norm) || !(norm > 0.0) || !(det > 1e-12 * norm * norm * norm)) return false;
    u = a;
    for (int i = 0; i < 64; ++i) {
        const glm::dmat3 inverse = glm::inverse(u);
        const double gamma = std::sqrt(frobenius(inverse) / frobenius(u));
        const glm::dmat3 next = 0.5 * (gamma * u + glm::transpose(inverse) / gamma);
        const double change = frobenius(next - u);
        u = next;
        if (!(change > 1e-15)) break;
    }
    p = glm::transpose(u) * a;
    p = 0.5 * (p + glm::transpose(p));
    return true;
}

}  // namespace

mat4 interpolateAffine(const mat4& a, const mat4& b, float f) {
    if (!(f > 0.0f)) return a;
    if (f >= 1.0f) return b;
    const double w = f;
    mat4 out;
    for (int c = 0; c < 4; ++c) out[c] = vec4(glm::mix(glm::dvec4(a[c]), glm::dvec4(b[c]), w));
    const glm::dmat3 a3(a), b3(b);
    const double detA = glm::determinant(a3), detB = glm::determinant(b3);
    // A mirroring part (det < 0): −A = U·P with U a rotation, so A = U·(−P).
    const double sign = detA < 0.0 ? -1.0 : 1.0;
    if (!(detA * detB > 0.0)) return out;
    glm::dmat3 ua, pa, ub, pb;
    if (!polarDecompose(sign * a3, ua, pa) || !polarDecompose(sign * b3, ub, pb)) return out;
    const glm::dquat q =
            glm::slerp(glm::normalize(glm::quat_cast(ua)), glm::normalize(glm::quat_cast(ub)), w);
    const glm::dmat3 m = glm::mat3_cast(q) * (sign * ((1.0 - w) * pa + w * pb));
    for (int c = 0; c < 3; ++c) out[c] = vec4(vec3(m[c]), out[c].w);
    return out;
}

vec3 animatedValue(const Animation& a, std::optional<vec3> AnimationKey::*channel, vec3 base, float t,
                   bool isDirection) {
    const Segment s = segmentAt(a, t);
    const vec3 v0 = channelAt(a.keys[s.i], channel, base);
    if (s.f == 0.0f) return isDirection ? glm::normalize(v0) : v0;
    const vec3 v1 = channelAt(a.keys[s.i + 1], channel, base);
    // A channel that holds between two keys holds exactly (a mix of equal values can round away
    // from them), so that what holds still is seen to (the frame loops keep what it gave).
    if (v1 == v0) return isDirection ? glm::normalize(v0) : v0;
    if (!isDirection) return glm::mix(v0, v1, s.f);
    const vec3 a0 = glm::normalize(v0), a1 = glm::normalize(v1);
    const float cosAngle = std::clamp(glm::dot(a0, a1), -1.0f, 1.0f);
    const float angle = std::acos(cosAngle);
    const float sinAngle = std::sin(angle);
    // Nearly equal (or opposite: no unique arc): a normalized lerp.
    if (sinAngle < 1e-4f) return glm::normalize(glm::mix(a0, a1, s.f));
    return glm::normalize(std::sin((1.0f - s.f) * angle) / sinAngle * a0 +
                          std::sin(s.f * angle) / sinAngle * a1);
}

bool hasAnimation(const Scene& scene) {
    if (scene.camera.animation) return true;
    for (const Light& l : scene.lights)
        if (l.animation) return true;
    for (const Mesh& m : scene.meshes)
        if (m.animation) return true;
    return false;
}

void applyLightAnimation(const std::vector<Light>& base, float t, std::vector<Light>& out) {
    VCT_CHECK_EQ(base.size(), out.size());
    for (size_t i = 0; i < base.size(); ++i) {
        const Light& l = base[i];
        if (!l.animation) continue;
        Light& o = out[i];
        o.position = animatedValue(*l.animation, &AnimationKey::position, l.position, t);
        o.direction = animatedValue(*l.animation, &AnimationKey::direction, l.direction, t, true);
        o.intensity = animatedValue(*l.animation, &AnimationKey::intensity, l.intensity, t);
        o.irradiance = animatedValue(*l.animation, &AnimationKey::irradiance, l.irradiance, t);
    }
}

void applyAnimation(const Scene& base, float t, Scene& out) {
    VCT_CHECK_EQ(base.meshes.size(), out.meshes.size());
    VCT_CHECK_EQ(base.lights.size(), out.lights.size());
    for (size_t i = 0; i < base.meshes.size(); ++i) {
        const Mesh& m = base.meshes[i];
        if (m.animation)
            out.meshes[i].worldFromObject = animatedWorldFromObject(m.placement, *m.animation, t);
    }
    applyLightAnimation(base.lights, t, out.lights);
    if (const auto& a = base.camera.animation) {
        out.camera.position = animatedValue(*a, &AnimationKey::position, base.camera.position, t);
        out.camera.target = animatedValue(*a, &AnimationKey::target, base.camera.target, t);
    }
}

Bounds animatedWorldBounds(const Scene& scene) {
    Bounds all;
    for (const Mesh& m : scene.meshes) {
        if (!m.animation) {
            for (const vec3 p : m.positions) all.extend(vec3(m.worldFromObject * vec4(p, 1.0f)));
            continue;
        }
        Bounds object;
        for (const vec3 p : m.positions) object.extend(p);
        if (object.empty()) continue;
        const auto& keys = m.animation->keys;
        constexpr int kSteps = 16;
        for (size_t k = 0; k < keys.size(); ++k) {
            const int steps = k + 1 < keys.size() ? kSteps : 1;
            for (int s = 0; s < steps; ++s) {
                const float t = k + 1 < keys.size()
                                        ? keys[k].t + (keys[k + 1].t - keys[k].t) * float(s) / kSteps
                                        : keys[k].t;
                const mat4 w = animatedWorldFromObject(m.placement, *m.animation, t);
                for (int c = 0; c < 8; ++c) {
                    const vec3 corner((c & 1) ? object.max.x : object.min.x,
                                      (c & 2) ? object.max.y : object.min.y,
                                      (c & 4) ? object.max.z : object.min.z);
                    all.extend(vec3(w * vec4(corner, 1.0f)));
                }
            }
        }
    }
    return all;
}

}  // namespace vct
