// The diffuse indirect light's filter at full resolution (--mode vct, --mode ao; paper §5's final
// gather). The cones of neighbouring pixels start at interleaved distances (cone/cone_trace.h,
// interleavedConeStart: a 4×4 pattern), which spreads the near-surface samples' aliasing into
// a fine pattern; each sample's gathered value is then averaged with the same sample of the 5×5
// pixels around it that lie on its surface (surfaceAffinity), the window weighted (½, 1, 1, 1, ½)
// per axis so that each of the pattern's 16 starts weighs the same: on a flat surface the result is
// the march averaged over all of them, with no grain, and edges are kept.
//
// Values are per G-buffer sample (GBuffer::at order), positions from the G-buffer in voxel units.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "vct/core/math.h"
#include "vct/render/gbuffer.h"
#include "vct/render/upsample.h"
#include "vct/voxelize/voxelize.h"

namespace vct {

/// The filters' working memory, kept by the caller from frame to frame (fresh memory every frame
/// would be page faults every frame).
struct IndirectFilterScratch {
    std::vector<vec3> position, normal;  // per G-buffer sample: voxel units, unit
    std::vector<LowResSample> low;       // the low-resolution samples before the filter
};

/// out[i] for every sample i with valid[i]: the filtered value[i] (the others are left as they are).
/// value, valid and out hold g.samples.size() entries; out must not alias value.
void filterIndirect(const GBuffer& g, const VoxelGrid& grid, std::span<const vec3> value,
                    std::span<const uint8_t> valid, std::span<vec3> out, IndirectFilterScratch& scratch);

/// The same over a low-resolution gather (the interactive setting, render/upsample.h), whose
/// starts follow a 2×2 pattern (interleavedConeStart of the pixel's coordinates mod 2): each valid
/// sample's value and extra channel averaged with the valid samples of the 3×3 low-resolution
/// pixels around it on its surface, weighted (½, 1, ½) per axis, before the upsampling reads them.
/// In place.
void filterLowResolution(LowResGather& low, IndirectFilterScratch& scratch);

}  // namespace vct
