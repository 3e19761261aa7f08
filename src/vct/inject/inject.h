// Light injection (paper §5.1): the scene is rendered from each delta light — directional:
// orthographic over the voxel region; spot: perspective over its cone; point: six cube faces —
// and every light-view texel that sees a surface is a photon, splatted into the voxel cell it hits.
// Photons are at most `photonSpacing` cells apart where they land, so no lit leaf is missed.
//
// Energy: a photon carries flux Φ (directional: E⊥·s², s the photon spacing in metres; spot and
// point: I(ω)·ΔΩ of its texel). A cell's radiance is Σ ρΦ/π over its photons (ρ the cell's mean
// albedo, its colour / opacity) divided by the cell's *whole* surface area: the mean outgoing
// radiance over all its surface, shadowed parts counting as zero, so a uniformly lit plane stores
// E·ρ/π on average whatever the voxel size. The light direction (towards the light, weighted by
// the photons' luminance) is stored with it for the cones' lit side (cone/cone_trace.h). The
// derivation, and what the cell's mean albedo leaves out: docs/vct.md.
#pragma once

#include <cstdint>
#include <vector>

#include "vct/octree/octree.h"
#include "vct/render/ray_scene.h"

namespace vct {

struct InjectionOptions {
    float photonSpacing = 0.5f;  // cells
    uint64_t seed = 1;
};

struct InjectionStats {
    uint64_t photons = 0;   // light-view texels traced
    uint64_t splatted = 0;  // photons that landed in a voxel cell
};

/// A photon that landed: its cell (index into voxels.cells) and what it adds there.
struct PhotonSplat {
    uint32_t cell;
    vec3 flux;  // Φ, W (the cell's albedo and 1/π are applied at the reduce)
    vec3 toLight;
};

/// One light's photons that landed, in its views' row order. A directional light's photons all
/// carry the same flux towards the same direction: only their cells are kept (4 bytes a photon
/// instead of 28: for the moving sun at R = 512, 19 MB less to write, copy and read again).
struct LightPhotons {
    std::vector<PhotonSplat> splats;  // photons of their own flux (point, spot)
    std::vector<uint32_t> cells;      // photons of `flux` towards `toLight` (directional)
    vec3 flux{0.0f}, toLight{0.0f};
    size_t size() const { return splats.size() + cells.size(); }
    bool empty() const { return size() == 0; }
    size_t bytes() const { return splats.size() * sizeof(PhotonSplat) + cells.size() * sizeof(uint32_t); }
    void clear() {
        splats.clear();
        cells.clear();
    }
};

/// The cell search's tables (inject.cpp), kept between injections: while the cells are the same
/// (`valid`), as they are; else for their memory.
struct CellFinderBuffers {
    std::vector<uint32_t> blocks;  // per block of 16³ cells: its tiles' first record, or none
    std::vector<uint64_t> tiles;   // per tile of 4³ cells of those blocks: its cells' bits, first cell
    bool valid = false;
};

/// What a frame sequence keeps of the last injection: each light's photons, with the light they
/// came from, for cells that have not changed since. A light that holds still is not traced
/// again; the photons of all lights are then reduced in light order as always, so the result has
/// the same bits as injecting every light anew.
struct InjectionCache {
    std::vector<Light> lights;              // as injected
    std::vector<LightPhotons> photons;      // per light (empty: not kept)
    uint64_t maxBytes = uint64_t(1) << 30;  // photons kept at most (later lights traced anew)
    // A buffer the next injection writes its result into (give it the last result once done with
    // it): at R = 512 hundreds of MB that would otherwise be fresh memory, page faults, each frame.
    std::vector<CellLight> spare;
    CellFinderBuffers finder;  // the same for the cell search's tables
    /// Forgets the photons and the cell search (for cells that changed), keeping their memory for
    /// the next injection.
    void clear() {
        forgetLights();
        finder.valid = false;
    }
    /// Forgets the photons only, as if every light had moved (the cells are the same).
    void forgetLights() {
        lights.clear();
        for (auto& p : photons) p.clear();
    }
};

/// Direct light of every delta light of the scene, reflected by each voxel cell's surface. With
/// `cache` (whose photons must be for these cells: clear it when they change), lights equal to
/// the cached ones re-use their photons, and the cache is updated.
/// With `litCells`, it is resized to one flag per cell: 1 where the result holds light (radiance
/// or light direction not zero), else 0 (writeLeafRadiance takes them).
std::vector<CellLight> injectDeltaLights(const RayScene& rays, const Voxelization& voxels,
                                         const InjectionOptions& options, InjectionStats* stats = nullptr,
                                         InjectionCache* cache = nullptr,
                                         std::vector<uint8_t>* litCells = nullptr);

/// The same light (every field injection reads).
bool sameLight(const Light& a, const Light& b);

}  // namespace vct
