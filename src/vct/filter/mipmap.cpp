#include "vct/filter/mipmap.h"

#include <atomic>

#include <tbb/parallel_for.h>

#include "vct/core/check.h"

namespace vct {
namespace {

using svo::kNull;

// A child-lattice sample: all attributes, plus the directional ones when the child is inner.
struct LatticeValue {
    float opacity = 0.0f;
    vec3 color{0.0f}, normal{0.0f}, emission{0.0f}, radiance{0.0f}, lightDir{0.0f};
};
struct DirectionalValue {
    float opacity = 0.0f;
    vec3 color{0.0f}, emission{0.0f}, radiance{0.0f};
};

constexpr float kTent[3] = {0.25f, 0.5f, 0.25f};
constexpr float kLayerThickness[3] = {0.5f, 1.0f, 0.5f};

// The 7×7×7 child-lattice block around a parent node (global child-lattice indices 4c−1 … 4c+5).
struct Block {
    LatticeValue iso[343];
    DirectionalValue dir[svo::kFaces][343];
};

void gatherBlock(const Octree& o, const std::array<uint32_t, 27>& hood, bool childDirectional, bool lightOnly,
                 Block& block) {
    // Child nodes 2c−1 … 2c+2 per axis (t = 0..3): children of the parent's neighbourhood.
    uint32_t childBricks[64];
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
    const BrickPool& b = o.bricks;
    const DirectionalPool& d = o.directional;
    for (int bz = 0; bz < 7; ++bz)
        for (int by = 0; by < 7; ++by)
            for (int bx = 0; bx < 7; ++bx) {
                // Lattice index r = b + 1 relative to child node 2c−1: node r/2 at local r%2, or, on
                // a node border (r even), node r/2 − 1 at local 2 — the first that has a brick.
                const int r[3] = {bx + 1, by + 1, bz + 1};
                uint32_t brick = kNull, offset = 0;
                for (int alt = 0; alt < 8 && brick == kNull; ++alt) {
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
                    const uint32_t cb = childBricks[node[0] + 4 * node[1] + 16 * node[2]];
                    if (cb == kNull) continue;
                    brick = cb;
                    offset = svo::brickSampleOffset(uint32_t(local[0]), uint32_t(local[1]),
                                                    uint32_t(local[2]));
                }
                const int i = bx + 7 * by + 49 * bz;
                LatticeValue& v = block.iso[i];
                if (brick == kNull) {
                    v = LatticeValue{};
                    if (o.anisotropic)
                        for (auto& f : block.dir) f[i] = DirectionalValue{};
                    continue;
                }
                const size_t s = svo::brickSampleIndex(brick, offset);
                v.opacity = b.opacity[s];
                v.radiance = b.radiance[s];
                v.lightDir = b.lightDir[s];
                if (!lightOnly) {
                    v.color = b.color[s];
                    v.normal = b.normal[s];
                    v.emission = b.emission[s];
                }
                if (!o.anisotropic || !childDirectional) continue;  // leaf children: iso is read
                for (uint32_t f = 0; f < svo::kFaces; ++f) {
                    DirectionalValue& dv = block.dir[f][i];
                    const size_t ds = svo::directionalIndex(brick, f, offset);
                    dv.opacity = d.opacity[ds];
                    dv.radiance = d.radiance[ds];
                    if (!lightOnly) {
                        dv.color = d.color[ds];
                        dv.emission = d.emission[ds];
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
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, count, 16), [&](const tbb::blocked_range<uint32_t>& r) {
        auto block = std::make_unique<Block>();
        for (uint32_t i = r.begin(); i < r.end(); ++i) {
            const svo::Node& node = o.nodes[start + i];
            if (node.brick == kNull || (changed && !(*changed)[start + i])) continue;
            gatherBlock(o, hood[i], childDirectional, lightOnly, *block);
            for (uint32_t kz = 0; kz < 3; ++kz)
                for (uint32_t ky = 0; ky < 3; ++ky)
                    for (uint32_t kx = 0; kx < 3; ++kx) {
                        // Parent sample k sits at block index 2k + 1; the tent covers 2k … 2k + 2.
                        LatticeValue acc;
                        for (int dz = 0; dz < 3; ++dz)
                            for (int dy = 0; dy < 3; ++dy)
                                for (int dx = 0; dx < 3; ++dx) {
                                    const float w = kTent[dx] * kTent[dy] * kTent[dz];
                                    const LatticeValue& v =
                                            block->iso[(2 * int(kx) + dx) + 7 * (2 * int(ky) + dy) +
                                                       49 * (2 * int(kz) + dz)];
                                    acc.opacity += w * v.opacity;
                                    acc.color += w * v.color;
                                    acc.normal += w * v.normal;
                                    acc.emission += w * v.emission;
                                    acc.radiance += w * v.radiance;
                                    acc.lightDir += w * v.lightDir;
                                }
                        const uint32_t offset = svo::brickSampleOffset(kx, ky, kz);
                        const size_t s = svo::brickSampleIndex(node.brick, offset);
                        o.bricks.radiance[s] = acc.radiance;
                        o.bricks.lightDir[s] = acc.lightDir;
                        if (!lightOnly) {
                            o.bricks.opacity[s] = acc.opacity;
                            o.bricks.color[s] = acc.color;
                            o.bricks.normal[s] = acc.normal;
                            o.bricks.emission[s] = acc.emission;
                        }
                        if (!o.anisotropic) continue;
                        const int k[3] = {int(kx), int(ky), int(kz)};
                        // The 2D tent of layer `along` across `axis`, from the children's values
                        // for face f — their isotropic ones on the leaf level, where both faces of
                        // an axis then share the layers (computed once: the same sums).
                        DirectionalValue layers[3];
                        auto layerValue = [&](uint32_t f, int axis, int along) {
                            const int ua = (axis + 1) % 3, va = (axis + 2) % 3;
                            DirectionalValue lv;
                            for (int dv = 0; dv < 3; ++dv)
                                for (int du = 0; du < 3; ++du) {
                                    int bi[3];
                                    bi[axis] = 2 * k[axis] + along;
                                    bi[ua] = 2 * k[ua] + du;
                                    bi[va] = 2 * k[va] + dv;
                                    const int bIndex = bi[0] + 7 * bi[1] + 49 * bi[2];
                                    const float w = kTent[du] * kTent[dv];
                                    if (childDirectional) {
                                        const DirectionalValue& v = block->dir[f][bIndex];
                                        lv.opacity += w * v.opacity;
                                        lv.color += w * v.color;
                                        lv.emission += w * v.emission;
                                        lv.radiance += w * v.radiance;
                                    } else {
                                        const LatticeValue& v = block->iso[bIndex];
                                        lv.opacity += w * v.opacity;
                                        lv.color += w * v.color;
                                        lv.emission += w * v.emission;
                                        lv.radiance += w * v.radiance;
                                    }
                                }
                            return lv;
                        };
                        for (uint32_t f = 0; f < svo::kFaces; ++f) {
                            const int axis = int(f / 2);
                            const bool positive = f & 1;
                            if (childDirectional || !positive)  // faces 2a, 2a + 1: −, then +
                                for (int along = 0; along < 3; ++along)
                                    layers[along] = layerValue(f, axis, along);
                            DirectionalValue out;
                            float transmittance = 1.0f;
                            for (int layer = 0; layer < 3; ++layer) {
                                const int along = positive ? layer : 2 - layer;  // front to back
                                const DirectionalValue& lv = layers[along];
                                const float t = kLayerThickness[along];
                                const float a = std::min(lv.opacity, 1.0f);
                                // The thicknesses are ½ and 1: (1 − a)^½ is a square root (a tenth of
                                // a full filter's time went to powf).
                                static_assert(kLayerThickness[0] == 0.5f && kLayerThickness[2] == 0.5f);
                                const float corrected = t == 1.0f ? a : 1.0f - std::sqrt(1.0f - a);
                                // Colour scales with the corrected opacity; where there is none,
                                // with the thickness (the limit of α'/α as α → 0).
                                const float scale = a > 1e-8f ? corrected / a : t;
                                out.color += transmittance * scale * lv.color;
                                out.emission += transmittance * scale * lv.emission;
                                out.radiance += transmittance * scale * lv.radiance;
                                out.opacity += transmittance * corrected;
                                transmittance *= 1.0f - corrected;
                            }
                            const size_t ds = svo::directionalIndex(node.brick, f, offset);
                            o.directional.radiance[ds] = out.radiance;
                            if (!lightOnly) {
                                o.directional.opacity[ds] = out.opacity;
                                o.directional.color[ds] = out.color;
                                o.directional.emission[ds] = out.emission;
                            }
                        }
                    }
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
