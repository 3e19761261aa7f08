// The camera gather's plan (render/vct.cpp, renderVctFrame): for each pixel of the G-buffer, which
// of its samples gather diffuse light at full resolution, which take it upsampled from the
// low-resolution gather (render/upsample.h) and from which of its samples, which of the pixel's
// samples share one surface's light, and which trace a glossy cone. All of it follows from the
// G-buffer and the voxel grid, none of it from the light, so a frame whose G-buffer is kept
// (GBuffer::holds) may keep its plan too: its camera gather is then the cones and a weighted sum
// per pixel, reading no diffuse sample of the G-buffer. The frame keeps it in the interactive
// setting only (a gather at a lower resolution: render/vct.cpp).
//
// Space: points in voxel units (cells). The image is planned in blocks of kPlanBlock² pixels, the
// batches of the full-resolution gather (neighbouring samples' cones share bricks).
#pragma once

#include <cstdint>
#include <vector>

#include "vct/core/math.h"
#include "vct/render/gbuffer.h"
#include "vct/render/indirect_filter.h"
#include "vct/render/upsample.h"
#include "vct/voxelize/voxelize.h"

namespace vct {

inline constexpr int kPlanBlock = 8;

/// What a plan was made for: the same key, the same plan.
struct GatherPlanKey {
    uint64_t gbuffer = 0;  // GBuffer::generation; 0 (not from renderGBuffer) is never kept
    vec3 gridOrigin{0.0f};
    float gridSize = 0.0f;
    int gridResolution = 0;
    int scale = 1;            // the low-resolution gather's 1/scale (1: every sample gathered)
    bool aoOnly = false;      // --mode ao: every surface sample gathers, its weight 1 (else its albedo)
    bool haveOctree = false;  // without one nothing gathers
    bool operator==(const GatherPlanKey&) const = default;
};

/// The samples of a pixel that take one light: the sum of their albedos (--mode ao: their count)
/// and where the light comes from.
struct PlanGroup {
    vec3 weight{0.0f};
    uint32_t source = 0;  // kGatheredSource | index into BlockPlan::points, else into BlockPlan::taps
};
inline constexpr uint32_t kGatheredSource = 1u << 31;

struct BlockPlan {
    std::vector<uint32_t> pixelGroups;  // per pixel of the block (row-major) its first group, then the end
    std::vector<PlanGroup> groups;
    std::vector<UpsampleTaps> taps;
    std::vector<vec3> points, normals;   // the block's full-resolution gathers: points, unit normals,
    std::vector<float> starts;           // their cones' first sample (interleavedConeStart, cone_trace.h)
    std::vector<uint32_t> pointSamples;  // their samples: (pixel in block)·spp + s
    std::vector<uint32_t> glossy;        // samples with a specular lobe: (pixel in block)·spp + s, ascending
    std::vector<uint32_t> open;  // per pixel: samples that gather nothing (--mode ao counts them open)

    void clear();
};

struct GatherPlan {
    GatherPlanKey key;  // what it holds
    LowResGather low;   // scale > 1: the low-resolution samples' positions and normals (values: per frame)
    int blocksX = 0, blocksY = 0;
    std::vector<BlockPlan> blocks;  // row-major
    // Per frame, with scale 1: each G-buffer sample's gathered value, whether it has one, and the
    // value filtered (render/indirect_filter.h); kept for their memory.
    std::vector<vec3> indirect, filtered;
    std::vector<uint8_t> indirectValid;
    IndirectFilterScratch filterScratch;

    bool holds(const GatherPlanKey& k) const { return k.gbuffer != 0 && k == key; }
};

/// The low-resolution gather's samples [X0, X1) × [Y0, Y1) (their positions and normals), `low`
/// resized for the G-buffer (LowResGather::resize): low-resolution pixel (X, Y) at the first
/// sample of the full-resolution pixel it stands for (LowResGather::fullPixel).
void planLowResolution(const GBuffer& g, const VoxelGrid& grid, int X0, int X1, int Y0, int Y1,
                       LowResGather& low);

/// The plan of pixels [x0, x1) × [y0, y1) into `out` (its memory re-used), with `low` planned
/// (planLowResolution) when key.scale > 1.
void planBlock(const GBuffer& g, const VoxelGrid& grid, const LowResGather& low, const GatherPlanKey& key,
               int x0, int x1, int y0, int y1, BlockPlan& out);

}  // namespace vct
