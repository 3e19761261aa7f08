#include "vct/render/vct.h"

#include <atomic>
#include <bit>
#include <chrono>
#include <span>
#include <utility>

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "vct/cone/cone_batch.h"
#include "vct/cone/cone_trace.h"
#include "vct/core/check.h"
#include "vct/filter/mipmap.h"
#include "vct/inject/inject.h"
#include "vct/render/direct.h"
#include "vct/render/indirect_filter.h"
#include "vct/render/upsample.h"

namespace vct {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// Offset of a cone origin from the surface along its normal, in cells. A surface's own voxels
// spread a cell on each side of it (corner samples box-filter the cells), more where a slanted
// surface is voxelized as a staircase; measured on the Cornell box against the path tracer, the
// indirect error falls from 1 to 2 cells and little after, while a larger offset lets cones start
// beyond thin walls.
constexpr float kConeOriginOffset = 2.0f;

struct GatherResult {
    vec3 radiance{0.0f};
    vec3 emissionAndSky{0.0f};
    float occlusion = 0.0f;
    vec3 sky{0.0f};  // the sky seen through the cones (with `sky`)
    uint32_t lookups = 0;
};

// A batch's cone queries and results, kept for the next batch of the same thread.
struct GatherBuffers {
    std::vector<ConeQuery> queries;
    std::vector<ConeResult> results;
};

// Cosine-weighted diffuse gathers at voxel-space points with unit normals: out[i] for
// (points[i], normals[i]), its cones starting starts[i] cells out (cone/march.h). The cones of all of them
// are traced together (cone_batch.h: a SIMD lane per cone), so that a batch of a few hundred cones keeps the
// lanes full; cone-major, so that neighbouring lanes hold one cone direction of neighbouring samples, which
// read the same bricks (measured faster than sample-major).
void gatherDiffuse(const Octree& o, const TopNodes& top, const ConeSet& cones, std::span<const vec3> points,
                   std::span<const vec3> normals, std::span<const float> starts, float tanHalf,
                   const ConeOptions& co, const LightSampler* sky, GatherBuffers& buffers,
                   std::span<GatherResult> out) {
    VCT_CHECK_EQ(points.size(), normals.size());
    VCT_CHECK_EQ(points.size(), starts.size());
    VCT_CHECK_EQ(points.size(), out.size());
    const size_t perSample = cones.dirs.size();
    buffers.queries.resize(points.size() * perSample);
    buffers.results.resize(points.size() * perSample);
    for (size_t i = 0; i < points.size(); ++i) {
        const vec3 n = normals[i];
        vec3 t, b;
        makeBasis(n, t, b);
        for (size_t k = 0; k < perSample; ++k) {
            ConeQuery& q = buffers.queries[k * points.size() + i];
            q.origin = points[i] + n * kConeOriginOffset;
            q.dir = glm::normalize(cones.dirs[k].x * t + cones.dirs[k].y * b + cones.dirs[k].z * n);
            q.surface = ConeSurface{points[i], n, starts[i]};
        }
    }
    traceCones(o, top, buffers.queries, tanHalf, co, buffers.results);
    for (size_t i = 0; i < points.size(); ++i) {
        GatherResult g;
        for (size_t k = 0; k < perSample; ++k) {
            const ConeResult& r = buffers.results[k * points.size() + i];
            g.radiance += cones.weights[k] * r.radiance;
            g.occlusion += cones.weights[k] * r.occlusion;
            g.lookups += r.samples;
            if (sky) {
                const vec3 d = buffers.queries[k * points.size() + i].dir;
                const vec3 seen = cones.weights[k] * (1.0f - r.opacity) * sky->environment(d);
                g.sky += seen;
                g.emissionAndSky += cones.weights[k] * r.emission + seen;
            }
        }
        out[i] = g;
    }
}

// The glossy light of a G-buffer sample: one cone along the mirror direction (its aperture from
// the Phong exponent) from `start` cells out, the sky beyond its opacity with `sky`, times the
// specular colour. Adds the cone's octree lookups to `lookups`.
vec3 glossyLight(const Octree& octree, const VoxelGrid& grid, const GSample& gs, float start,
                 const ConeOptions& co, const LightSampler* sky, uint64_t& lookups) {
    const SurfacePoint& sp = gs.surface;
    const vec3 p = grid.voxelFromWorld(sp.position);
    const vec3 wo = -gs.viewDir;
    const vec3 refl = glm::normalize(2.0f * glm::dot(wo, sp.n) * sp.n - wo);
    const ConeSurface surface{p, sp.n, start};
    const ConeResult cr = traceCone(octree, p + sp.n * kConeOriginOffset, refl,
                                    glossyConeTanHalf(sp.exponent), co, &surface);
    lookups += cr.samples;
    const vec3 seen = sky ? cr.radiance + (1.0f - cr.opacity) * sky->environment(refl) : cr.radiance;
    // Normalized Phong: ∫ f cos dω over the lobe ≈ cos θ_r·(n+2)/(n+1).
    return sp.specular * seen *
           (std::max(0.0f, glm::dot(sp.n, refl)) * (sp.exponent + 2.0f) / (sp.exponent + 1.0f));
}

// The diffuse light (radiance, occlusion) of a plan's group: its block's full-resolution gather,
// or upsampled from the low-resolution one.
Upsampled groupLight(const PlanGroup& group, const BlockPlan& bp, const std::vector<GatherResult>& gathered,
                     const LowResGather& low) {
    if (!(group.source & kGatheredSource)) return upsample(low, bp.taps[group.source]);
    const GatherResult& gr = gathered[group.source & ~kGatheredSource];
    return {gr.radiance, gr.occlusion};
}

// The 8×8 blocks of an image range (a range of the partitioner can be larger than its grain):
// a block's cones are one batch, and neighbouring samples' cones share bricks.
template <typename Range, typename Fn>
void forEachBlock(const Range& r, Fn&& fn) {
    for (int y0 = r.rows().begin(); y0 < r.rows().end(); y0 += kPlanBlock)
        for (int x0 = r.cols().begin(); x0 < r.cols().end(); x0 += kPlanBlock)
            fn(x0, std::min(x0 + kPlanBlock, r.cols().end()), y0, std::min(y0 + kPlanBlock, r.rows().end()));
}

// A voxel-space gather at every cell: the light albedo × gathered light that each cell adds to its
// radiance (premultiplied, lightDir = opacity × the side it is gathered on). `emitters` gathers
// emission and sky (the first bounce of those lights), else voxel radiance. Surfaces are two-sided
// and a cell's averaged normal may face either way, so both hemispheres are gathered and the
// brighter one is the cell's lit side (one radiance per cell: the side that receives more light is
// the one that shows it).
std::vector<CellLight> voxelBounce(const Octree& o, const Voxelization& voxels, const ConeSet& cones,
                                   float tanHalf, const ConeOptions& co, const LightSampler& lights,
                                   bool emitters) {
    std::vector<CellLight> added(voxels.cells.size());
    const TopNodes top = topNodes(o);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, voxels.cells.size(), 64),
                      [&](const tbb::blocked_range<size_t>& r) {
                          // Both sides of every cell of the range in one batch of cones.
                          std::vector<size_t> gathered;
                          std::vector<vec3> points, normals;
                          std::vector<float> starts;
                          for (size_t c = r.begin(); c < r.end(); ++c) {
                              const VoxelCell& cell = voxels.cells[c];
                              if (cell.opacity <= 0.0f || maxComponent(cell.color) <= 0.0f) continue;
                              const float len = glm::length(cell.normal);
                              if (len < 1e-6f) continue;
                              const vec3 n = cell.normal / len;
                              const vec3 p = vec3(mortonDecode(cell.morton)) + 0.5f;
                              gathered.push_back(c);
                              for (const vec3 sideNormal : {n, -n}) {
                                  points.push_back(p);
                                  normals.push_back(sideNormal);
                                  starts.push_back(hashedConeStart(2 * uint64_t(c) + (starts.size() & 1)));
                              }
                          }
                          std::vector<GatherResult> sides(points.size());
                          GatherBuffers buffers;
                          gatherDiffuse(o, top, cones, points, normals, starts, tanHalf, co,
                                        emitters ? &lights : nullptr, buffers, sides);
                          for (size_t i = 0; i < gathered.size(); ++i) {
                              vec3 best(0.0f), bestSide = normals[2 * i];
                              for (size_t side = 2 * i; side < 2 * i + 2; ++side) {
                                  const vec3 e = emitters ? sides[side].emissionAndSky : sides[side].radiance;
                                  if (luminance(e) > luminance(best)) best = e, bestSide = normals[side];
                              }
                              // cell.color is opacity × albedo: the result is premultiplied like the
                              // radiance.
                              const VoxelCell& cell = voxels.cells[gathered[i]];
                              added[gathered[i]].radiance = cell.color * best;
                              added[gathered[i]].lightDir = cell.opacity * bestSide;
                          }
                      });
    return added;
}

