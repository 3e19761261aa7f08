// The pinhole camera: image right = forward × up, row 0 at the top. Image coordinates are
// continuous, (0,0) the top-left corner of the top-left pixel, (w,h) the bottom-right corner.
#pragma once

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

    Ray ray(float px, float py) const {
        const float aspect = float(width) / float(height);
        const float sx = (2.0f * px / float(width) - 1.0f) * tanHalfFovY * aspect;
        const float sy = (1.0f - 2.0f * py / float(height)) * tanHalfFovY;
        return Ray{origin, glm::normalize(forward + sx * right + sy * up)};
    }
};

/// Errors for a degenerate camera (position = target, up along the view, fov outside (0°, 180°)).
Result<CameraFrame> makeCameraFrame(const Camera& camera, int width, int height);

}  // namespace vct
