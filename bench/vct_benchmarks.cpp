// Per-stage throughput of the voxel cone tracing pipeline on the built-in Cornell box
// (scene/cornell_box.cpp), at R = 64 and 128, through the public APIs. Each benchmark is one stage:
//
//   Voxelize        voxelize()                                       fragments/s
//   OctreeBuild     buildOctreeStructure() + writeLeafBricks()        nodes/s
//   Filter          filterOctree(All): the geometry and the light     nodes/s
//   FilterLight     filterOctree(Light): what a frame re-filters      nodes/s
//   Inject          injectDeltaLights(): the point light's 6 faces    photons/s
//   GatherDiffuse   6 cones of 60° per pixel of a 128×128 G-buffer    pixels/s, cone_samples/s
//                   (traceCones: the cones in SIMD lanes, as the renderer)
//   GatherGlossy    one Phong-100 cone per pixel (mirror direction)   pixels/s, cone_samples/s
//   AO              renderVctFrame with aoOnly (the AO gather alone)  pixels/s
//   SecondBounce    renderVctFrame with 2 bounces: its "bounce" stage cells/s (manual time)
//   VctFrame        G-buffer + renderVctFrame, light re-filtered     pixels/s
//
// The box has no glossy material; GatherGlossy traces the cone at every pixel all the same. The
// gathers mirror render/vct.cpp (cone origin 2 cells off the surface, the same cone options) and
// run on all TBB threads, like the renderer. Not run by CTest: build/.../bench/vct_benchmarks.
#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "vct/cone/cone_batch.h"
#include "vct/cone/cone_trace.h"
#include "vct/core/check.h"
#include "vct/filter/mipmap.h"
#include "vct/inject/inject.h"
#include "vct/octree/octree.h"
#include "vct/render/camera.h"
#include "vct/render/gbuffer.h"
#include "vct/render/lights.h"
#include "vct/render/ray_scene.h"
#include "vct/render/vct.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

constexpr int kGatherSize = 128;        // G-buffer width and height of the gathers and the frame
constexpr float kConeOriginOffset = 2;  // cells, as render/vct.cpp

// One scene and, per R, a VctState whose octree holds the injected light (one frame rendered).
struct Fixture {
    Scene scene;
    std::unique_ptr<const RayScene> rays;
    std::unique_ptr<const LightSampler> lights;
    GBuffer g;
    VctState state;
    ConeOptions cones;  // in cells, as render/vct.cpp's coneOptions
};

Fixture& fixture(int r) {
    static std::map<int, std::unique_ptr<Fixture>> cache;
    std::unique_ptr<Fixture>& f = cache[r];
    if (f) return *f;
    f = std::make_unique<Fixture>();
    f->scene = makeCornellBox();
    f->rays = std::make_unique<const RayScene>(f->scene);
    f->lights = std::make_unique<const LightSampler>(*f->rays);
    Result<CameraFrame> camera = makeCameraFrame(f->scene.camera, kGatherSize, kGatherSize);
    VCT_CHECK(camera.ok());
    f->g = renderGBuffer(*f->rays, *camera, 1, 1);
    VctOptions vo;
    vo.voxelResolution = r;
    Result<VctState> state = buildVctState(f->scene, vo);
    VCT_CHECK(state.ok());
    f->state = std::move(state).value();
    Result<Image> frame = renderVctFrame(f->state, *f->rays, *f->lights, f->g);
    VCT_CHECK(frame.ok());
    const VoxelGrid& grid = f->state.grid;
    const float cellsPerMetre = float(grid.resolution) / grid.size;
    f->cones.stepFactor = vo.cones.stepFactor;
    f->cones.maxDistance = vo.cones.maxDistance > 0.0f ? vo.cones.maxDistance * cellsPerMetre : 0.0f;
    f->cones.anisotropic = vo.cones.anisotropic;
    f->cones.aoFalloff = 8.0f / grid.size / cellsPerMetre;
    return *f;
}

benchmark::Counter rate(double total) {
    return benchmark::Counter(total, benchmark::Counter::kIsRate);
}

void Voxelize(benchmark::State& st) {
    Fixture& f = fixture(int(st.range(0)));
    double fragments = 0.0;
    for (auto _ : st) {
        Voxelization v = voxelize(f.scene, f.state.grid);
        fragments += double(v.fragments);
        benchmark::DoNotOptimize(v.cells.data());
    }
    st.counters["fragments/s"] = rate(fragments);
    st.counters["cells"] = double(f.state.voxels.cells.size());
}