// light += added, per cell: the added light's side joins the lit side, weighted by the radiance
// each brings. In parallel: a sky lights most cells. The added light direction is opacity × the
// unit side (voxelBounce), so the cell's opacity is its length, not read from the cell's 60-byte
// record (measured faster).
void addCellLight(const std::vector<CellLight>& added, std::vector<CellLight>& light) {
    VCT_CHECK_EQ(added.size(), light.size());
    tbb::parallel_for(
            tbb::blocked_range<size_t>(0, light.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
                for (size_t c = r.begin(); c < r.end(); ++c) {
                    if (maxComponent(added[c].radiance) <= 0.0f) continue;
                    const float opacity = glm::length(added[c].lightDir);
                    if (!(opacity > 0.0f)) {  // no side to join (voxelBounce gives one)
                        light[c].radiance += added[c].radiance;
                        continue;
                    }
                    const vec3 side = added[c].lightDir / opacity;
                    const float wOld = luminance(light[c].radiance), wNew = luminance(added[c].radiance);
                    const vec3 old =
                            glm::length(light[c].lightDir) > 0.0f ? glm::normalize(light[c].lightDir) : side;
                    const vec3 dir = wOld * old + wNew * side;
                    light[c].radiance += added[c].radiance;
                    if (glm::length(dir) > 0.0f) light[c].lightDir = opacity * glm::normalize(dir);
                }
            });
}

