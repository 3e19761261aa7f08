// The diffuse indirect light's filter (render/indirect_filter.h).
#include "vct/render/indirect_filter.h"

#include <algorithm>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "vct/core/check.h"
#include "vct/render/upsample.h"

namespace vct {
namespace {

constexpr int kRadius = 2;
// Per axis: the pattern's period is 4, so the two ends of a 5-wide window share a phase and weigh
// half each.
constexpr float kTap[2 * kRadius + 1] = {0.5f, 1.0f, 1.0f, 1.0f, 0.5f};
// The low-resolution gather's pattern has period 2 (its samples are 2 or 4 pixels apart: a wider
// window would blur the light over too many pixels), its window 3 wide.
constexpr int kLowRadius = 1;
constexpr float kLowTap[2 * kLowRadius + 1] = {0.5f, 1.0f, 0.5f};

}  // namespace

void filterIndirect(const GBuffer& g, const VoxelGrid& grid, std::span<const vec3> value,
                    std::span<const uint8_t> valid, std::span<vec3> out, IndirectFilterScratch& scratch) {
    const size_t n = g.samples.size();
    VCT_CHECK_EQ(value.size(), n);
    VCT_CHECK_EQ(valid.size(), n);
    VCT_CHECK_EQ(out.size(), n);
    const int spp = g.samplesPerPixel;
    const size_t row = size_t(g.width) * size_t(spp);
    // The samples' positions (voxel units) and normals, compact: each is read by 25 neighbours.
    std::vector<vec3>& position = scratch.position;
    std::vector<vec3>& normal = scratch.normal;
    position.resize(n);
    normal.resize(n);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i)
            if (valid[i]) {
                position[i] = grid.voxelFromWorld(g.samples[i].surface.position);
                normal[i] = g.samples[i].surface.n;
            }
    });
    tbb::parallel_for(tbb::blocked_range<int>(0, g.height, 8), [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y < r.end(); ++y) {
            const int v0 = std::max(0, y - kRadius), v1 = std::min(g.height - 1, y + kRadius);
            for (int x = 0; x < g.width; ++x) {
                const int u0 = std::max(0, x - kRadius), u1 = std::min(g.width - 1, x + kRadius);
                for (int s = 0; s < spp; ++s) {
                    const size_t i = size_t(y) * row + size_t(x) * size_t(spp) + size_t(s);
                    if (!valid[i]) continue;
                    const vec3 p = position[i], pn = normal[i];
                    vec3 sum(0.0f);
                    float total = 0.0f;
                    for (int v = v0; v <= v1; ++v) {
                        const float wy = kTap[v - y + kRadius];
                        for (int u = u0; u <= u1; ++u) {
                            const size_t j = size_t(v) * row + size_t(u) * size_t(spp) + size_t(s);
                            if (!valid[j]) continue;
                            const float w = wy * kTap[u - x + kRadius] *
                                            surfaceAffinity(p, pn, position[j], normal[j]);
                            sum += w * value[j];
                            total += w;
                        }
                    }
                    out[i] = sum / total;  // the sample itself has affinity 1: total ≥ ¼
                }
            }
        }
    });
}

void filterLowResolution(LowResGather& low, IndirectFilterScratch& scratch) {
    // Every sample reads its neighbours' unfiltered values: from a copy.
    scratch.low.assign(low.samples.begin(), low.samples.end());
    const std::vector<LowResSample>& in = scratch.low;
    tbb::parallel_for(tbb::blocked_range<int>(0, low.height, 8), [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y < r.end(); ++y) {
            const int v0 = std::max(0, y - kLowRadius), v1 = std::min(low.height - 1, y + kLowRadius);
            for (int x = 0; x < low.width; ++x) {
                const LowResSample& here = in[size_t(y) * size_t(low.width) + size_t(x)];
                if (!here.valid) continue;
                const int u0 = std::max(0, x - kLowRadius), u1 = std::min(low.width - 1, x + kLowRadius);
                vec3 sum(0.0f);
                float extra = 0.0f, total = 0.0f;
                for (int v = v0; v <= v1; ++v)
                    for (int u = u0; u <= u1; ++u) {
                        const LowResSample& there = in[size_t(v) * size_t(low.width) + size_t(u)];
                        if (!there.valid) continue;
                        const float w =
                                kLowTap[v - y + kLowRadius] * kLowTap[u - x + kLowRadius] *
                                surfaceAffinity(here.position, here.normal, there.position, there.normal);
                        sum += w * there.value;
                        extra += w * there.extra;
                        total += w;
                    }
                LowResSample& out = low.samples[size_t(y) * size_t(low.width) + size_t(x)];
                out.value = sum / total;  // the sample itself has affinity 1: total ≥ ¼
                out.extra = extra / total;
            }
        }
    });
}

}  // namespace vct
