#include "vct/filter/mipmap.h"

#include <array>
#include <atomic>
#include <cstring>
#include <memory>

#include <tbb/parallel_for.h>

#include "vct/core/check.h"
#include "vct/core/half.h"

namespace vct {
namespace {

using svo::kNull;

// Values travel in groups of 4 floats (GCC vector extensions: one SSE register, one FMA per tap
// and group instead of one per component; the sums per component are the same, in the same
// order). A light-only pass touches the first groups only.
typedef float Float4 __attribute__((vector_size(16)));

// Isotropic child-lattice groups; directional groups (per face).
enum IsoGroup { kIsoOpacityRadiance, kIsoLightDir, kIsoColor, kIsoNormal, kIsoEmission, kIsoGroups };
enum DirGroup { kDirOpacityRadiance, kDirColor, kDirEmission, kDirGroups };
constexpr int kIsoLightGroups = 2;  // opacity + radiance, light direction
constexpr int kDirLightGroups = 1;  // opacity + radiance

constexpr float kTent[3] = {0.25f, 0.5f, 0.25f};
constexpr float kLayerThickness[3] = {0.5f, 1.0f, 0.5f};
constexpr int kBlockSamples = 343;

typedef int Int4 __attribute__((vector_size(16)));

// Four consecutive halves (core/half.h) as a group; one instruction with F16C.
Float4 widen4(const Half* h) {
#if defined(__F16C__)
    return Float4(_mm_cvtph_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(h))));
#else
    return Float4{float(h[0]), float(h[1]), float(h[2]), float(h[3])};
#endif
}
template <typename Record>
const Half* halves(const Record& r) {
    return reinterpret_cast<const Half*>(&r);
}
Float4 load3(Half3 v) {
    const vec3 f = v;
    return Float4{f.x, f.y, f.z, 0.0f};
}
// A group's lanes [first, first + 3) as stored halves.
Half3 narrow3(Float4 v, int first) {
    float f[4];
    Half h[4];
    std::memcpy(f, &v, sizeof(f));
    narrow4(f, h);
    Half3 out;
    for (int c = 0; c < 3; ++c) out.c[c] = h[first + c];
    return out;
}

// The 7×7×7 child-lattice block around a parent node (global child-lattice indices 4c−1 … 4c+5).
struct Block {
    Float4 iso[kIsoGroups][kBlockSamples];
    Float4 dir[svo::kFaces][kDirGroups][kBlockSamples];
};

// Where lattice sample i of the block can be read: the child nodes (of the 4×4×4 around the
// parent's tile) whose bricks hold it, in order of preference, with its offset in each — on a
// node border (an even lattice index) two nodes per axis share it. The same for every parent, so
// a table built once.
struct LatticeSource {
    uint8_t count = 0;
    uint8_t node[8];
    uint8_t offset[8];
};

const std::array<LatticeSource, kBlockSamples>& latticeSources() {
    static const std::array<LatticeSource, kBlockSamples> table = [] {
        std::array<LatticeSource, kBlockSamples> t{};
        for (int bz = 0; bz < 7; ++bz)
            for (int by = 0; by < 7; ++by)
                for (int bx = 0; bx < 7; ++bx) {
                    // Lattice index r = b + 1 relative to child node 2c−1: node r/2 at local r%2, or,
                    // on a node border (r even), node r/2 − 1 at local 2.
                    const int r[3] = {bx + 1, by + 1, bz + 1};
                    LatticeSource& src = t[size_t(bx + 7 * by + 49 * bz)];
                    for (int alt = 0; alt < 8; ++alt) {
                        int node[3], local[3];
                        bool valid = true;
                        for (int a = 0; a < 3; ++a) {
                            const bool useAlt = (alt >> a) & 1;
                            if (useAlt && (r[a] & 1)) valid = false;
                            node[a] = useAlt ? r[a] / 2 - 1 : r[a] / 2;
                            local[a] = useAlt ? 2 : r[a] & 1;
                            if (node[a] > 3) valid = false;
                        }
                        if (!valid) continue;
                        src.node[src.count] = uint8_t(node[0] + 4 * node[1] + 16 * node[2]);
                        src.offset[src.count] = uint8_t(svo::brickSampleOffset(
                                uint32_t(local[0]), uint32_t(local[1]), uint32_t(local[2])));
                        ++src.count;
                    }
                }
        return t;
    }();
    return table;
}

