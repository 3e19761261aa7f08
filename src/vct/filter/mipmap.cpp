#include "vct/filter/mipmap.h"

#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstring>
#include <memory>

#include <tbb/parallel_for.h>

#if defined(__AVX__)
#include <immintrin.h>
#endif

#include "vct/core/check.h"
#include "vct/core/half.h"

namespace vct {
namespace {

using svo::kNull;

// Values travel in groups of 4 floats (GCC vector extensions: one SSE register, one FMA per tap
// and group instead of one per component; the sums per component are the same, in the same
// order). The light alone is filtered in pairs of groups (LightBlock, Float8).
typedef float Float4 __attribute__((vector_size(16)));
typedef float Float8 __attribute__((vector_size(32)));

// Isotropic child-lattice groups; directional groups (per face).
enum IsoGroup { kIsoOpacityRadiance, kIsoLightDir, kIsoColor, kIsoNormal, kIsoEmission, kIsoGroups };
enum DirGroup { kDirOpacityRadiance, kDirColor, kDirEmission, kDirGroups };

// What a node's filter reads and writes (FilterAttributes, and whether the octree has emitters):
// - the light alone (radiance, light direction), which its own kernel filters (filterLightNode);
// - the geometry (opacity, colour, normal) with or without the light: a new octree has no light
//   yet, and its light pages stay untouched (their first touch, the kernel zeroing them, is a
//   large part of a build) until injection writes them;
// - the emission or not: it is zero throughout an octree without emitters (Octree::emissive), and
//   its groups, the last ones, are neither filtered nor written (the pools start zeroed), which
//   skips a third of the directional groups and the directional emission pool;
// - the colour or not (OctreeOptions::color), isotropic and directional.
struct Groups {
    bool geometry, light, emission, color;
    // The general kernel's (filterNode: always the geometry) isotropic groups.
    constexpr int isoCount() const { return emission ? kIsoGroups : kIsoEmission; }
    // The light direction is the one group that only the light needs.
    constexpr bool filters(int isoGroup) const {
        return isoGroup == kIsoLightDir ? light : isoGroup != kIsoColor || color;
    }
    constexpr bool filtersDir(int dirGroup) const {
        return dirGroup == kDirOpacityRadiance || (dirGroup == kDirColor ? color : emission);
    }
    // The directional groups filtered, in order (kDirOpacityRadiance first).
    struct List {
        int count = 0;
        int group[kDirGroups] = {};
    };
    constexpr List dirList() const {
        List l;
        for (int g = 0; g < kDirGroups; ++g)
            if (filtersDir(g)) l.group[l.count++] = g;
        return l;
    }
    // Where a directional group is in dirList(), or −1.
    constexpr int dirSlot(int dirGroup) const {
        const List l = dirList();
        for (int k = 0; k < l.count; ++k)
            if (l.group[k] == dirGroup) return k;
        return -1;
    }
};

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
// Eight consecutive halves as two groups.
Float8 widen8(const Half* h) {
#if defined(__F16C__) && defined(__AVX__)
    return Float8(_mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(h))));
#else
    return Float8{float(h[0]), float(h[1]), float(h[2]), float(h[3]),
                  float(h[4]), float(h[5]), float(h[6]), float(h[7])};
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

// Two groups' lanes [first, first + 3) as stored halves, as narrow3 each (one conversion).
[[maybe_unused]] void narrow3x2(Float8 v, int first, Half3& a, Half3& b) {
    float f[8];
    Half h[8];
    std::memcpy(f, &v, sizeof(f));
    narrow8(f, h);
    for (int c = 0; c < 3; ++c) a.c[c] = h[first + c], b.c[c] = h[4 + first + c];
}

#if defined(__AVX__) && defined(__F16C__)
// v's 8 lanes as halves (narrow8's conversion) in one register.
inline __m128i halves8(Float8 v) {
    float f[8];
    Half h[8];
    std::memcpy(f, &v, sizeof(f));
    narrow8(f, h);
    return _mm_loadu_si128(reinterpret_cast<const __m128i*>(h));
}
#endif

// Two consecutive directional records' radiance from lanes 1–3 of each of v's groups (their
// opacity kept), as narrow3x2 writes it: the same conversion, then one blend into the records'
// 16 bytes and one store instead of six stores of a half each (a light pass writes 162 records
// a node).
inline void storeRadiancePair(Float8 v, svo::OpacityRadiance* records) {
#if defined(__AVX__) && defined(__F16C__)
    static_assert(sizeof(svo::OpacityRadiance) == 8 && offsetof(svo::OpacityRadiance, radiance) == 2);
    const __m128i fresh = halves8(v);
    const __m128i old = _mm_loadu_si128(reinterpret_cast<const __m128i*>(records));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(records), _mm_blend_epi16(old, fresh, 0xEE));
#else
    narrow3x2(v, 1, records[0].radiance, records[1].radiance);
#endif
}

