// The pinhole camera: image right = forward × up, row 0 at the top. Image coordinates are
// continuous, (0,0) the top-left corner of the top-left pixel, (w,h) the bottom-right corner.
#pragma once

#include <algorithm>
#include <cmath>

#include "vct/core/result.h"
#include "vct/render/ray_scene.h"
#include "vct/scene/scene.h"

namespace vct {

struct CameraFrame {
    vec3 origin{0.0f};
    vec3 forward{0.0f, 0.0f, -1.0f};
    vec3 right{1.0f, 0.0f, 0.0f};
    vec3 up{0.0f, 1.0f, 0.0f};
    float tanHalfFovY = 0.0f;
    int width = 0;
    int height = 0;
    /// Angle (rad) between neighbouring pixel centres: the ray-cone spread for texture mip levels.
    float pixelSpread = 0.0f;

    friend bool operator==(const CameraFrame&, const CameraFrame&) = default;

    /// The ray-cone spread of one of a pixel's `samplesPerPixel` samples (pixelJitter spreads them
    /// evenly over it): its share of the pixel, pixelSpread / √samples, so that many samples
    /// integrate the full-resolution texture over the pixel instead of converging to the pixel
    /// footprint's (blurrier) mip level.
    float sampleSpread(int samplesPerPixel) const {
        return pixelSpread / std::sqrt(float(std::max(1, samplesPerPixel)));
    }

    Ray ray(float px, float py) const {
        const float aspect = float(width) / float(height);
        const float sx = (2.0f * px / float(width) - 1.0f) * tanHalfFovY * aspect;
        const float sy = (1.0f - 2.0f * py / float(height)) * tanHalfFovY;
        return Ray{origin, glm::normalize(forward + sx * right + sy * up)};
    }
};

/// Errors for a degenerate camera (position = target, up along the view, fov outside (0°, 180°)).
Result<CameraFrame> makeCameraFrame(const Camera& camera, int width, int height);

/// Where sample s of pixel (x, y) lies within it, in [0, 1)²: the R2 sequence (the rank-1
/// lattice of the plastic number, s·(1/φ₂, 1/φ₂²) mod 1) shifted by a random offset per pixel
/// (a Cranley–Patterson rotation; deterministic for the seed). Any first N samples of it cover the
/// pixel evenly, as independent uniform positions do not, which lowers the error of a few samples
/// per pixel against the path tracer's many. The G-buffer's samples and the path tracer's passes
/// both use it.
vec2 pixelJitter(uint64_t seed, int x, int y, uint64_t s);

}  // namespace vct
