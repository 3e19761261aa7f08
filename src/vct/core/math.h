// Math vocabulary: GLM vectors, a few constants and helpers. World space is metres, +Y up,
// right-handed. Radiometric quantities are linear RGB (Rec.709 primaries) in SI units.
#pragma once

#include <cmath>
#include <cstdint>

#include <glm/glm.hpp>

namespace vct {

using glm::ivec2;
using glm::ivec3;
using glm::mat3;
using glm::mat4;
using glm::vec2;
using glm::vec3;
using glm::vec4;

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kInvPi = 1.0f / kPi;
inline constexpr float kTwoPi = 2.0f * kPi;
/// Luminous efficacy used to convert glTF's photometric units (lm) to watts.
inline constexpr float kLumensPerWatt = 683.0f;

/// Rec.709 / sRGB relative luminance of linear RGB.
inline float luminance(vec3 c) {
    return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
}

inline float maxComponent(vec3 v) {
    return glm::max(v.x, glm::max(v.y, v.z));
}

inline bool isFinite(vec3 v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// Orthonormal basis around unit n (Duff et al. 2017, branchless).
inline void makeBasis(vec3 n, vec3& t, vec3& b) {
    const float s = std::copysign(1.0f, n.z);
    const float a = -1.0f / (s + n.z);
    const float c = n.x * n.y * a;
    t = vec3(1.0f + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

/// sRGB transfer curve (IEC 61966-2-1), both directions.
inline float srgbToLinear(float c) {
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}
inline float linearToSrgb(float c) {
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

}  // namespace vct