// A sample's radiance and light direction from lanes 0–2 of each of v's groups into its light and
// surface records (their other halves kept), as narrow3x2 writes them: one conversion, two blends
// and two stores.
inline void storeRadianceLightDir(Float8 v, svo::LightRecord& light, svo::SurfaceRecord& surface) {
#if defined(__AVX__) && defined(__F16C__)
    static_assert(offsetof(svo::LightRecord, radiance) == 0 && offsetof(svo::SurfaceRecord, lightDir) == 8);
    const __m128i fresh = halves8(v);
    auto* l = reinterpret_cast<__m128i*>(&light);
    auto* d = reinterpret_cast<__m128i*>(reinterpret_cast<char*>(&surface) + 8);
    _mm_storel_epi64(l, _mm_blend_epi16(_mm_loadl_epi64(l), fresh, 0x07));
    _mm_storel_epi64(d, _mm_blend_epi16(_mm_loadl_epi64(d), _mm_srli_si128(fresh, 8), 0x07));
#else
    narrow3x2(v, 0, light.radiance, surface.lightDir);
#endif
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

// Per child node t of the 4×4×4, the lattice samples whose first choice it is (node[0] of their
// LatticeSource) and their offsets in its brick (offset[0]): 8 (its locals 0 and 1 per axis), or
// fewer for t = 0 on an axis, which gives its local 1 only. In increasing i, so in the brick's
// order (x fastest): row pairs of neighbouring records.
struct FirstChoices {
    uint8_t count = 0;
    uint8_t offset[8];
    uint16_t sample[8];
};

const std::array<FirstChoices, 64>& firstChoiceSamples() {
    static const std::array<FirstChoices, 64> table = [] {
        std::array<FirstChoices, 64> t{};
        const auto& sources = latticeSources();
        for (int i = 0; i < kBlockSamples; ++i) {
            const LatticeSource& src = sources[size_t(i)];
            FirstChoices& f = t[src.node[0]];
            VCT_CHECK_LT(int(f.count), 8);
            f.offset[f.count] = src.offset[0];
            f.sample[f.count++] = uint16_t(i);
        }
        return t;
    }();
    return table;
}

// The bricks of child nodes 2c−1 … 2c+2 per axis (t = 0..3) of a parent c: the children of its
// neighbourhood, kNull where there is none.
void childBricksOf(const Octree& o, const std::array<uint32_t, 27>& hood, uint32_t childBricks[64]) {
    // Child t of the 4×4×4 (per axis t + 1 = 2·(neighbour offset + 1) + its bit) is in the tile of
    // neighbour (t + 1) / 2 of the 3×3×3; each neighbour's tile looked up once.
    const svo::Node* tiles[27];
    for (int k = 0; k < 27; ++k) {
        const uint32_t p = hood[size_t(k)];
        const uint32_t first = p == kNull ? kNull : o.nodes[p].children;
        tiles[k] = first == kNull ? nullptr : &o.nodes[first];
    }
    for (int tz = 0; tz < 4; ++tz)
        for (int ty = 0; ty < 4; ++ty)
            for (int tx = 0; tx < 4; ++tx) {
                const svo::Node* tile = tiles[(tx + 1) / 2 + 3 * ((ty + 1) / 2) + 9 * ((tz + 1) / 2)];
                const uint32_t c = svo::childIndex(uint32_t((tx + 1) & 1), uint32_t((ty + 1) & 1),
                                                   uint32_t((tz + 1) & 1));
                childBricks[tx + 4 * ty + 16 * tz] = tile ? tile[c].brick : kNull;
            }
}

// Lattice sample i of the block from sample `offset` of child brick `brick`, or zeros.
// Templated like filterNode: the attribute tests are constant, and the loads are only those the
// pass filters.
template <Groups kGroups, bool kDirectional>
inline void loadSample(const Octree& o, uint32_t brick, uint32_t offset, int i, Block& block) {
    static_assert(kGroups.geometry, "the light alone: gatherLightBlock");
    constexpr bool kEmission = kGroups.emission, kColor = kGroups.filtersDir(kDirColor);
    const BrickPool& b = o.bricks;
    const size_t s = svo::brickSampleIndex(brick, offset);
    // The records' halves 0–3 and 4–7: (α, n), (l, 0); (L, e.x), (e.y, e.z, 0, 0).
    const Float4 surfaceLo = widen4(halves(b.surface[s]));
    // The geometry alone reads no light record (a new octree's are untouched pages).
    const Float4 lightLo = kGroups.light || kEmission ? widen4(halves(b.light[s])) : Float4{};
    block.iso[kIsoOpacityRadiance][i] = __builtin_shuffle(surfaceLo, lightLo, Int4{0, 4, 5, 6});
    if constexpr (kGroups.filters(kIsoLightDir))
        block.iso[kIsoLightDir][i] = widen4(halves(b.surface[s]) + 4);
    if constexpr (kColor) block.iso[kIsoColor][i] = load3(b.color[s]);
    block.iso[kIsoNormal][i] = __builtin_shuffle(surfaceLo, Float4{}, Int4{1, 2, 3, 4});
    if constexpr (kEmission) {
        const Float4 lightHi = widen4(halves(b.light[s]) + 4);
        block.iso[kIsoEmission][i] = __builtin_shuffle(lightLo, lightHi, Int4{3, 4, 5, 6});
    }
    if constexpr (kDirectional) {
        const DirectionalPool& d = o.directional;
        for (uint32_t f = 0; f < svo::kFaces; ++f) {
            const size_t ds = svo::directionalIndex(brick, f, offset);
            block.dir[f][kDirOpacityRadiance][i] = widen4(halves(d.opacityRadiance[ds]));
            if constexpr (kColor) block.dir[f][kDirColor][i] = load3(d.color[ds]);
            if constexpr (kEmission) block.dir[f][kDirEmission][i] = load3(d.emission[ds]);
        }
    }
}

template <Groups kGroups, bool kDirectional>
inline void zeroSample(int i, Block& block) {
    for (int g = 0; g < kGroups.isoCount(); ++g) block.iso[g][i] = Float4{};
    if constexpr (kDirectional) {
        constexpr Groups::List dirGroups = kGroups.dirList();
        for (auto& f : block.dir)
            for (int k = 0; k < dirGroups.count; ++k) f[dirGroups.group[k]][i] = Float4{};
    }
}

// Per lattice sample, the children of its LatticeSource as a mask over the 64, and its offset in
// each of their bricks (for a sample whose first choice has no brick).
struct LatticeCandidates {
    uint64_t children[kBlockSamples];
    uint8_t offset[kBlockSamples][64];
};

const LatticeCandidates& latticeCandidates() {
    static const std::unique_ptr<LatticeCandidates> table = [] {
        auto t = std::make_unique<LatticeCandidates>();
        const auto& sources = latticeSources();
        for (int i = 0; i < kBlockSamples; ++i) {
            const LatticeSource& src = sources[size_t(i)];
            t->children[i] = 0;
            for (int c = 0; c < src.count; ++c) {
                t->children[i] |= uint64_t(1) << src.node[c];
                t->offset[i][src.node[c]] = src.offset[c];
            }
        }
        return t;
    }();
    return *table;
}

// The block's samples from the children's bricks, load(brick, offset, i) or zero(i) each.
// Each lattice sample is read from its first choice where that child has a brick, else from
// another child that holds it, else it is zero. Child by child: a child with a brick gives the
// samples it is the first choice for (firstChoiceSamples), and only those of a child without one
// look for another holder: a search per sample with its attribute tests, or a test of all 343
// samples' first choices, would be a large part of a light pass.
template <typename Load, typename Zero>
void gatherLattice(const uint32_t childBricks[64], Load&& load, Zero&& zero) {
    const auto& firstChoices = firstChoiceSamples();
    uint64_t present = 0;
    for (int t = 0; t < 64; ++t) present |= uint64_t(childBricks[t] != kNull) << t;
    for (int t = 0; t < 64; ++t) {
        const FirstChoices& mine = firstChoices[size_t(t)];
        const uint32_t brick = childBricks[t];
        if (brick != kNull) {
            for (int k = 0; k < mine.count; ++k) load(brick, mine.offset[k], mine.sample[k]);
            continue;
        }
        // Any other holder gives the same bits (bricks that share a sample compute it from the
        // same values in the same order: octree.h, and this filter), so the lowest-indexed one
        // is taken, found by a mask (a search in the sources' order, a branch per candidate, would
        // be a large part of the light pass's gather).
        const auto& candidates = latticeCandidates();
        for (int k = 0; k < mine.count; ++k) {
            const int i = mine.sample[k];
            const uint64_t holders = candidates.children[i] & present;
            if (holders == 0) {
                zero(i);
                continue;
            }
            const int c = std::countr_zero(holders);
            load(childBricks[c], candidates.offset[i][c], i);
        }
    }
}

template <Groups kGroups, bool kDirectional>
void gatherBlock(const Octree& o, const uint32_t childBricks[64], Block& block) {
    gatherLattice(
            childBricks,
            [&](uint32_t brick, uint32_t offset, int i) {
                loadSample<kGroups, kDirectional>(o, brick, offset, i, block);
            },
            [&](int i) { zeroSample<kGroups, kDirectional>(i, block); });
}

// Requests the cache lines that gatherBlock will read of the children with a brick (their
// first-choice samples, each line once), a node before its gather, so that they arrive while the
// node before it is filtered. Bit-identical: loads only.
// `light`: the pass reads the light records (a geometry pass without emitters does not).
// `recent`: the bricks requested lately (direct-mapped by brick index; kNull: none), one task's,
// which are not requested again. Neighbouring parents share half their 64 children or more, whose
// lines are still in the cache: requesting them again stalls the level loop, for no use. 512
// bricks: measured better than 2048, about as good as 128 or 256.
constexpr uint32_t kRecentBricks = 512;
void prefetchBlock(const Octree& o, const uint32_t childBricks[64], bool directional, bool light,
                   uint32_t recent[kRecentBricks]) {
    const auto& firstChoices = firstChoiceSamples();
    // Every line of the records [first, last] of each array (the first-choice samples of a child
    // span 14 records at most: 4 or 5 lines of 16-byte records, 2 or 3 of 8-byte ones; one line
    // test per record would be most of the light pass's own loop).
    const auto span = [](const void* first, const void* last) {
        const uintptr_t end = reinterpret_cast<uintptr_t>(last) >> 6;
        for (uintptr_t l = reinterpret_cast<uintptr_t>(first) >> 6; l <= end; ++l)
            __builtin_prefetch(reinterpret_cast<const void*>(l << 6));
    };
    for (int t = 0; t < 64; ++t) {
        const uint32_t brick = childBricks[t];
        if (brick == kNull) continue;
        uint32_t& slot = recent[brick % kRecentBricks];
        if (slot == brick) continue;
        slot = brick;
        const FirstChoices& mine = firstChoices[size_t(t)];
        const uint32_t first = mine.offset[0], last = mine.offset[mine.count - 1];
        const size_t s = svo::brickSampleIndex(brick, first), e = svo::brickSampleIndex(brick, last);
        span(&o.bricks.surface[s], &o.bricks.surface[e]);
        if (light) span(&o.bricks.light[s], &o.bricks.light[e]);
        if (!directional) continue;
        for (uint32_t f = 0; f < svo::kFaces; ++f)
            span(&o.directional.opacityRadiance[svo::directionalIndex(brick, f, first)],
                 &o.directional.opacityRadiance[svo::directionalIndex(brick, f, last)]);
    }
}

// The isotropic groups of the directional layers' sources on the leaf level, where children
// have no directions (their isotropic values are read).
constexpr int kIsoForDir[kDirGroups] = {kIsoOpacityRadiance, kIsoColor, kIsoEmission};

// The tent along one axis of a child-lattice row: parent sample k (0..2) of 7 values at stride
// `stride`, the values 2k, 2k + 1, 2k + 2 (the tent is separable: the 3D filter is three of
// these, and the directional layers are two). V: a group of 4 floats, or two groups side by side
// (the light pass, Float8): the same sums per lane.
template <typename V>
inline V tent(const V* row, int stride, int k) {
    return kTent[0] * row[2 * k * stride] + kTent[1] * row[(2 * k + 1) * stride] +
           kTent[2] * row[(2 * k + 2) * stride];
}

// The block's values filtered along x: [z][y][kx], 7 × 7 × 3; along y: [z][ky][x], 7 × 3 × 7.
template <typename V>
struct AlongXOf {
    V v[7][7][3];
};
template <typename V>
struct AlongYOf {
    V v[7][3][7];
};
using AlongX = AlongXOf<Float4>;
using AlongY = AlongYOf<Float4>;
template <typename V>
void filterAlongX(const V* block, AlongXOf<V>& out) {
    for (int z = 0; z < 7; ++z)
        for (int y = 0; y < 7; ++y)
            for (int k = 0; k < 3; ++k) out.v[z][y][k] = tent(block + 7 * y + 49 * z, 1, k);
}
template <typename V>
void filterAlongY(const V* block, AlongYOf<V>& out) {
    for (int z = 0; z < 7; ++z)
        for (int k = 0; k < 3; ++k)
            for (int x = 0; x < 7; ++x) out.v[z][k][x] = tent(block + x + 49 * z, 7, k);
}

// A face's layers (mipmap.h): for axis a, the 7 child-lattice layers along a, each tent-filtered
// across to the 3×3 parent samples [v][u], u and v the other axes in order (x before y before z).
template <typename V>
using LayersOf = V[7][3][3];
using Layers = LayersOf<Float4>;

// From the block filtered along one of the axes across: axis x from AlongY (then z), axis y from
// AlongX (then z), axis z from AlongX (then y).
template <typename V>
void layersX(const AlongYOf<V>& ay, LayersOf<V>& l) {
    for (int x = 0; x < 7; ++x)
        for (int kz = 0; kz < 3; ++kz)
            for (int ky = 0; ky < 3; ++ky) l[x][kz][ky] = tent(&ay.v[0][ky][x], 21, kz);
}
template <typename V>
void layersY(const AlongXOf<V>& ax, LayersOf<V>& l) {
    for (int y = 0; y < 7; ++y)
        for (int kz = 0; kz < 3; ++kz)
            for (int kx = 0; kx < 3; ++kx) l[y][kz][kx] = tent(&ax.v[0][y][kx], 21, kz);
}
template <typename V>
void layersZ(const AlongXOf<V>& ax, LayersOf<V>& l) {
    for (int z = 0; z < 7; ++z)
        for (int ky = 0; ky < 3; ++ky)
            for (int kx = 0; kx < 3; ++kx) l[z][ky][kx] = tent(&ax.v[z][0][kx], 3, ky);
}

// The isotropic parent samples [kz][ky][kx] from the z layers (the block filtered in x and y).
template <typename V>
void isoFromLayersZ(const LayersOf<V>& lz, V out[27]) {
    for (int kz = 0; kz < 3; ++kz)
        for (int ky = 0; ky < 3; ++ky)
            for (int kx = 0; kx < 3; ++kx) out[kx + 3 * ky + 9 * kz] = tent(&lz[0][ky][kx], 9, kz);
}

// Per layer of an axis and parent sample across, its opacity corrected to its thickness and the
// factor that takes its colour-like values along (mipmap.h): the layers at even indices are the
// outer ones, half a child spacing thick, of every parent sample they touch (on either face), the
// odd ones the middle ones, a whole spacing.
struct LayerOpacity {
    float corrected[7][3][3];
    float colorScale[7][3][3];
};

// `opacity`: the first layer entry's opacity, the others `stride` floats apart.
void layerOpacity(const float* opacity, int stride, LayerOpacity& out) {
    static_assert(kLayerThickness[0] == 0.5f && kLayerThickness[1] == 1.0f && kLayerThickness[2] == 0.5f);
    // The 63 entries [p][v][u] in order; the outer layers' 36 (even p), their square roots and
    // scales eight at a time (scalar, this function would be a large part of a light pass's
    // filtering; over all 63, the middle layers' roots and divisions would go unused).
    constexpr int kEntries = 7 * 3 * 3, kOuter = 4 * 9, kPadded = 40;
    static_assert(sizeof(out.corrected) == kEntries * sizeof(float));
    float a[kEntries];
    alignas(32) float outer[kPadded], root[kPadded], scale[kPadded];
    for (int i = 0; i < kEntries; ++i) a[i] = std::min(opacity[i * stride], 1.0f);
    for (int q = 0; q < 4; ++q)
        for (int k = 0; k < 9; ++k) outer[9 * q + k] = a[18 * q + k];
    for (int i = kOuter; i < kPadded; ++i) outer[i] = 0.0f;
#if defined(__AVX__)
    for (int i = 0; i < kPadded; i += 8) {
        const __m256 r = _mm256_sqrt_ps(_mm256_sub_ps(_mm256_set1_ps(1.0f), _mm256_load_ps(outer + i)));
        _mm256_store_ps(root + i, r);
        _mm256_store_ps(scale + i,
                        _mm256_div_ps(_mm256_set1_ps(1.0f), _mm256_add_ps(_mm256_set1_ps(1.0f), r)));
    }
#else
    for (int i = 0; i < kPadded; ++i) {
        root[i] = std::sqrt(1.0f - outer[i]);
        scale[i] = 1.0f / (1.0f + root[i]);
    }
#endif
    // Layer by layer (9 entries each), so that the loops vectorize.
    for (int p = 0; p < 7; ++p) {
        float* corrected = &out.corrected[p][0][0];
        float* colorScale = &out.colorScale[p][0][0];
        if (p & 1) {
            for (int k = 0; k < 9; ++k) corrected[k] = a[9 * p + k], colorScale[k] = 1.0f;
        } else {
            // α' = 1 − (1 − α)^½, a square root (powf would show in a full filter's time);
            // colour scales by α'/α = 1 / (1 + √(1 − α)), which is the thickness ½ in the
            // limit α → 0 (no division by a vanishing opacity).
            const int first = 9 * (p / 2);
            for (int k = 0; k < 9; ++k)
                corrected[k] = 1.0f - root[first + k], colorScale[k] = scale[first + k];
        }
    }
}

// Group `half` (0 or 1) of a value: the value itself, or one of a Float8's two groups.
inline Float4 groupOf(const Float4& v, int) {
    return v;
}
inline Float4 groupOf(const Float8& v, int half) {
    Float4 g;
    std::memcpy(&g, reinterpret_cast<const float*>(&v) + 4 * half, sizeof(g));
    return g;
}

// Composites one face's layers front to back into its 27 directional samples (mipmap.h), from
// group `half` of the layers' values. Templated on the face, so that the axis's index arithmetic
// is constant: with a run-time face, its sample index would go through the stack, in the
// composite's hottest instructions.
template <int kGroups, uint32_t kFace, typename V, bool kOpacity>
void compositeFace(const LayersOf<V>* const layers[], int half, const LayerOpacity& lo, Float4 out[][27],
                   float opacity[27]) {
    constexpr int kAxis = int(kFace / 2);
    constexpr bool kPositive = kFace & 1;
    // Sample (ka, kv, ku) of the face's axis and the two across is brick sample ka·sa + kv·sv + ku·su.
    constexpr int kStride[3] = {1, 3, 9};
    constexpr int sa = kStride[kAxis], su = kStride[kAxis == 0 ? 1 : 0], sv = kStride[kAxis == 2 ? 1 : 2];
    for (int ka = 0; ka < 3; ++ka)
        for (int kv = 0; kv < 3; ++kv)
            for (int ku = 0; ku < 3; ++ku) {
                Float4 sum[kGroups] = {};
                float alpha = 0.0f, transmittance = 1.0f;
                for (int layer = 0; layer < 3; ++layer) {
                    const int p = 2 * ka + (kPositive ? layer : 2 - layer);  // front to back
                    const float corrected = lo.corrected[p][kv][ku];
                    const float scale = transmittance * lo.colorScale[p][kv][ku];
                    for (int g = 0; g < kGroups; ++g)
                        sum[g] += scale * groupOf((*layers[g])[p][kv][ku], half);
                    if constexpr (kOpacity) alpha += transmittance * corrected;
                    transmittance *= 1.0f - corrected;
                }
                const int i = ka * sa + ku * su + kv * sv;
                for (int g = 0; g < kGroups; ++g) out[g][i] = sum[g];
                if constexpr (kOpacity) opacity[i] = alpha;
            }
}

// kOpacity: the composited opacities too (`opacity`; a light pass does not write them).
template <int kGroups, typename V, bool kOpacity = true>
void compositeFace(const LayersOf<V>* const layers[], int half, const LayerOpacity& lo, uint32_t face,
                   Float4 out[][27], float opacity[27]) {
    using Composite = void (*)(const LayersOf<V>* const[], int, const LayerOpacity&, Float4[][27], float[27]);
    static constexpr Composite kFaces[svo::kFaces] = {
            compositeFace<kGroups, 0, V, kOpacity>, compositeFace<kGroups, 1, V, kOpacity>,
            compositeFace<kGroups, 2, V, kOpacity>, compositeFace<kGroups, 3, V, kOpacity>,
            compositeFace<kGroups, 4, V, kOpacity>, compositeFace<kGroups, 5, V, kOpacity>};
    kFaces[face](layers, half, lo, out, opacity);
}

// One parent node's brick from its children's block, by separable tents (three 1D passes for
// the isotropic values; the directional layers are two of them, shared between axes: the block
// filtered along x gives the y and z layers and the isotropic sums). Templated on the attributes
// and on whether the children are directional, so that the group loops have constant trip
// counts. Not a direct 27-tap sum per sample with run-time axis indexing: its index arithmetic
// through the stack would be most of the filter's time.
template <Groups kGroups, bool kChildDirectional>
void filterNode(Octree& o, uint32_t brick, const Block& block) {
    static_assert(kGroups.geometry, "the light alone: filterLightNode");
    constexpr bool kLight = kGroups.light, kEmission = kGroups.emission;
    constexpr int isoGroups = kGroups.isoCount();
    constexpr Groups::List dirGroups = kGroups.dirList();
    const bool anisotropic = o.anisotropic;
    AlongX ax;
    AlongY ay;
    Layers lz;
    Float4 iso[kIsoGroups][27];
    // Leaf children: the directional layers come from the isotropic groups (kIsoForDir), per
    // axis, and both faces of an axis share them.
    Layers shared[3][kDirGroups];
    for (int g = 0; g < isoGroups; ++g) {
        if (!kGroups.filters(g)) continue;
        filterAlongX(block.iso[g], ax);
        int dirGroup = -1;
        if (!kChildDirectional && anisotropic)
            for (int k = 0; k < dirGroups.count; ++k)
                if (kIsoForDir[dirGroups.group[k]] == g) dirGroup = dirGroups.group[k];
        Layers& z = dirGroup >= 0 ? shared[2][dirGroup] : lz;
        layersZ(ax, z);
        isoFromLayersZ(z, iso[g]);
        if (dirGroup >= 0) {
            layersY(ax, shared[1][dirGroup]);
            filterAlongY(block.iso[g], ay);
            layersX(ay, shared[0][dirGroup]);
        }
    }
    for (uint32_t kz = 0; kz < 3; ++kz)
        for (uint32_t ky = 0; ky < 3; ++ky)
            for (uint32_t kx = 0; kx < 3; ++kx) {
                const uint32_t offset = svo::brickSampleOffset(kx, ky, kz);
                const size_t s = svo::brickSampleIndex(brick, offset);
                if constexpr (kLight) {
                    o.bricks.light[s].radiance = narrow3(iso[kIsoOpacityRadiance][offset], 1);
                    o.bricks.surface[s].lightDir = narrow3(iso[kIsoLightDir][offset], 0);
                }
                o.bricks.surface[s].opacity = iso[kIsoOpacityRadiance][offset][0];
                if constexpr (kGroups.color) o.bricks.color[s] = narrow3(iso[kIsoColor][offset], 0);
                o.bricks.surface[s].normal = narrow3(iso[kIsoNormal][offset], 0);
                if constexpr (kEmission) o.bricks.light[s].emission = narrow3(iso[kIsoEmission][offset], 0);
            }
    if (!anisotropic) return;
    Layers own[kDirGroups];
    Float4 out[kDirGroups][27];
    float opacity[27];
    LayerOpacity lo;
    for (uint32_t f = 0; f < svo::kFaces; ++f) {
        const int axis = int(f / 2);
        const Layers* layers[kDirGroups];  // by slot of dirGroups
        for (int k = 0; k < dirGroups.count; ++k) {
            const int g = dirGroups.group[k];
            if constexpr (kChildDirectional) {
                const Float4* faceBlock = block.dir[f][g];
                if (axis == 0) {
                    filterAlongY(faceBlock, ay);
                    layersX(ay, own[g]);
                } else {
                    filterAlongX(faceBlock, ax);
                    if (axis == 1)
                        layersY(ax, own[g]);
                    else
                        layersZ(ax, own[g]);
                }
                layers[k] = &own[g];
            } else {
                layers[k] = &shared[axis][g];
            }
        }
        // Leaf children: both faces of an axis share the layers, and so their opacities.
        static_assert(dirGroups.group[0] == kDirOpacityRadiance);
        if (kChildDirectional || f % 2 == 0) layerOpacity(&(*layers[0])[0][0][0][0], 4, lo);
        compositeFace<dirGroups.count>(layers, 0, lo, f, out, opacity);
        constexpr int kColorSlot = kGroups.dirSlot(kDirColor), kEmissionSlot = kGroups.dirSlot(kDirEmission);
        for (uint32_t i = 0; i < uint32_t(svo::kBrickSamples); ++i) {
            const size_t ds = svo::directionalIndex(brick, f, i);  // i is brickSampleOffset's order
            if constexpr (kLight) o.directional.opacityRadiance[ds].radiance = narrow3(out[0][i], 1);
            o.directional.opacityRadiance[ds].opacity = opacity[i];
            if constexpr (kColorSlot >= 0) o.directional.color[ds] = narrow3(out[kColorSlot][i], 0);
            if constexpr (kEmissionSlot >= 0) o.directional.emission[ds] = narrow3(out[kEmissionSlot][i], 0);
        }
    }
}

// The light pass (FilterAttributes::Light): its groups in pairs, two groups of 4 floats side by
// side in one AVX register, filtered at once with the same sums per lane as one group at a time:
// the isotropic opacity + radiance with the light direction, and per axis its two faces'
// opacity + radiance (they are filtered along the same axes). Half the tents' instructions of
// the groups one by one.
struct LightBlock {
    Float8 iso[kBlockSamples];     // (α, L) | (l, 0)
    Float8 dir[3][kBlockSamples];  // axis a: face 2a's (α, L) | face 2a + 1's
};

inline Float8 pairOf(Float4 a, Float4 b) {
    return __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7);
}

