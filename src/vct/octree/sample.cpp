#include "vct/octree/sample.h"

#include <algorithm>

namespace vct {
namespace {

using svo::kNull;

// The node at `level` containing p, or kNull where the descent meets empty space.
uint32_t descend(const Octree& o, vec3 p, int level, vec3& nodeMin, float& nodeSize) {
    const float r = float(o.grid.resolution);
    if (!(p.x >= 0.0f && p.y >= 0.0f && p.z >= 0.0f && p.x <= r && p.y <= r && p.z <= r)) return kNull;
    uint32_t n = 0;
    nodeMin = vec3(0.0f);
    nodeSize = r;
    for (int l = 0; l < level; ++l) {
        const svo::Node& node = o.nodes[n];
        if (node.children == kNull) return kNull;
        nodeSize *= 0.5f;
        const vec3 mid = nodeMin + nodeSize;
        // Half-open halves, except that the region's max face belongs to the last node.
        const uint32_t cx = p.x >= mid.x, cy = p.y >= mid.y, cz = p.z >= mid.z;
        nodeMin += vec3(float(cx), float(cy), float(cz)) * nodeSize;
        n = node.children + svo::childIndex(cx, cy, cz);
    }
    return o.nodes[n].brick == kNull ? kNull : n;
}

struct Corner {
    uint32_t offset[8];
    float weight[8];
};

Corner trilinear(vec3 p, vec3 nodeMin, float nodeSize) {
    const vec3 s = glm::clamp((p - nodeMin) * (2.0f / nodeSize), vec3(0.0f), vec3(2.0f));
    const ivec3 i0 = glm::min(ivec3(glm::floor(s)), ivec3(1));
    const vec3 f = s - vec3(i0);
    Corner c;
    for (uint32_t k = 0; k < 8; ++k) {
        const uint32_t dx = k & 1, dy = (k >> 1) & 1, dz = k >> 2;
        c.offset[k] = svo::brickSampleOffset(uint32_t(i0.x) + dx, uint32_t(i0.y) + dy, uint32_t(i0.z) + dz);
        c.weight[k] = (dx ? f.x : 1.0f - f.x) * (dy ? f.y : 1.0f - f.y) * (dz ? f.z : 1.0f - f.z);
    }
    return c;
}

VoxelSample sampleLevel(const Octree& o, vec3 p, int level, const vec3* dir) {
    vec3 nodeMin;
    float nodeSize;
    const uint32_t n = descend(o, p, level, nodeMin, nodeSize);
    VoxelSample out;
    if (n == kNull) return out;
    const uint32_t brick = o.nodes[n].brick;
    const Corner c = trilinear(p, nodeMin, nodeSize);
    const BrickPool& b = o.bricks;
    for (int k = 0; k < 8; ++k) {
        const size_t s = svo::brickSampleIndex(brick, c.offset[k]);
        const float w = c.weight[k];
        out.opacity += w * b.opacity[s];
        out.color += w * b.color[s];
        out.normal += w * b.normal[s];
        out.emission += w * b.emission[s];
        out.radiance += w * b.radiance[s];
        out.lightDir += w * b.lightDir[s];
    }
    out.isoOpacity = out.opacity;
    if (dir && o.anisotropic && level < o.leafLevel) {
        // Replace the composited attributes with the directional blend.
        const vec3 d2 = *dir * *dir;
        const uint32_t faces[3] = {dir->x >= 0.0f ? svo::kPosX : svo::kNegX,
                                   dir->y >= 0.0f ? svo::kPosY : svo::kNegY,
                                   dir->z >= 0.0f ? svo::kPosZ : svo::kNegZ};
        const DirectionalPool& d = o.directional;
        out.opacity = 0.0f;
        out.color = out.emission = out.radiance = vec3(0.0f);
        for (int axis = 0; axis < 3; ++axis) {
            if (d2[axis] == 0.0f) continue;
            for (int k = 0; k < 8; ++k) {
                const size_t s = svo::directionalIndex(brick, faces[axis], c.offset[k]);
                const float w = c.weight[k] * d2[axis];
                out.opacity += w * d.opacity[s];
                out.color += w * d.color[s];
                out.emission += w * d.emission[s];
                out.radiance += w * d.radiance[s];
            }
        }
    }
    return out;
}

VoxelSample lerp(const VoxelSample& a, const VoxelSample& b, float t) {
    VoxelSample r;
    r.opacity = a.opacity + (b.opacity - a.opacity) * t;
    r.isoOpacity = a.isoOpacity + (b.isoOpacity - a.isoOpacity) * t;
    r.color = glm::mix(a.color, b.color, t);
    r.normal = glm::mix(a.normal, b.normal, t);
    r.emission = glm::mix(a.emission, b.emission, t);
    r.radiance = glm::mix(a.radiance, b.radiance, t);
    r.lightDir = glm::mix(a.lightDir, b.lightDir, t);
    return r;
}

VoxelSample sampleAt(const Octree& o, vec3 p, float level, const vec3* dir) {
    const float l = std::isfinite(level) ? std::clamp(level, 0.0f, float(o.leafLevel)) : 0.0f;
    const int l0 = int(std::floor(l));
    const float t = l - float(l0);
    const VoxelSample a = sampleLevel(o, p, l0, dir);
    if (t <= 0.0f || l0 >= o.leafLevel) return a;
    return lerp(a, sampleLevel(o, p, l0 + 1, dir), t);
}

}  // namespace

VoxelSample sampleOctree(const Octree& octree, vec3 voxelPos, float level) {
    return sampleAt(octree, voxelPos, level, nullptr);
}

VoxelSample sampleOctree(const Octree& octree, vec3 voxelPos, float level, vec3 dir) {
    return sampleAt(octree, voxelPos, level, &dir);
}

}  // namespace vct