// The bricks of child nodes 2c−1 … 2c+2 per axis (t = 0..3) of a parent c: the children of its
// neighbourhood, kNull where there is none.
void childBricksOf(const Octree& o, const std::array<uint32_t, 27>& hood, uint32_t childBricks[64]) {
    for (int tz = 0; tz < 4; ++tz)
        for (int ty = 0; ty < 4; ++ty)
            for (int tx = 0; tx < 4; ++tx) {
                const ivec3 t(tx, ty, tz);
                const ivec3 po((t.x + 1) / 2 - 1, (t.y + 1) / 2 - 1, (t.z + 1) / 2 - 1);
                const uint32_t p = hood[size_t((po.x + 1) + 3 * (po.y + 1) + 9 * (po.z + 1))];
                uint32_t brick = kNull;
                if (p != kNull && o.nodes[p].children != kNull) {
                    const uint32_t child = o.nodes[p].children + svo::childIndex(uint32_t((t.x + 1) & 1),
                                                                                 uint32_t((t.y + 1) & 1),
                                                                                 uint32_t((t.z + 1) & 1));
                    brick = o.nodes[child].brick;
                }
                childBricks[tx + 4 * ty + 16 * tz] = brick;
            }
}

// Asks for the cache lines of the child bricks that gatherBlock will read, while the previous
// parent is filtered: two fifths of gatherBlock's profile were its first record loads, waiting on
// memory (the computation of one parent hides the next one's latency).
void prefetchChildBricks(const Octree& o, const uint32_t childBricks[64], bool directional, bool lightOnly) {
    constexpr size_t kLine = 64;
    const auto prefetch = [](const void* p, size_t bytes) {
        const char* c = static_cast<const char*>(p);
        for (size_t off = 0; off < bytes; off += kLine) __builtin_prefetch(c + off);
    };
    for (int k = 0; k < 64; ++k) {
        const uint32_t brick = childBricks[k];
        if (brick == kNull) continue;
        const size_t s = svo::brickSampleIndex(brick, 0);
        prefetch(&o.bricks.surface[s], svo::kBrickSamples * sizeof(svo::SurfaceRecord));
        prefetch(&o.bricks.light[s], svo::kBrickSamples * sizeof(svo::LightRecord));
        if (!lightOnly) prefetch(&o.bricks.color[s], svo::kBrickSamples * sizeof(Half3));
        if (directional)
            prefetch(&o.directional.opacityRadiance[svo::directionalIndex(brick, 0, 0)],
                     svo::kFaces * svo::kBrickSamples * sizeof(svo::OpacityRadiance));
    }
}

