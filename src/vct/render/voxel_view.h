// `--mode voxels`: a debug view of one octree level. Camera rays are marched through the octree at
// that level (half a sample spacing per step, skipping empty nodes whole) and composited front to
// back; a sample shows its albedo, shaded by its averaged normal against the view direction so
// that the voxel shapes read, or its radiance with `showRadiance`.
#pragma once

#include "vct/image/image.h"
#include "vct/octree/octree.h"
#include "vct/render/camera.h"

namespace vct {

Image renderVoxelView(const Octree& octree, const CameraFrame& camera, int level, bool anisotropic);

}  // namespace vct