template <bool kDirectional>
void gatherLightBlock(const Octree& o, const uint32_t childBricks[64], LightBlock& block) {
    const BrickPool& b = o.bricks;
    const DirectionalPool& d = o.directional;
    gatherLattice(
            childBricks,
            [&](uint32_t brick, uint32_t offset, int i) {
                // The records' halves: (α, n, l, 0) and (L, e, 0, 0), each widened in one
                // conversion, to (α, L) | (l, 0).
                const size_t s = svo::brickSampleIndex(brick, offset);
                const Float8 surface = widen8(halves(b.surface[s])), light = widen8(halves(b.light[s]));
                block.iso[i] = __builtin_shufflevector(surface, light, 0, 8, 9, 10, 4, 5, 6, 7);
                if constexpr (kDirectional)
                    for (uint32_t a = 0; a < 3; ++a)
                        block.dir[a][i] = pairOf(
                                widen4(halves(
                                        d.opacityRadiance[svo::directionalIndex(brick, 2 * a, offset)])),
                                widen4(halves(
                                        d.opacityRadiance[svo::directionalIndex(brick, 2 * a + 1, offset)])));
            },
            [&](int i) {
                block.iso[i] = Float8{};
                if constexpr (kDirectional)
                    for (auto& axis : block.dir) axis[i] = Float8{};
            });
}