void gatherBlock(const Octree& o, const uint32_t childBricks[64], bool childDirectional, bool lightOnly,
                 Block& block) {
    const BrickPool& b = o.bricks;
    const DirectionalPool& d = o.directional;
    const auto& sources = latticeSources();
    const bool directional = o.anisotropic && childDirectional;  // leaf children: iso is read
    const int isoGroups = lightOnly ? kIsoLightGroups : kIsoGroups;
    const int dirGroups = lightOnly ? kDirLightGroups : kDirGroups;
    for (int i = 0; i < kBlockSamples; ++i) {
        const LatticeSource& src = sources[size_t(i)];
        uint32_t brick = kNull, offset = 0;
        for (int c = 0; c < src.count; ++c)
            if (childBricks[src.node[c]] != kNull) {
                brick = childBricks[src.node[c]];
                offset = src.offset[c];
                break;
            }
        if (brick == kNull) {
            for (int g = 0; g < isoGroups; ++g) block.iso[g][i] = Float4{};
            if (directional)
                for (auto& f : block.dir)
                    for (int g = 0; g < dirGroups; ++g) f[g][i] = Float4{};
            continue;
        }
        const size_t s = svo::brickSampleIndex(brick, offset);
        // The records' halves 0–3 and 4–7: (α, n), (l, 0); (L, e.x), (e.y, e.z, 0, 0).
        const Float4 surfaceLo = widen4(halves(b.surface[s])), surfaceHi = widen4(halves(b.surface[s]) + 4);
        const Float4 lightLo = widen4(halves(b.light[s]));
        block.iso[kIsoOpacityRadiance][i] = __builtin_shuffle(surfaceLo, lightLo, Int4{0, 4, 5, 6});
        block.iso[kIsoLightDir][i] = surfaceHi;
        if (!lightOnly) {
            const Float4 lightHi = widen4(halves(b.light[s]) + 4);
            block.iso[kIsoColor][i] = load3(b.color[s]);
            block.iso[kIsoNormal][i] = __builtin_shuffle(surfaceLo, Float4{}, Int4{1, 2, 3, 4});
            block.iso[kIsoEmission][i] = __builtin_shuffle(lightLo, lightHi, Int4{3, 4, 5, 6});
        }
        if (!directional) continue;
        for (uint32_t f = 0; f < svo::kFaces; ++f) {
            const size_t ds = svo::directionalIndex(brick, f, offset);
            block.dir[f][kDirOpacityRadiance][i] = widen4(halves(d.opacityRadiance[ds]));
            if (!lightOnly) {
                block.dir[f][kDirColor][i] = load3(d.color[ds]);
                block.dir[f][kDirEmission][i] = load3(d.emission[ds]);
            }
        }
    }
}

// The isotropic groups of the directional layers' sources on the leaf level, where children
// have no directions (their isotropic values are read).
constexpr int kIsoForDir[kDirGroups] = {kIsoOpacityRadiance, kIsoColor, kIsoEmission};