void OctreeBuild(benchmark::State& st) {
    Fixture& f = fixture(int(st.range(0)));
    OctreeOptions oo;
    oo.anisotropic = f.state.options.cones.anisotropic;
    double nodes = 0.0;
    for (auto _ : st) {
        Result<Octree> o = buildOctreeStructure(f.state.voxels, oo);
        VCT_CHECK(o.ok());
        writeLeafBricks(*o, f.state.voxels);
        nodes += double(o->nodes.size());
        benchmark::DoNotOptimize(o->bricks.surface.data());
    }
    st.counters["nodes/s"] = rate(nodes);
    st.counters["nodes"] = double(f.state.octree.nodes.size());
}

// In place: filtering again from the same leaves gives the same bits.
void filterBenchmark(benchmark::State& st, FilterAttributes what) {
    Fixture& f = fixture(int(st.range(0)));
    double nodes = 0.0;
    for (auto _ : st) {
        filterOctree(f.state.octree, what);
        nodes += double(f.state.octree.nodes.size());
    }
    st.counters["nodes/s"] = rate(nodes);
}
void Filter(benchmark::State& st) {
    filterBenchmark(st, FilterAttributes::All);
}
void FilterLight(benchmark::State& st) {
    filterBenchmark(st, FilterAttributes::Light);
}

void Inject(benchmark::State& st) {
    Fixture& f = fixture(int(st.range(0)));
    double photons = 0.0, splatted = 0.0;
    for (auto _ : st) {
        InjectionStats s;
        std::vector<CellLight> light = injectDeltaLights(*f.rays, f.state.voxels, InjectionOptions{}, &s);
        photons += double(s.photons);
        splatted += double(s.splatted);
        benchmark::DoNotOptimize(light.data());
    }
    st.counters["photons/s"] = rate(photons);
    st.counters["splatted/s"] = rate(splatted);
}

// Cones from every G-buffer hit: the diffuse set (cosine-weighted, around the normal) or one
// glossy cone along the mirror direction. Returns the octree lookups; counts the pixels.
uint64_t gather(const Fixture& f, bool glossy, uint64_t& pixels) {
    const ConeSet set = coneSet(f.state.options.cones.diffuseCones);
    const float diffuseTan = std::tan(glm::radians(f.state.options.cones.apertureDeg * 0.5f));
    const float glossyTan = glossyConeTanHalf(100.0f);
    ConeOptions co = f.cones;
    co.lateralTaps = glossy;
    // The diffuse cones go through traceCones as the renderer's do (a row's cones in one batch,
    // cone-major); the glossy one is a single traceCone per pixel, as there.
    const TopNodes top = topNodes(f.state.octree);
    std::atomic<uint64_t> samples{0}, hits{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, f.g.height), [&](const tbb::blocked_range<int>& rows) {
        uint64_t localSamples = 0, localHits = 0;
        vec3 sum(0.0f);
        std::vector<ConeQuery> queries;
        std::vector<ConeResult> results;
        std::vector<int> row;  // the row's pixels that hit
        for (int y = rows.begin(); y < rows.end(); ++y) {
            row.clear();
            for (int x = 0; x < f.g.width; ++x)
                if (f.g.at(x, y, 0).hit) row.push_back(x);
            localHits += row.size();
            if (!glossy) queries.resize(row.size() * set.dirs.size());
            for (size_t i = 0; i < row.size(); ++i) {
                const GSample& gs = f.g.at(row[i], y, 0);
                const vec3 n = gs.surface.n;
                const vec3 p = f.state.grid.voxelFromWorld(gs.surface.position);
                const vec3 origin = p + n * kConeOriginOffset;
                const ConeSurface surface{p, n};
                if (glossy) {
                    const vec3 wo = -gs.viewDir;
                    const vec3 refl = glm::normalize(2.0f * glm::dot(wo, n) * n - wo);
                    const ConeResult r = traceCone(f.state.octree, origin, refl, glossyTan, co, &surface);
                    sum += r.radiance;
                    localSamples += r.samples;
                    continue;
                }
                vec3 t, b;
                makeBasis(n, t, b);
                for (size_t k = 0; k < set.dirs.size(); ++k) {
                    const vec3 d = glm::normalize(set.dirs[k].x * t + set.dirs[k].y * b + set.dirs[k].z * n);
                    queries[k * row.size() + i] = ConeQuery{origin, d, surface};
                }
            }
            if (glossy) continue;
            results.resize(queries.size());
            traceCones(f.state.octree, top, queries, diffuseTan, co, results);
            for (size_t q = 0; q < results.size(); ++q) {
                sum += set.weights[q / row.size()] * results[q].radiance;
                localSamples += results[q].samples;
            }
        }
        benchmark::DoNotOptimize(sum);
        samples += localSamples;
        hits += localHits;
    });
    pixels = hits.load();
    return samples.load();
}

