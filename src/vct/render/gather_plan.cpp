// The camera gather's plan (render/gather_plan.h): the per-pixel part of the paper's final gather
// (§5, diffuse cones per visible surface point) that the light does not change.
#include "vct/render/gather_plan.h"

#include <algorithm>

#include "vct/cone/cone_trace.h"

namespace vct {
namespace {

// Whether a pixel's sample at q with unit normal m takes the diffuse light of another of its
// samples, at p with unit normal n, in the interactive setting (a gather at 1/scale of the
// resolution, upsampled): both on one surface — normals within 8°, q within a quarter cell of
// p's tangent plane and within a cell of p. The upsampling weighs the same low-resolution samples
// for both, by a plane distance within a cell and normals within 60°, so each would get nearly
// the same light (on Sponza at 4 and 8 samples per pixel the image's error against the path
// tracer is the same to 4 digits), and a pixel's samples are upsampled once per surface it shows
// instead of once each.
bool sharesLight(vec3 p, vec3 n, vec3 q, vec3 m) {
    constexpr float kMinCos = 0.99f, kPlaneCells = 0.25f, kDistanceCells = 1.0f;
    const vec3 d = q - p;
    return glm::dot(n, m) >= kMinCos && std::abs(glm::dot(n, d)) <= kPlaneCells &&
           glm::dot(d, d) <= kDistanceCells * kDistanceCells;
}

}  // namespace

void BlockPlan::clear() {
    pixelGroups.clear();
    groups.clear();
    taps.clear();
    points.clear();
    normals.clear();
    starts.clear();
    pointSamples.clear();
    glossy.clear();
    open.clear();
}

void planLowResolution(const GBuffer& g, const VoxelGrid& grid, int X0, int X1, int Y0, int Y1,
                       LowResGather& low) {
    for (int Y = Y0; Y < Y1; ++Y)
        for (int X = X0; X < X1; ++X) {
            LowResSample& ls = low.samples[size_t(Y) * size_t(low.width) + size_t(X)];
            const ivec2 px = low.fullPixel(X, Y, g.width, g.height);
            const GSample& gs = g.at(px.x, px.y, 0);
            ls = LowResSample{};
            if (!gs.hit) continue;
            ls.position = grid.voxelFromWorld(gs.surface.position);
            ls.normal = gs.surface.n;
            ls.valid = true;
        }
}

void planBlock(const GBuffer& g, const VoxelGrid& grid, const LowResGather& low, const GatherPlanKey& key,
               int x0, int x1, int y0, int y1, BlockPlan& out) {
    out.clear();
    const int spp = g.samplesPerPixel;
    struct First {
        uint32_t group;
        vec3 p, n;
    };
    thread_local std::vector<First> firsts;  // the pixel's surfaces so far (memory kept per thread)
    const size_t pixels = size_t(x1 - x0) * size_t(y1 - y0);
    out.pixelGroups.resize(pixels + 1);
    out.open.resize(pixels);
    uint32_t pixel = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x, ++pixel) {
            out.pixelGroups[pixel] = uint32_t(out.groups.size());
            uint32_t open = 0;
            firsts.clear();
            for (int s = 0; s < spp; ++s) {
                const GSample& gs = g.at(x, y, s);
                if (!gs.hit) {
                    ++open;
                    continue;
                }
                const SurfacePoint& sp = gs.surface;
                if (key.haveOctree && !key.aoOnly && maxComponent(sp.specular) > 0.0f)
                    out.glossy.push_back(pixel * uint32_t(spp) + uint32_t(s));
                // A sample of albedo 0 reflects none of the gathered light (even where AO darkens
                // it, ConeSettings::aoStrength): it does not gather.
                const bool diffuse = key.haveOctree && (key.aoOnly || maxComponent(sp.albedo) > 0.0f);
                if (!diffuse) {
                    ++open;
                    continue;
                }
                const vec3 weight = key.aoOnly ? vec3(1.0f) : sp.albedo;
                const vec3 p = grid.voxelFromWorld(sp.position);
                if (key.scale > 1) {
                    // With the gather at a lower resolution, a pixel's samples on one surface take
                    // the light of the first of them.
                    const auto first = std::find_if(firsts.begin(), firsts.end(), [&](const First& f) {
                        return sharesLight(f.p, f.n, p, sp.n);
                    });
                    if (first != firsts.end()) {
                        out.groups[first->group].weight += weight;
                        continue;
                    }
                    firsts.push_back({uint32_t(out.groups.size()), p, sp.n});
                    const UpsampleTaps taps = upsampleTaps(low, x, y, p, sp.n);
                    if (taps.ok()) {
                        out.groups.push_back({weight, uint32_t(out.taps.size())});
                        out.taps.push_back(taps);
                        continue;
                    }
                }
                out.groups.push_back({weight, kGatheredSource | uint32_t(out.points.size())});
                out.points.push_back(p);
                out.normals.push_back(sp.n);
                out.starts.push_back(interleavedConeStart(uint32_t(x), uint32_t(y), uint32_t(s)));
                out.pointSamples.push_back(pixel * uint32_t(spp) + uint32_t(s));
            }
            out.open[pixel] = open;
        }
    out.pixelGroups[pixels] = uint32_t(out.groups.size());
}

}  // namespace vct
