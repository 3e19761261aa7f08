// Joint bilateral upsampling of a low-resolution gather (render/upsample.h).
#include "vct/render/upsample.h"

#include <algorithm>
#include <cmath>

namespace vct {

void LowResGather::resize(int fullWidth, int fullHeight, int s) {
    scale = s;
    width = (fullWidth + s - 1) / s;
    height = (fullHeight + s - 1) / s;
    samples.assign(size_t(width) * size_t(height), LowResSample{});
}

ivec2 LowResGather::fullPixel(int X, int Y, int fullWidth, int fullHeight) const {
    return ivec2(std::min(X * scale + scale / 2, fullWidth - 1),
                 std::min(Y * scale + scale / 2, fullHeight - 1));
}

UpsampleTaps upsampleTaps(const LowResGather& low, int x, int y, vec3 p, vec3 n) {
    // Low-resolution coordinates of the pixel centre; its four nearest low-resolution samples.
    const float s = float(low.scale);
    const float fx = (float(x) + 0.5f) / s - 0.5f, fy = (float(y) + 0.5f) / s - 0.5f;
    const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
    const float tx = fx - float(x0), ty = fy - float(y0);
    UpsampleTaps out;
    int used = 0;
    for (int dy = 0; dy <= 1; ++dy)
        for (int dx = 0; dx <= 1; ++dx) {
            const int X = std::clamp(x0 + dx, 0, low.width - 1), Y = std::clamp(y0 + dy, 0, low.height - 1);
            const uint32_t i = uint32_t(Y) * uint32_t(low.width) + uint32_t(X);
            const LowResSample& ls = low.samples[i];
            if (!ls.valid) continue;
            const float affinity = surfaceAffinity(p, n, ls.position, ls.normal);
            if (affinity == 0.0f) continue;
            const float w = (dx ? tx : 1.0f - tx) * (dy ? ty : 1.0f - ty) * affinity + 1e-6f;
            out.index[used] = i;
            out.weight[used++] = w;
            out.total += w;
        }
    return out;
}

Upsampled upsample(const LowResGather& low, const UpsampleTaps& taps) {
    Upsampled out;
    for (int k = 0; k < 4; ++k) {
        if (taps.weight[k] == 0.0f) continue;
        const LowResSample& ls = low.samples[taps.index[k]];
        out.value += taps.weight[k] * ls.value;
        out.extra += taps.weight[k] * ls.extra;
    }
    out.value /= taps.total;
    out.extra /= taps.total;
    return out;
}

}  // namespace vct