void addStageTimes(const StageTimes& from, StageTimes* to) {
    if (to)
        for (const auto& [stage, ms] : from) (*to)[stage] += ms;
}

// Cone options in cells from the metric options.
ConeOptions coneOptions(const VctOptions& options, const VoxelGrid& grid) {
    const float cellsPerMetre = float(grid.resolution) / grid.size;
    ConeOptions co;
    co.stepFactor = options.cones.stepFactor;
    co.maxDistance = options.cones.maxDistance > 0.0f ? options.cones.maxDistance * cellsPerMetre : 0.0f;
    co.anisotropic = options.cones.anisotropic;
    co.aoFalloff = (options.aoFalloff > 0.0f ? options.aoFalloff : 8.0f / grid.size) / cellsPerMetre;
    return co;
}

// The light of the cells of `from` moved onto the cells of `to` (both sorted by Morton code);
// cells new in `to` get none.
std::vector<CellLight> alignLight(const Voxelization& from, const std::vector<CellLight>& light,
                                  const Voxelization& to) {
    VCT_CHECK_EQ(from.cells.size(), light.size());
    std::vector<CellLight> out;
    out.reserve(to.cells.size());
    adviseHugePages(out.data(), out.capacity() * sizeof(CellLight));
    out.resize(to.cells.size());
    size_t i = 0;
    for (size_t j = 0; j < to.cells.size(); ++j) {
        while (i < from.cells.size() && from.cells[i].morton < to.cells[j].morton) ++i;
        if (i < from.cells.size() && from.cells[i].morton == to.cells[j].morton) out[j] = light[i];
    }
    return out;
}

// The same delta lights (what injection reads of them).
bool sameLights(const std::vector<Light>& a, const std::vector<Light>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
        if (!sameLight(a[i], b[i])) return false;
    return true;
}

float diffuseTanHalf(const VctOptions& options) {
    return std::tan(glm::radians(std::clamp(options.cones.apertureDeg, 1.0f, 179.0f) * 0.5f));
}

}  // namespace

ConeSet coneSet(int count) {
    ConeSet s;
    count = std::max(1, count);
    // Two cones cannot be a centre and a ring (one ring cone would lean to one side): two
    // opposite cones at 30° instead.
    const bool centre = count != 2;
    if (centre) {
        s.dirs.push_back(vec3(0, 0, 1));
        s.weights.push_back(1.0f);
    }
    const int ring = centre ? count - 1 : 2;
    const float theta = glm::radians(centre ? 60.0f : 30.0f);
    for (int k = 0; k < ring; ++k) {
        const float phi = kTwoPi * float(k) / float(ring);
        s.dirs.push_back(
                vec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)));
        s.weights.push_back(std::cos(theta));  // equal solid angles: weight ∝ cos θ
    }
    float sum = 0.0f;
    for (float w : s.weights) sum += w;
    for (float& w : s.weights) w /= sum;
    return s;
}