void gatherBenchmark(benchmark::State& st, bool glossy) {
    Fixture& f = fixture(int(st.range(0)));
    double samples = 0.0, pixels = 0.0;
    for (auto _ : st) {
        uint64_t p = 0;
        samples += double(gather(f, glossy, p));
        pixels += double(p);
    }
    st.counters["pixels/s"] = rate(pixels);
    st.counters["cone_samples/s"] = rate(samples);
}
void GatherDiffuse(benchmark::State& st) {
    gatherBenchmark(st, false);
}
void GatherGlossy(benchmark::State& st) {
    gatherBenchmark(st, true);
}

void AO(benchmark::State& st) {
    Fixture& f = fixture(int(st.range(0)));
    f.state.options.aoOnly = true;  // the frame is the AO gather alone: no light, no direct
    double pixels = 0.0;
    for (auto _ : st) {
        Result<Image> image = renderVctFrame(f.state, *f.rays, *f.lights, f.g);
        VCT_CHECK(image.ok());
        pixels += double(f.g.width) * double(f.g.height);
    }
    f.state.options.aoOnly = false;
    st.counters["pixels/s"] = rate(pixels);
}

// A frame with two bounces; the time is its "bounce" stage (the octree's light written and
// filtered, then the voxel-space gather from every cell, both hemispheres).
void SecondBounce(benchmark::State& st) {
    Fixture& f = fixture(int(st.range(0)));
    f.state.options.bounces = 2;
    double cells = 0.0;
    for (auto _ : st) {
        // A frame whose light holds still injects nothing and so gathers no bounce: forget it.
        f.state.lastLight.clear();
        f.state.injectionCache.forgetLights();
        StageTimes times;
        Result<Image> image = renderVctFrame(f.state, *f.rays, *f.lights, f.g, &times);
        VCT_CHECK(image.ok());
        st.SetIterationTime(times["bounce"] * 1e-3);
        cells += double(f.state.voxels.cells.size());
    }
    f.state.options.bounces = 1;
    st.counters["cells/s"] = rate(cells);
}

// What `vct bench --mode vct` times: the G-buffer and a frame that re-filters all the light (as
// after a moving light).
void VctFrame(benchmark::State& st) {
    Fixture& f = fixture(int(st.range(0)));
    Result<CameraFrame> camera = makeCameraFrame(f.scene.camera, kGatherSize, kGatherSize);
    VCT_CHECK(camera.ok());
    double pixels = 0.0;
    for (auto _ : st) {
        f.state.lastLight.clear();  // as vct bench: as if the light had moved
        f.state.injectionCache.forgetLights();
        const GBuffer g = renderGBuffer(*f.rays, *camera, 1, 1);
        Result<Image> image = renderVctFrame(f.state, *f.rays, *f.lights, g);
        VCT_CHECK(image.ok());
        pixels += double(g.width) * double(g.height);
    }
    st.counters["pixels/s"] = rate(pixels);
}

// Real time: the stages run on all TBB threads, so the rates are per second of wall time.
#define VCT_STAGE(fn) BENCHMARK(fn)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond)->UseRealTime()
VCT_STAGE(Voxelize);
VCT_STAGE(OctreeBuild);
VCT_STAGE(Filter);
VCT_STAGE(FilterLight);
VCT_STAGE(Inject);
VCT_STAGE(GatherDiffuse);
VCT_STAGE(GatherGlossy);
VCT_STAGE(AO);
BENCHMARK(SecondBounce)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond)->UseManualTime();
VCT_STAGE(VctFrame);

}  // namespace
}  // namespace vct

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::AddCustomContext("scene", "built-in Cornell box, gathers on a 128x128 G-buffer");
    benchmark::AddCustomContext("tbb_threads", std::to_string(tbb::this_task_arena::max_concurrency()));
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