// filterNode's light alone, the groups in pairs (LightBlock).
template <bool kChildDirectional>
void filterLightNode(Octree& o, uint32_t brick, const LightBlock& block) {
    AlongXOf<Float8> ax;
    AlongYOf<Float8> ay;
    LayersOf<Float8> layers[3];  // per axis
    Float8 iso[27];
    filterAlongX(block.iso, ax);
    layersZ(ax, layers[2]);
    isoFromLayersZ(layers[2], iso);
    for (uint32_t offset = 0; offset < uint32_t(svo::kBrickSamples); ++offset) {
        const size_t s = svo::brickSampleIndex(brick, offset);
        // (α, L) | (l, 0): the radiance is lanes 1–3, the light direction 4–6.
        storeRadianceLightDir(__builtin_shufflevector(iso[offset], iso[offset], 1, 2, 3, 0, 4, 5, 6, 7),
                              o.bricks.light[s], o.bricks.surface[s]);
    }
    if (!o.anisotropic) return;
    if constexpr (!kChildDirectional) {
        // Leaf children: every face's layers from the isotropic opacity + radiance (group 0).
        layersY(ax, layers[1]);
        filterAlongY(block.iso, ay);
        layersX(ay, layers[0]);
    } else {
        filterAlongY(block.dir[0], ay);
        layersX(ay, layers[0]);
        filterAlongX(block.dir[1], ax);
        layersY(ax, layers[1]);
        filterAlongX(block.dir[2], ax);
        layersZ(ax, layers[2]);
    }
    Float4 out[1][27];
    LayerOpacity lo;
    for (uint32_t f = 0; f < svo::kFaces; ++f) {
        const LayersOf<Float8>* faceLayers[1] = {&layers[f / 2]};
        // Leaf children: both faces of an axis share its layers and their opacities.
        const int half = kChildDirectional ? int(f % 2) : 0;
        if (kChildDirectional || f % 2 == 0) layerOpacity(&layers[f / 2][0][0][0][0] + 4 * half, 8, lo);
        compositeFace<1, Float8, false>(faceLayers, half, lo, f, out, nullptr);
        // Two samples' radiance (lanes 1–3 of each) per conversion.
        svo::OpacityRadiance* face = &o.directional.opacityRadiance[svo::directionalIndex(brick, f, 0)];
        for (uint32_t i = 0; i + 1 < uint32_t(svo::kBrickSamples); i += 2)
            storeRadiancePair(pairOf(out[0][i], out[0][i + 1]), &face[i]);
        face[svo::kBrickSamples - 1].radiance = narrow3(out[0][svo::kBrickSamples - 1], 1);
    }
}