float glossyConeTanHalf(float exponent) {
    return std::clamp(std::sqrt(2.0f / (std::max(exponent, 0.0f) + 2.0f)), std::tan(glm::radians(0.5f)),
                      std::tan(glm::radians(40.0f)));
}

Result<VctState> buildVctState(const Scene& scene, const VctOptions& options, StageTimes* timesOut) {
    StageTimes times;
    auto t0 = Clock::now();
    Result<VoxelGrid> grid = makeVoxelGrid(scene, options.voxelResolution);
    if (!grid) return grid.error();
    OctreeOptions oo;
    oo.anisotropic = options.cones.anisotropic;
    oo.maxBytes = options.maxMemoryBytes;
    if (scene.hasDynamicMeshes()) {
        VctState state{.options = options, .grid = *grid};
        state.dynamicGeometry = true;
        Result<Voxelization> fixed = voxelize(scene, *grid, options.maxMemoryBytes, MeshSet::Static);
        if (!fixed) return fixed.error();
        Result<Voxelization> moving = voxelize(scene, *grid, options.maxMemoryBytes, MeshSet::Dynamic);
        if (!moving) return moving.error();
        state.staticVoxels = std::move(fixed).value();
        state.voxels = mergeVoxelizations(state.staticVoxels, *moving);
        times["voxelize"] = msSince(t0);
        t0 = Clock::now();
        const int leafLevel = std::countr_zero(unsigned(options.voxelResolution)) - 1;
        // Moving geometry takes the leaves' one-cell shell: no brick pops in as it moves.
        oo.shell = true;
        oo.reserve = dynamicReserve(*moving, leafLevel, state.reserveGrowth, oo.shell);
        Result<Octree> built = buildDynamicOctree(state.staticVoxels, *moving, state.voxels, oo);
        if (!built) return built.error();
        state.octree = std::move(built).value();
        times["build"] = msSince(t0);
        addStageTimes(times, timesOut);
        return state;
    }
    Result<Voxelization> voxelized = voxelize(scene, *grid, options.maxMemoryBytes);
    if (!voxelized) return voxelized.error();
    Voxelization voxels = std::move(voxelized).value();
    times["voxelize"] = msSince(t0);
    t0 = Clock::now();
    if (voxels.cells.empty()) {
        // Nothing to voxelize (no surface, or only zero-area triangles): no octree, no cones;
        // the frame is the direct light (the sky) alone, and AO is open everywhere.
        addStageTimes(times, timesOut);
        Octree none;
        none.grid = *grid;
        return VctState{
                .options = options, .grid = *grid, .voxels = std::move(voxels), .octree = std::move(none)};
    }
    Result<Octree> built = buildOctreeStructure(voxels, oo);
    if (!built) return built.error();
    writeLeafBricks(*built, voxels);
    filterOctree(*built, FilterAttributes::Geometry);  // no light yet
    times["build"] = msSince(t0);
    addStageTimes(times, timesOut);
    return VctState{
            .options = options, .grid = *grid, .voxels = std::move(voxels), .octree = std::move(*built)};
}

