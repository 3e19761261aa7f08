// `--mode vct` and `--mode ao`: the paper's pipeline (§5) on the CPU. Passes, in order:
//   voxelize → octree build → leaf bricks → filter (colour, emission)
//   → light injection (delta lights, photons from the light views)
//   → [B ≥ 1 and emitters or sky: a voxel-space cone gather of emission and sky into the
//      voxels' radiance]
//   → leaf radiance → filter
//   → [B ≥ 2: B − 1 voxel-space bounce gathers, each followed by leaf radiance + filter]
//   → per pixel: direct light (exact: delta lights by shadow rays; emitters and sky sampled, as
//      in --mode direct) + for B ≥ 1 indirect light from cones: diffuse (a few wide cones over the
//      normal hemisphere, cosine-weighted) × albedo, glossy (one cone along the mirror direction,
//      aperture from the Phong exponent) × specular.
// Emitters and sky reach the image directly by exact sampling only; the cones gather the voxels'
// radiance only (never their emission or the sky), so nothing is counted twice.
//
// Cost: the per-pixel gather is (cones per pixel × samples per cone) octree lookups, nearly
// independent of the scene; each extra bounce adds one voxel-space gather over all voxel cells
// (cells × cones × samples) plus a re-filter.
#pragma once

#include <map>
#include <string>

#include "vct/image/image.h"
#include "vct/inject/inject.h"
#include "vct/octree/dynamic.h"
#include "vct/octree/octree.h"
#include "vct/render/gather_plan.h"
#include "vct/render/gbuffer.h"
#include "vct/render/lights.h"

namespace vct {

struct VctOptions {
    int voxelResolution = 256;
    int bounces = 1;
    ConeSettings cones;      // the diffuse cone set (see coneSet), aperture, step, distance, filtering, AO
    float aoFalloff = 0.0f;  // λ of 1/(1 + λr), 1/m; 0 = 8 / region size
    bool aoOnly = false;     // --mode ao: the image is the ambient occlusion (1 = open)
    int lightSamples = 16;
    uint64_t seed = 1;
    uint64_t maxMemoryBytes = 0;
};

/// Milliseconds per stage (voxelize, build, filter, inject, bounce, direct, gather_plan — only in
/// a frame that plans its gather, render/gather_plan.h —, gather_diffuse, gather_glossy, ao).
using StageTimes = std::map<std::string, double>;

/// Diffuse cone directions (in the frame t, b, n) and their cosine weights (sum 1), so that a
/// constant radiance L gives exactly L: one cone along the normal, the others in a ring at 60°,
/// each weighted by cos θ × its solid angle.
struct ConeSet {
    std::vector<vec3> dirs;  // local: z along the normal
    std::vector<float> weights;
};
ConeSet coneSet(int count);

/// Half-angle tangent of the glossy cone for Phong exponent n: tan θ = √(2/(n+2)), the lobe's
/// angular standard deviation for large n, clamped to [tan 0.5°, tan 40°].
float glossyConeTanHalf(float exponent);

/// What a sequence of frames keeps between frames: the voxelization and the octree with its
/// geometry filtered (built once for static geometry), the emitter and sky light gathered into the
/// voxels (static while the geometry and the environment are; empty until a frame needs it), and
/// the light written to the leaves by the last frame (empty: none), from which a frame finds what
/// its injection changed.
///
/// With dynamic meshes (Mesh::dynamic) the static cells are kept apart, `voxels` is their merge
/// with this frame's dynamic cells, and the octree has a dynamic part (octree/dynamic.h) that
/// updateVctState replaces every frame; the emitter and sky light is then gathered every frame.
struct VctState {
    VctOptions options;
    VoxelGrid grid;
    Voxelization voxels;
    Octree octree;
    std::vector<CellLight> emitterLight;
    std::vector<CellLight> lastLight;
    std::vector<uint8_t> litCells;  // the last injection's (injectDeltaLights)
    // Each light's photons, for lights that hold still; its `lights` are those lastLight was
    // injected from.
    InjectionCache injectionCache;
    uint32_t refilteredNodes = 0;  // inner nodes the last frame re-filtered (all nodes: a full filter)
    // The last frame's camera gather: octree lookups of its cones (diffuse and glossy; a
    // quadrilinear lookup counts once) and the surface samples that gathered.
    uint64_t coneLookups = 0, gatheredSamples = 0;
    bool dynamicGeometry = false;
    Voxelization staticVoxels;
    float reserveGrowth = 2.0f;            // dynamicReserve's growth; doubled when a reserve runs out
    std::vector<uint8_t> geometryChanged;  // the last update's flags, to be filtered (empty: none)
    DynamicUpdateStats lastUpdate;
    Voxelization spareVoxels;  // last frame's merged cells: the next merge's buffer
    uint32_t rebuilds = 0;     // full rebuilds after the first frame (a reserve ran out)
    GatherPlan gatherPlan;     // the last frame's camera gather plan, kept while its G-buffer is
};

/// Voxelize → octree build → leaf bricks → filter (the geometry). A scene with no surface in the
/// voxel region (only zero-area triangles) gets an empty octree (no nodes): its frames are the
/// direct light alone and AO 1. Errors: the voxel region, the
/// memory limit. Adds its stage times to `times`: voxelize, build (structure, leaf bricks and the
/// filtering of the geometry).
Result<VctState> buildVctState(const Scene& scene, const VctOptions& options, StageTimes* times = nullptr);

/// Brings a dynamic state to the scene `now` (the same scene at another instant): voxelizes its
/// dynamic meshes, merges them with the static cells and updates the octree's dynamic part
/// (rebuilding it with a larger reserve when one runs out). Adds voxelize (the dynamic meshes and
/// the merge) and build (the update) to `times`. Does nothing for a state without dynamic meshes.
Status updateVctState(VctState& state, const Scene& now, StageTimes* times = nullptr);

/// Forgets the light of the last frame, as if all of it had changed: the next frame writes and
/// filters its light whole. The last light's buffer becomes the next injection's where the spare
/// one is smaller (that injection clears it in parallel rather than allocating and zeroing a new
/// one on one thread).
void forgetLastLight(VctState& state);

/// One frame with the state's octree: light injection, [emitter/sky gather, once], [bounces],
/// leaf radiance of what changed + re-filter of its dependants, direct light, per-pixel cones.
/// Adds its stage times to `times`.
Result<Image> renderVctFrame(VctState& state, const RayScene& rays, const LightSampler& lights,
                             const GBuffer& g, StageTimes* times = nullptr);

/// buildVctState + renderVctFrame: one image from scratch.
Result<Image> renderVct(const Scene& scene, const RayScene& rays, const LightSampler& lights,
                        const GBuffer& g, const VctOptions& options, StageTimes* times = nullptr);

}  // namespace vct