// What a thread filters in (filterLevel keeps one per thread).
struct Scratch {
    Block block;
    LightBlock light;
};

// One node: its block gathered from its children's bricks, then filtered into its brick.
template <Groups kGroups, bool kChildDirectional>
void gatherAndFilter(Octree& o, uint32_t brick, const uint32_t childBricks[64], Scratch& scratch) {
    gatherBlock<kGroups, kChildDirectional>(o, childBricks, scratch.block);
    filterNode<kGroups, kChildDirectional>(o, brick, scratch.block);
}

template <bool kChildDirectional>
void gatherAndFilterLight(Octree& o, uint32_t brick, const uint32_t childBricks[64], Scratch& scratch) {
    gatherLightBlock<kChildDirectional>(o, childBricks, scratch.light);
    filterLightNode<kChildDirectional>(o, brick, scratch.light);
}

using Filter = void (*)(Octree&, uint32_t, const uint32_t[64], Scratch&);

// The pass's gatherAndFilter: every combination of the geometry's flags (the light alone has none).
template <bool kLight, bool kEmission, bool kColor>
Filter geometryFilter(bool childDirectional) {
    constexpr Groups kGroups{true, kLight, kEmission, kColor};
    return childDirectional ? gatherAndFilter<kGroups, true> : gatherAndFilter<kGroups, false>;
}