Status updateVctState(VctState& state, const Scene& now, StageTimes* timesOut) {
    if (!state.dynamicGeometry) return Ok{};
    StageTimes times;
    auto t0 = Clock::now();
    Result<Voxelization> moving = voxelize(now, state.grid, state.options.maxMemoryBytes, MeshSet::Dynamic);
    if (!moving) return moving.error();
    Voxelization merged = std::move(state.spareVoxels);
    mergeVoxelizations(state.staticVoxels, *moving, merged);
    times["voxelize"] = msSince(t0);
    t0 = Clock::now();
    std::vector<uint8_t> changed(state.octree.nodes.size(), 0);
    Result<DynamicUpdateStats> updated = updateDynamicOctree(state.octree, merged, *moving, changed);
    if (updated) {
        if (!state.lastLight.empty()) state.lastLight = alignLight(state.voxels, state.lastLight, merged);
        // geometryChanged accumulates until a frame filters it.
        if (state.geometryChanged.empty()) {
            state.geometryChanged = std::move(changed);
        } else {
            for (size_t n = 0; n < changed.size(); ++n) state.geometryChanged[n] |= changed[n];
        }
        state.lastUpdate = *updated;
    } else {
        // A reserve ran out (the object grew or reached more nodes): rebuild with twice the room.
        state.reserveGrowth *= 2.0f;
        OctreeOptions oo;
        oo.anisotropic = state.options.cones.anisotropic;
        oo.maxBytes = state.options.maxMemoryBytes;
        oo.shell = true;
        oo.reserve = dynamicReserve(*moving, state.octree.leafLevel, state.reserveGrowth, oo.shell);
        Result<Octree> rebuilt = buildDynamicOctree(state.staticVoxels, *moving, merged, oo);
        if (!rebuilt) return rebuilt.error();
        state.octree = std::move(rebuilt).value();
        state.lastLight.clear();
        state.geometryChanged.clear();
        state.lastUpdate = DynamicUpdateStats{};
        ++state.rebuilds;
    }
    state.spareVoxels = std::move(state.voxels);
    state.voxels = std::move(merged);
    state.injectionCache.clear();  // its photons name the old cells
    state.emitterLight.clear();    // the geometry that emitters and sky light has moved
    times["build"] = msSince(t0);
    addStageTimes(times, timesOut);
    return Ok{};
}

void forgetLastLight(VctState& state) {
    if (state.lastLight.empty()) return;
    if (state.injectionCache.spare.capacity() < state.lastLight.size())
        state.injectionCache.spare = std::move(state.lastLight);
    state.lastLight.clear();
}

