// Merging two voxelizations of one grid: the static cells, voxelized once, with the dynamic cells
// of this frame (the paper's "fully dynamic content", §4.3: static and dynamic geometry share one
// octree). The result is what voxelize gives for both sets of meshes together, up to the order in
// which the fragment sums are taken.
#include <algorithm>

#include "vct/core/check.h"
#include "vct/core/memory.h"
#include "vct/voxelize/voxelize.h"

namespace vct {
namespace {

// A cell's fragment sums back from its stored values: area, Σ a·albedo, Σ a·normal, Σ a·emission
// (the stored values are opacity × the area-weighted means, opacity = min(1, area)).
struct Sums {
    float area = 0.0f;
    vec3 albedo{0.0f}, normal{0.0f}, emission{0.0f};
};

Sums sumsOf(const VoxelCell& c) {
    Sums s;
    s.area = c.area;
    if (c.opacity > 0.0f) {
        const float scale = c.area / c.opacity;
        s.albedo = c.color * scale;
        s.normal = c.normal * scale;
        s.emission = c.emission * scale;
    }
    return s;
}

VoxelCell merged(const VoxelCell& a, const VoxelCell& b) {
    const Sums sa = sumsOf(a), sb = sumsOf(b);
    VoxelCell c;
    c.morton = a.morton;
    c.area = sa.area + sb.area;
    c.opacity = std::min(1.0f, c.area);
    const float scale = c.area > 0.0f ? c.opacity / c.area : 0.0f;
    c.color = (sa.albedo + sb.albedo) * scale;
    c.normal = (sa.normal + sb.normal) * scale;
    c.emission = (sa.emission + sb.emission) * scale;
    c.centroid = c.area > 0.0f ? glm::clamp((a.area * a.centroid + b.area * b.centroid) / c.area, 0.0f, 1.0f)
                               : vec3(0.5f);
    return c;
}

}  // namespace

Voxelization mergeVoxelizations(const Voxelization& a, const Voxelization& b) {
    Voxelization out;
    mergeVoxelizations(a, b, out);
    return out;
}

void mergeVoxelizations(const Voxelization& a, const Voxelization& b, Voxelization& out) {
    VCT_CHECK_EQ(a.grid.resolution, b.grid.resolution);
    VCT_CHECK(&out != &a && &out != &b);
    out.grid = a.grid;
    out.fragments = a.fragments + b.fragments;
    out.cells.clear();
    if (out.cells.capacity() < a.cells.size() + b.cells.size()) {
        out.cells.reserve(a.cells.size() + b.cells.size());
        adviseHugePages(out.cells.data(), out.cells.capacity() * sizeof(VoxelCell));
    }
    // The dynamic cells (b) are few: the static cells between two of them are copied as a run.
    const auto byMorton = [](const VoxelCell& c, uint32_t m) { return c.morton < m; };
    auto i = a.cells.begin();
    for (const VoxelCell& cb : b.cells) {
        const auto run = std::lower_bound(i, a.cells.end(), cb.morton, byMorton);
        out.cells.insert(out.cells.end(), i, run);
        i = run;
        if (i != a.cells.end() && i->morton == cb.morton) {
            out.cells.push_back(merged(*i, cb));
            ++i;
        } else {
            out.cells.push_back(cb);
        }
    }
    out.cells.insert(out.cells.end(), i, a.cells.end());
}

}  // namespace vct