Filter pickFilter(Groups g, bool childDirectional) {
    if (!g.geometry) return childDirectional ? gatherAndFilterLight<true> : gatherAndFilterLight<false>;
    using Pick = Filter (*)(bool);
    static constexpr Pick kPicks[2][2][2] = {
            {{geometryFilter<false, false, false>, geometryFilter<false, false, true>},
             {geometryFilter<false, true, false>, geometryFilter<false, true, true>}},
            {{geometryFilter<true, false, false>, geometryFilter<true, false, true>},
             {geometryFilter<true, true, false>, geometryFilter<true, true, true>}}};
    return kPicks[g.light][g.emission][g.color](childDirectional);
}

}  // namespace

void filterLevel(Octree& o, int level, const LevelNeighborhood& hood, FilterAttributes what,
                 const std::vector<uint8_t>* changed) {
    const bool geometry = what != FilterAttributes::Light;
    const Groups groups{geometry, what != FilterAttributes::Geometry, geometry && o.emissive,
                        geometry && o.bricks.hasColor()};
    const uint32_t start = o.levelStart[size_t(level)];
    const uint32_t count = o.levelNodeCount(level);
    const bool childDirectional = o.anisotropic && level + 1 < o.leafLevel;
    const Filter filter = pickFilter(groups, childDirectional);
    // A light pass: whether each node's own children have light (BrickPool::lit), so that a node
    // whose neighbourhood's children are all dark and which holds zeros is left out before its 64
    // children are looked up (the neighbourhood's children are among its 27 nodes' own).
    const bool lightOnly = groups.light && !groups.geometry;
    PoolArray<uint8_t> ownLit(lightOnly ? count : 0);
    if (lightOnly)
        tbb::parallel_for(tbb::blocked_range<uint32_t>(0, count, 1024),
                          [&](const tbb::blocked_range<uint32_t>& r) {
                              for (uint32_t i = r.begin(); i < r.end(); ++i) {
                                  const uint32_t children = o.nodes[start + i].children;
                                  bool any = false;
                                  for (uint32_t c = 0; c < 8 && children != kNull && !any; ++c) {
                                      const uint32_t brick = o.nodes[children + c].brick;
                                      any = brick != kNull && o.bricks.lit[brick];
                                  }
                                  ownLit[i] = any;
                              }
                          });
    const auto darkAround = [&](uint32_t i) {
        for (const uint32_t p : hood[i])
            if (p != kNull && ownLit[p - start]) return false;
        return true;
    };
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, count, 16), [&](const tbb::blocked_range<uint32_t>& r) {
        // One scratch (the blocks) per thread, kept: a new 126 KB block per task
        // (value-initialised) would be a page fault and a clearing of fresh pages each time, a
        // large part of a static build. Every entry that a filter reads is written by its gather
        // first.
        static thread_local std::unique_ptr<Scratch> block;
        if (!block) block.reset(new Scratch);
        const auto filtered = [&](uint32_t i) {
            return o.nodes[start + i].brick != kNull && !(changed && !(*changed)[start + i]);
        };
        uint32_t bricks[2][64];
        uint32_t recent[kRecentBricks];
        std::fill(recent, recent + kRecentBricks, kNull);
        int next = 0;
        uint32_t pendingBrick = kNull;  // the node filtered next, its children in bricks[1 − next]
        for (uint32_t i = r.begin(); i < r.end(); ++i) {
            if (!filtered(i)) continue;
            const uint32_t brick = o.nodes[start + i].brick;
            if (lightOnly && !o.bricks.lit[brick] && darkAround(i)) continue;
            childBricksOf(o, hood[i], bricks[next]);
            if (groups.light) {
                // A node's light is a weighted sum of its children's: with all of them dark, its
                // is zero, and a light pass leaves it as it is where it holds zeros already
                // (BrickPool::lit).
                bool dark = true;
                for (const uint32_t c : bricks[next])
                    if (c != kNull && o.bricks.lit[c]) {
                        dark = false;
                        break;
                    }
                if (dark && !groups.geometry && !o.bricks.lit[brick]) continue;
                o.bricks.lit[brick] = !dark;
            }
            prefetchBlock(o, bricks[next], childDirectional, groups.light || groups.emission, recent);
            if (pendingBrick != kNull) filter(o, pendingBrick, bricks[1 - next], *block);
            pendingBrick = brick;
            next = 1 - next;
        }
        if (pendingBrick != kNull) filter(o, pendingBrick, bricks[1 - next], *block);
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
                                      // The tile's 8 flags as one word.
                                      uint64_t flags;
                                      std::memcpy(&flags, &changed[o.nodes[p].children], sizeof(flags));
                                      dirty = flags != 0;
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