// One parent node's brick from its children's block. Templated on the attributes and on whether
// the children are directional, so that the group loops have constant trip counts and the
// accumulators stay in registers (with a runtime count they went through memory: a third of the
// filter's time in store-to-load forwarding).
template <bool kLightOnly, bool kChildDirectional>
void filterNode(Octree& o, uint32_t brick, const Block& block) {
    constexpr int isoGroups = kLightOnly ? kIsoLightGroups : kIsoGroups;
    constexpr int dirGroups = kLightOnly ? kDirLightGroups : kDirGroups;
    for (uint32_t kz = 0; kz < 3; ++kz)
        for (uint32_t ky = 0; ky < 3; ++ky)
            for (uint32_t kx = 0; kx < 3; ++kx) {
                // Parent sample k sits at block index 2k + 1; the tent covers 2k … 2k + 2.
                Float4 acc[kIsoGroups] = {};
                for (int dz = 0; dz < 3; ++dz)
                    for (int dy = 0; dy < 3; ++dy)
                        for (int dx = 0; dx < 3; ++dx) {
                            const float w = kTent[dx] * kTent[dy] * kTent[dz];
                            const int bIndex =
                                    (2 * int(kx) + dx) + 7 * (2 * int(ky) + dy) + 49 * (2 * int(kz) + dz);
                            for (int g = 0; g < isoGroups; ++g) acc[g] += w * block.iso[g][bIndex];
                        }
                const uint32_t offset = svo::brickSampleOffset(kx, ky, kz);
                const size_t s = svo::brickSampleIndex(brick, offset);
                o.bricks.light[s].radiance = narrow3(acc[kIsoOpacityRadiance], 1);
                o.bricks.surface[s].lightDir = narrow3(acc[kIsoLightDir], 0);
                if constexpr (!kLightOnly) {
                    o.bricks.surface[s].opacity = acc[kIsoOpacityRadiance][0];
                    o.bricks.color[s] = narrow3(acc[kIsoColor], 0);
                    o.bricks.surface[s].normal = narrow3(acc[kIsoNormal], 0);
                    o.bricks.light[s].emission = narrow3(acc[kIsoEmission], 0);
                }
            }
    if (!o.anisotropic) return;
    // Per face, the 2D tents across the axis of the 7 child-lattice layers along it (for the 3×3
    // parent samples across): neighbouring parent samples share their outer layers. From the
    // children's values for the face — their isotropic ones on the leaf level, where both faces of
    // an axis then share the layers (computed once: the same sums).
    Float4 layers[7][3][3][dirGroups];
    for (uint32_t f = 0; f < svo::kFaces; ++f) {
        const int axis = int(f / 2);
        const int ua = (axis + 1) % 3, va = (axis + 2) % 3;
        const bool positive = f & 1;
        if (kChildDirectional || !positive)  // faces 2a, 2a + 1: −, then +
            for (int p = 0; p < 7; ++p)
                for (int kv = 0; kv < 3; ++kv)
                    for (int ku = 0; ku < 3; ++ku) {
                        Float4* lv = layers[p][kv][ku];
                        for (int g = 0; g < dirGroups; ++g) lv[g] = Float4{};
                        for (int dv = 0; dv < 3; ++dv)
                            for (int du = 0; du < 3; ++du) {
                                int bi[3];
                                bi[axis] = p;
                                bi[ua] = 2 * ku + du;
                                bi[va] = 2 * kv + dv;
                                const int bIndex = bi[0] + 7 * bi[1] + 49 * bi[2];
                                const float w = kTent[du] * kTent[dv];
                                for (int g = 0; g < dirGroups; ++g)
                                    lv[g] += w * (kChildDirectional ? block.dir[f][g][bIndex]
                                                                    : block.iso[kIsoForDir[g]][bIndex]);
                            }
                    }
        for (int ka = 0; ka < 3; ++ka)
            for (int kv = 0; kv < 3; ++kv)
                for (int ku = 0; ku < 3; ++ku) {
                    Float4 out[dirGroups] = {};
                    float opacity = 0.0f, transmittance = 1.0f;
                    for (int layer = 0; layer < 3; ++layer) {
                        const int along = positive ? layer : 2 - layer;  // front to back
                        const Float4* lv = layers[2 * ka + along][kv][ku];
                        const float t = kLayerThickness[along];
                        const float a = std::min(lv[kDirOpacityRadiance][0], 1.0f);
                        // The thicknesses are ½ and 1: (1 − a)^½ is a square root (a tenth of a full
                        // filter's time went to powf).
                        static_assert(kLayerThickness[0] == 0.5f && kLayerThickness[2] == 0.5f);
                        const float corrected = t == 1.0f ? a : 1.0f - std::sqrt(1.0f - a);
                        // Colour scales with the corrected opacity; where there is none, with the
                        // thickness (the limit of α'/α as α → 0).
                        const float scale = transmittance * (a > 1e-8f ? corrected / a : t);
                        for (int g = 0; g < dirGroups; ++g) out[g] += scale * lv[g];
                        opacity += transmittance * corrected;
                        transmittance *= 1.0f - corrected;
                    }
                    uint32_t k[3];
                    k[axis] = uint32_t(ka);
                    k[ua] = uint32_t(ku);
                    k[va] = uint32_t(kv);
                    const size_t ds =
                            svo::directionalIndex(brick, f, svo::brickSampleOffset(k[0], k[1], k[2]));
                    o.directional.opacityRadiance[ds].radiance = narrow3(out[kDirOpacityRadiance], 1);
                    if constexpr (!kLightOnly) {
                        o.directional.opacityRadiance[ds].opacity = opacity;
                        o.directional.color[ds] = narrow3(out[kDirColor], 0);
                        o.directional.emission[ds] = narrow3(out[kDirEmission], 0);
                    }
                }
    }
}

}  // namespace

