#include "vct/render/voxel_view.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include "vct/octree/sample.h"

namespace vct {
namespace {

// Ray against the box [0, r]³: entry and exit t, false if missed.
bool clipToRegion(vec3 o, vec3 d, float r, float& t0, float& t1) {
    t0 = 0.0f;
    t1 = std::numeric_limits<float>::infinity();
    for (int a = 0; a < 3; ++a) {
        if (std::abs(d[a]) < 1e-12f) {
            if (o[a] < 0.0f || o[a] > r) return false;
            continue;
        }
        float ta = (0.0f - o[a]) / d[a], tb = (r - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return t0 <= t1;
}

// Distance along the ray to the exit of the largest empty node containing p (levels ≤ level),
// or 0 when p's node at `level` holds data.
float emptySkip(const Octree& o, vec3 p, vec3 d, int level) {
    uint32_t n = 0;
    vec3 nodeMin(0.0f);
    float size = float(o.grid.resolution);
    for (int l = 0;; ++l) {
        const svo::Node& node = o.nodes[n];
        if (node.brick == svo::kNull) {
            float exit = std::numeric_limits<float>::infinity();
            for (int a = 0; a < 3; ++a) {
                if (std::abs(d[a]) < 1e-12f) continue;
                const float bound = d[a] > 0.0f ? nodeMin[a] + size : nodeMin[a];
                exit = std::min(exit, (bound - p[a]) / d[a]);
            }
            return std::max(exit, 0.0f) + 1e-3f;
        }
        if (l == level || node.children == svo::kNull) return 0.0f;
        size *= 0.5f;
        const vec3 mid = nodeMin + size;
        const uint32_t cx = p.x >= mid.x, cy = p.y >= mid.y, cz = p.z >= mid.z;
        nodeMin += vec3(float(cx), float(cy), float(cz)) * size;
        n = node.children + svo::childIndex(cx, cy, cz);
    }
}

}  // namespace

Image renderVoxelView(const Octree& o, const CameraFrame& camera, int level, bool anisotropic) {
    Image img(camera.width, camera.height);
    const float r = float(o.grid.resolution);
    const float step = 0.5f * levelSpacing(o, level);
    const float cellsPerMetre = float(o.grid.resolution) / o.grid.size;
    tbb::parallel_for(tbb::blocked_range2d<int>(0, img.height, 8, 0, img.width, 8), [&](const auto& range) {
        for (int y = range.rows().begin(); y < range.rows().end(); ++y) {
            for (int x = range.cols().begin(); x < range.cols().end(); ++x) {
                const Ray ray = camera.ray(float(x) + 0.5f, float(y) + 0.5f);
                const vec3 org = o.grid.voxelFromWorld(ray.origin);
                const vec3 dir = glm::normalize(ray.dir * cellsPerMetre);
                float t0, t1;
                vec3 color(0.0f);
                float alpha = 0.0f;
                if (clipToRegion(org, dir, r, t0, t1)) {
                    for (float t = t0; t < t1 && alpha < 0.99f;) {
                        const vec3 p = org + t * dir;
                        const float skip = emptySkip(o, p, dir, level);
                        if (skip > 0.0f) {
                            t += skip;
                            continue;
                        }
                        const VoxelSample s = anisotropic ? sampleOctree(o, p, float(level), dir)
                                                          : sampleOctree(o, p, float(level));
                        if (s.opacity > 1e-6f) {
                            // Opacity is per sample spacing; correct it to the step (half of it).
                            const float a = std::min(s.opacity, 1.0f);
                            const float corrected = 1.0f - std::pow(1.0f - a, 0.5f);
                            const vec3 albedo = s.color / s.opacity;
                            const vec3 n = s.normal / s.opacity;
                            const float shade = 0.25f + 0.75f * std::min(1.0f, std::abs(glm::dot(n, dir)));
                            color += (1.0f - alpha) * corrected * albedo * shade;
                            alpha += (1.0f - alpha) * corrected;
                        }
                        t += step;
                    }
                }
                img.at(x, y) = color;
            }
        }
    });
    return img;
}

}  // namespace vct