Result<Image> renderVctFrame(VctState& state, const RayScene& rays, const LightSampler& lights,
                             const GBuffer& g, StageTimes* timesOut) {
    const VctOptions& options = state.options;
    const Voxelization& voxels = state.voxels;
    Octree& octree = state.octree;
    StageTimes times;
    const ConeOptions co = coneOptions(options, state.grid);
    ConeOptions glossyOptions = co;
    glossyOptions.lateralTaps = true;
    const ConeSet cones = coneSet(options.cones.diffuseCones);
    const float tanHalf = diffuseTanHalf(options);
    auto t0 = Clock::now();

    state.refilteredNodes = 0;
    const bool haveOctree = !octree.nodes.empty();
    // The geometry of an update (updateVctState) is filtered together with the light where
    // nothing reads the octree before; a voxel gather needs it filtered first.
    std::vector<uint8_t> changed = std::move(state.geometryChanged);
    state.geometryChanged.clear();
    bool geometryPending = !changed.empty();
    auto filterGeometry = [&] {
        if (!geometryPending) return;
        const auto tf = Clock::now();
        state.refilteredNodes += refilterChanged(octree, changed, FilterAttributes::All);
        times["filter"] += msSince(tf);
        geometryPending = false;
    };
    // Neither the geometry nor a light changed (a moving camera): the octree holds this frame's
    // light already.
    const bool lightHolds =
            !geometryPending && !state.lastLight.empty() &&
            state.emitterLight.size() ==
                    (lights.hasEmitters() || lights.hasEnvironment() ? voxels.cells.size() : 0) &&
            sameLights(state.injectionCache.lights, rays.scene().lights);
    if (haveOctree && !options.aoOnly && options.bounces >= 1 && !lightHolds) {
        t0 = Clock::now();
        InjectionOptions io;
        io.seed = options.seed;
        io.photonSpacing = options.cones.photonSpacing;
        // Lights that hold still keep their photons (InjectionCache) while the cells do.
        std::vector<CellLight> light =
                injectDeltaLights(rays, voxels, io, nullptr, &state.injectionCache, &state.litCells);
        times["inject"] = msSince(t0);
        bool litCellsHold = true;  // state.litCells are those of `light` (no light added since)
        if (lights.hasEmitters() || lights.hasEnvironment()) {
            // Emitters and sky light the static voxels the same way every frame: gathered once.
            if (state.emitterLight.empty()) {
                filterGeometry();
                t0 = Clock::now();
                state.emitterLight = voxelBounce(octree, voxels, cones, tanHalf, co, lights, true);
                times["inject_emitters_sky"] = msSince(t0);
            }
            addCellLight(state.emitterLight, light);
            litCellsHold = false;
        }
        // Each further bounce gathers the light of the bounce before it (the first: all of
        // `light`), which must be in the octree for the voxel gather; `light` sums them.
        std::vector<CellLight> previous;
        for (int b = 2; b <= options.bounces; ++b) {
            filterGeometry();
            t0 = Clock::now();
            writeLeafRadiance(octree, voxels, b == 2 ? light : previous);
            filterOctree(octree, FilterAttributes::Light);
            previous = voxelBounce(octree, voxels, cones, tanHalf, co, lights, false);
            addCellLight(previous, light);
            litCellsHold = false;
            times["bounce"] += msSince(t0);
            state.lastLight.clear();  // the octree no longer holds the last frame's light
        }
        t0 = Clock::now();
        const FilterAttributes what = geometryPending ? FilterAttributes::All : FilterAttributes::Light;
        if (state.lastLight.empty()) {
            writeLeafRadiance(octree, voxels, light, nullptr, nullptr,
                              litCellsHold ? &state.litCells : nullptr);
            filterOctree(octree, what);
            state.refilteredNodes = uint32_t(octree.nodes.size());
        } else {
            // Only what this frame's light (or geometry) changed (octree.h writeLeafRadiance,
            // mipmap.h): the leaves flagged by the update are rewritten whatever their light.
            if (changed.empty()) changed.assign(octree.nodes.size(), 0);
            writeLeafRadiance(octree, voxels, light, &state.lastLight, &changed);
            state.refilteredNodes += refilterChanged(octree, changed, what);
        }
        geometryPending = false;
        state.injectionCache.spare = std::exchange(state.lastLight, std::move(light));
        times["filter"] += msSince(t0);
    }
    filterGeometry();  // AO, or no light to inject

    Image image(g.width, g.height);
    // The sky's light on surfaces through the cones (ConeSettings::skyFromCones) needs the gather.
    const bool skyFromCones = options.cones.skyFromCones && haveOctree && !options.aoOnly &&
                              options.bounces >= 1 && lights.hasEnvironment();
    const LightSampler* coneSky = skyFromCones ? &lights : nullptr;
    if (!options.aoOnly) {
        t0 = Clock::now();
        image = shadeDirect(rays, lights, g, options.lightSamples, options.seed, !skyFromCones);
        times["direct"] = msSince(t0);
    }
    if (options.aoOnly || options.bounces >= 1) {
        t0 = Clock::now();
        // The interactive setting: the diffuse cones at 1/scale of the resolution, upsampled by
        // the full-resolution G-buffer's depth and normals (render/upsample.h). What each sample
        // takes is planned from the G-buffer (render/gather_plan.h), and kept while it is.
        const int scale = haveOctree ? std::max(1, options.cones.gatherScale) : 1;
        GatherPlan& plan = state.gatherPlan;
        const GatherPlanKey key{.gbuffer = g.generation,
                                .gridOrigin = state.grid.origin,
                                .gridSize = state.grid.size,
                                .gridResolution = state.grid.resolution,
                                .scale = scale,
                                .aoOnly = options.aoOnly,
                                .haveOctree = haveOctree};
        // The plan is kept in the interactive setting only: at full resolution every diffuse
        // sample is a gather of its own, whose cones cost far more than reading the sample (a kept
        // plan would save little of that gather for 40 bytes a surface sample, about 100 MB on
        // Sponza at 1280×720 with 4 samples per pixel). There each block is planned into scratch
        // memory.
        const bool keep = scale > 1;
        const bool replan = !keep || !plan.holds(key);
        if (replan) {
            plan.key = keep ? key : GatherPlanKey{};
            plan.blocksX = (g.width + kPlanBlock - 1) / kPlanBlock;
            plan.blocksY = (g.height + kPlanBlock - 1) / kPlanBlock;
            plan.blocks.resize(keep ? size_t(plan.blocksX) * size_t(plan.blocksY) : 0);
            if (scale > 1) plan.low.resize(g.width, g.height, scale);
        }
        LowResGather& low = plan.low;
        std::atomic<uint64_t> lookups{0}, gathered{0};
        const TopNodes top = topNodes(octree);
        // Diffuse gathers at points in one batch of cones; the sky a point sees through the cones
        // is its light too.
        auto gatherPoints = [&](std::span<const vec3> points, std::span<const vec3> normals,
                                std::span<const float> starts, GatherBuffers& buffers,
                                std::vector<GatherResult>& out) {
            out.resize(points.size());
            gatherDiffuse(octree, top, cones, points, normals, starts, tanHalf, co, coneSky, buffers, out);
            for (GatherResult& gr : out) gr.radiance += gr.sky;
        };
        // Planning time, summed over threads (a frame of a moving camera plans in the gather's
        // own blocks).
        std::atomic<int64_t> planNs{0};
        auto timed = [](int64_t& ns, auto&& fn) {
            const auto t = Clock::now();
            fn();
            ns += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t).count();
        };
        if (scale > 1) {
            // In blocks, as the full-resolution gather: neighbouring samples' cones share bricks.
            tbb::parallel_for(
                    tbb::blocked_range2d<int>(0, low.height, kPlanBlock, 0, low.width, kPlanBlock),
                    [&](const auto& r) {
                        int64_t localPlan = 0;
                        uint64_t localLookups = 0, localGathered = 0;
                        GatherBuffers buffers;
                        std::vector<uint32_t> slots;
                        std::vector<vec3> points, normals;
                        std::vector<float> starts;
                        std::vector<GatherResult> out;
                        forEachBlock(r, [&](int x0, int x1, int y0, int y1) {
                            if (replan)
                                timed(localPlan,
                                      [&] { planLowResolution(g, state.grid, x0, x1, y0, y1, low); });
                            slots.clear();
                            points.clear();
                            normals.clear();
                            starts.clear();
                            for (int Y = y0; Y < y1; ++Y)
                                for (int X = x0; X < x1; ++X) {
                                    const uint32_t i = uint32_t(Y) * uint32_t(low.width) + uint32_t(X);
                                    const LowResSample& ls = low.samples[i];
                                    if (!ls.valid) continue;
                                    slots.push_back(i);
                                    points.push_back(ls.position);
                                    normals.push_back(ls.normal);
                                    starts.push_back(
                                            interleavedConeStart(uint32_t(X) & 1u, uint32_t(Y) & 1u, 0));
                                }
                            gatherPoints(points, normals, starts, buffers, out);
                            for (size_t k = 0; k < out.size(); ++k) {
                                low.samples[slots[k]].value = out[k].radiance;
                                low.samples[slots[k]].extra = out[k].occlusion;
                                localLookups += out[k].lookups;
                            }
                            localGathered += out.size();
                        });
                        planNs += localPlan;
                        lookups += localLookups;
                        gathered += localGathered;
                    });
            filterLowResolution(
                    low, plan.filterScratch);  // the interleaved starts averaged, as at full resolution
        }
        std::atomic<int64_t> glossyNs{0};
        const int spp = g.samplesPerPixel;
        // At full resolution every diffuse sample gathers, and its value is filtered with its
        // neighbours' before it is weighted (render/indirect_filter.h).
        const bool filterGathers = scale == 1;
        if (filterGathers) {
            plan.indirect.resize(g.samples.size());
            plan.filtered.resize(g.samples.size());
            plan.indirectValid.assign(g.samples.size(), 0);
        }
        const tbb::blocked_range2d<int> blocks(0, plan.blocksY, 1, 0, plan.blocksX, 1);
        tbb::parallel_for(blocks, [&](const auto& r) {
            int64_t localGlossy = 0, localPlan = 0;
            uint64_t localLookups = 0, localGathered = 0;
            GatherBuffers buffers;
            std::vector<GatherResult> light;  // the block's full-resolution gathers
            for (int by = r.rows().begin(); by < r.rows().end(); ++by)
                for (int bx = r.cols().begin(); bx < r.cols().end(); ++bx) {
                    const int x0 = bx * kPlanBlock, x1 = std::min(x0 + kPlanBlock, g.width);
                    const int y0 = by * kPlanBlock, y1 = std::min(y0 + kPlanBlock, g.height);
                    thread_local BlockPlan scratch;
                    BlockPlan& bp =
                            keep ? plan.blocks[size_t(by) * size_t(plan.blocksX) + size_t(bx)] : scratch;
                    if (replan)
                        timed(localPlan, [&] { planBlock(g, state.grid, low, key, x0, x1, y0, y1, bp); });
                    gatherPoints(bp.points, bp.normals, bp.starts, buffers, light);
                    localGathered += light.size();
                    for (const GatherResult& gr : light) localLookups += gr.lookups;
                    size_t nextGlossy = 0;
                    uint32_t pixel = 0;
                    for (int y = y0; y < y1; ++y)
                        for (int x = x0; x < x1; ++x, ++pixel) {
                            vec3 sum = options.aoOnly ? vec3(float(bp.open[pixel])) : vec3(0.0f);
                            for (uint32_t k = bp.pixelGroups[pixel]; k < bp.pixelGroups[pixel + 1]; ++k) {
                                const PlanGroup& group = bp.groups[k];
                                const Upsampled l = groupLight(group, bp, light, low);
                                const float ao = std::clamp(1.0f - l.extra, 0.0f, 1.0f);
                                const vec3 v =
                                        options.aoOnly
                                                ? vec3(ao)
                                                : l.value * (1.0f + options.cones.aoStrength * (ao - 1.0f));
                                if (filterGathers) {  // a gather: one sample's, weighted after the filter
                                    const uint32_t ps = bp.pointSamples[group.source & ~kGatheredSource];
                                    const size_t i = (size_t(y) * size_t(g.width) + size_t(x)) * size_t(spp) +
                                                     size_t(ps % uint32_t(spp));
                                    plan.indirect[i] = v;
                                    plan.indirectValid[i] = 1;
                                    continue;
                                }
                                sum += group.weight * v;
                            }
                            const auto glossyHere = [&] {
                                return nextGlossy < bp.glossy.size() &&
                                       bp.glossy[nextGlossy] / uint32_t(spp) == pixel;
                            };
                            if (glossyHere())
                                timed(localGlossy, [&] {
                                    for (; glossyHere(); ++nextGlossy) {
                                        const uint32_t s = bp.glossy[nextGlossy] % uint32_t(spp);
                                        const uint64_t id = (uint64_t(y) * uint64_t(g.width) + uint64_t(x)) *
                                                                    uint64_t(spp) +
                                                            s;
                                        sum += glossyLight(octree, state.grid, g.at(x, y, int(s)),
                                                           hashedConeStart(id), glossyOptions, coneSky,
                                                           localLookups);
                                    }
                                });
                            image.at(x, y) += sum / float(spp);
                        }
                }
            glossyNs += localGlossy;
            planNs += localPlan;
            lookups += localLookups;
            gathered += localGathered;
        });
        double filterMs = 0.0;
        if (filterGathers) {
            const auto tf = Clock::now();
            filterIndirect(g, state.grid, plan.indirect, plan.indirectValid, plan.filtered,
                           plan.filterScratch);
            tbb::parallel_for(tbb::blocked_range<int>(0, g.height, 8), [&](const tbb::blocked_range<int>& r) {
                for (int y = r.begin(); y < r.end(); ++y)
                    for (int x = 0; x < g.width; ++x) {
                        vec3 sum(0.0f);
                        for (int s = 0; s < spp; ++s) {
                            const size_t i =
                                    (size_t(y) * size_t(g.width) + size_t(x)) * size_t(spp) + size_t(s);
                            if (!plan.indirectValid[i]) continue;
                            const vec3 w = options.aoOnly ? vec3(1.0f) : g.samples[i].surface.albedo;
                            sum += w * plan.filtered[i];
                        }
                        image.at(x, y) += sum / float(spp);
                    }
            });
            filterMs = msSince(tf);
        }
        state.coneLookups = lookups.load();
        state.gatheredSamples = gathered.load();
        const double total = msSince(t0) - filterMs;
        // Glossy and planning times are summed over threads; each is reported as its share of the
        // gather's wall time.
        const double threads = double(std::max(1, tbb::this_task_arena::max_concurrency()));
        const double glossyMs = double(glossyNs.load()) * 1e-6 / threads;
        const double planMs = double(planNs.load()) * 1e-6 / threads;
        times[options.aoOnly ? "ao" : "gather_diffuse"] = total - glossyMs - planMs;
        if (!options.aoOnly) times["gather_glossy"] = glossyMs;
        if (filterGathers) times["gather_filter"] = filterMs;
        if (replan) times["gather_plan"] = planMs;
    }
    addStageTimes(times, timesOut);
    return image;
}

Result<Image> renderVct(const Scene& scene, const RayScene& rays, const LightSampler& lights,
                        const GBuffer& g, const VctOptions& options, StageTimes* times) {
    Result<VctState> state = buildVctState(scene, options, times);
    if (!state) return state.error();
    return renderVctFrame(*state, rays, lights, g, times);
}

}  // namespace vct