void filterLevel(Octree& o, int level, const LevelNeighborhood& hood, FilterAttributes what,
                 const std::vector<uint8_t>* changed) {
    const bool lightOnly = what == FilterAttributes::Light;
    const uint32_t start = o.levelStart[size_t(level)];
    const uint32_t count = o.levelNodeCount(level);
    const bool childDirectional = o.anisotropic && level + 1 < o.leafLevel;
    auto filter = lightOnly ? (childDirectional ? filterNode<true, true> : filterNode<true, false>)
                            : (childDirectional ? filterNode<false, true> : filterNode<false, false>);
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, count, 16), [&](const tbb::blocked_range<uint32_t>& r) {
        auto block = std::make_unique<Block>();
        const auto filtered = [&](uint32_t i) {
            return o.nodes[start + i].brick != kNull && !(changed && !(*changed)[start + i]);
        };
        uint32_t bricks[2][64];
        uint32_t i = r.begin();
        while (i < r.end() && !filtered(i)) ++i;
        if (i < r.end()) childBricksOf(o, hood[i], bricks[0]);
        for (int cur = 0; i < r.end(); cur ^= 1) {
            uint32_t next = i + 1;
            while (next < r.end() && !filtered(next)) ++next;
            if (next < r.end()) {
                childBricksOf(o, hood[next], bricks[cur ^ 1]);
                prefetchChildBricks(o, bricks[cur ^ 1], childDirectional, lightOnly);
            }
            gatherBlock(o, bricks[cur], childDirectional, lightOnly, *block);
            filter(o, o.nodes[start + i].brick, *block);
            i = next;
        }
    });
}

void filterOctree(Octree& o, FilterAttributes what) {
    const auto& hoods = o.neighborhoods();
    for (int level = o.leafLevel - 1; level >= 0; --level) filterLevel(o, level, hoods[size_t(level)], what);
}

uint32_t refilterChanged(Octree& o, std::vector<uint8_t>& changed, FilterAttributes what) {
    VCT_CHECK_EQ(changed.size(), o.nodes.size());
    const auto& hoods = o.neighborhoods();
    std::atomic<uint32_t> total{0};
    for (int level = o.leafLevel - 1; level >= 0; --level) {
        // A parent sample filters the child lattice within one child spacing, which reaches into
        // the children of its face, edge and corner neighbours: flag a node when a child of its
        // 27-neighbourhood changed.
        // A node flagged by the caller (octree/dynamic.h flags the nodes around moved geometry)
        // stays flagged.
        const uint32_t start = o.levelStart[size_t(level)];
        const auto& hood = hoods[size_t(level)];
        tbb::parallel_for(tbb::blocked_range<uint32_t>(0, o.levelNodeCount(level), 256),
                          [&](const tbb::blocked_range<uint32_t>& r) {
                              uint32_t count = 0;
                              for (uint32_t i = r.begin(); i < r.end(); ++i) {
                                  if (o.nodes[start + i].brick == kNull) continue;
                                  bool dirty = changed[start + i] != 0;
                                  for (int k = 0; k < 27 && !dirty; ++k) {
                                      const uint32_t p = hood[i][size_t(k)];
                                      if (p == kNull || o.nodes[p].children == kNull) continue;
                                      for (uint32_t c = 0; c < 8 && !dirty; ++c)
                                          dirty = changed[o.nodes[p].children + c] != 0;
                                  }
                                  changed[start + i] = dirty;
                                  count += dirty;
                              }
                              total += count;
                          });
        filterLevel(o, level, hood, what, &changed);
    }
    return total.load();
}

}  // namespace vct
