#include "vct/inject/inject.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>

#include <tbb/parallel_for.h>

#include "vct/core/check.h"
#include "vct/core/rng.h"
#include "vct/render/lights.h"

namespace vct {
namespace {

using Splat = PhotonSplat;

// Where photons land: the index in voxels.cells of the cell containing a voxel-space point, or
// UINT32_MAX; a point within `slack` cells of a face also tries the cell across it (a hit on a cell
// face may belong to either). The cells are Morton-sorted, so the cells of an aligned block of 4³
// (a tile: 64 consecutive codes) are a run of the array: a tile's record is the run's first index
// and a 64-bit mask of which of its cells exist, and a cell is the first plus the count of the
// mask's bits below its own. The records are kept for the blocks of 16³ cells (64 tiles) that hold
// cells, found through a dense table of those blocks ((R/16)³ entries: 128 KB at R = 512). A
// lookup is one table read that the cache keeps and one record's line, where a binary search over
// the cells' keys in buckets of about 4 would be two dependent cache misses and a branch per step,
// each a misprediction as often as not (most of a photon's landing).
class CellFinder {
  public:
    // `buffers`: the tables of these cells where valid (InjectionCache), else memory to re-use.
    CellFinder(const Voxelization& voxels, CellFinderBuffers&& buffers)
        : blocks_(std::move(buffers.blocks)), tiles_(std::move(buffers.tiles)), grid_(voxels.grid) {
        const size_t n = voxels.cells.size();
        const uint32_t blocksPerAxis = uint32_t(std::max(1, voxels.grid.resolution / 16));
        const size_t blockCount = size_t(blocksPerAxis) * blocksPerAxis * blocksPerAxis;
        if (buffers.valid) {  // the same cells as the last injection: the tables are not rebuilt
            VCT_CHECK_EQ(blocks_.size(), blockCount);
            return;
        }
        const auto& cells = voxels.cells;
        const auto startsRun = [&](size_t i, int shift) {
            return i == 0 || (cells[i].morton >> shift) != (cells[i - 1].morton >> shift);
        };
        // The blocks that hold cells, numbered in key order: each marked by its first cell (one
        // writer per entry, in parallel), then counted.
        blocks_.assign(blockCount, 0);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i < r.end(); ++i)
                if (startsRun(i, 12)) blocks_[cells[i].morton >> 12] = 1;
        });
        uint32_t held = 0;
        for (uint32_t& b : blocks_) b = b ? held++ : kNone;
        // Each tile's record, written by its first cell from its run.
        tiles_.assign(size_t(held) * 64 * 2, 0);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i < r.end(); ++i) {
                if (!startsRun(i, 6)) continue;
                const uint32_t key = cells[i].morton;
                uint64_t mask = 0;
                for (size_t j = i; j < n && (cells[j].morton >> 6) == (key >> 6); ++j)
                    mask |= uint64_t(1) << (cells[j].morton & 63u);
                const size_t t = 2 * (size_t(blocks_[key >> 12]) * 64 + ((key >> 6) & 63u));
                tiles_[t] = mask;
                tiles_[t + 1] = i;
            }
        });
    }
    /// Gives back the tables, valid for these cells.
    CellFinderBuffers release() { return CellFinderBuffers{std::move(blocks_), std::move(tiles_), true}; }
    /// The cell containing voxel-space point p, or one across a face within `slack` of it, or
    /// UINT32_MAX. Every photon looks its cell up: keeping the last cell and what it held, for
    /// neighbouring photons that land in one cell (at ½ a cell apart, about every second one),
    /// costs more in mispredicted tests than the lookups it saves (measured slower).
    uint32_t find(vec3 p, float slack = 1e-3f) const {
        const ivec3 c(glm::floor(p));
        uint32_t found = lookup(c);
        const vec3 f = p - vec3(c);
        for (int a = 0; a < 3 && found == UINT32_MAX; ++a) {
            ivec3 d(0);
            if (f[a] < slack)
                d[a] = -1;
            else if (f[a] > 1.0f - slack)
                d[a] = 1;
            if (d[a] != 0) found = lookup(c + d);
        }
        return found;
    }

  private:
    static constexpr uint32_t kNone = UINT32_MAX;
    uint32_t lookup(ivec3 c) const {
        const int r = grid_.resolution;
        if (c.x < 0 || c.y < 0 || c.z < 0 || c.x >= r || c.y >= r || c.z >= r) return UINT32_MAX;
        const uint32_t key = mortonEncode(uint32_t(c.x), uint32_t(c.y), uint32_t(c.z));
        const uint32_t block = blocks_[key >> 12];
        if (block == kNone) return UINT32_MAX;
        const size_t t = 2 * (size_t(block) * 64 + ((key >> 6) & 63u));
        const uint64_t mask = tiles_[t], bit = uint64_t(1) << (key & 63u);
        if (!(mask & bit)) return UINT32_MAX;
        return uint32_t(tiles_[t + 1]) + uint32_t(std::popcount(mask & (bit - 1)));
    }
    std::vector<uint32_t> blocks_;
    std::vector<uint64_t> tiles_;  // per tile: its cells' mask, its first cell
    const VoxelGrid& grid_;
};

// Where a photon along `ray` lands, given the distance to what it hit (+∞: nothing): the voxel
// cell it hits, if any (UINT32_MAX). The hit point is taken along the ray: the triangle's vertices
// and its texture are not read (the cell's albedo reflects the light, at the reduce).
uint32_t landingCell(const CellFinder& cells, const VoxelGrid& grid, const Ray& ray, float distance) {
    if (!(distance < std::numeric_limits<float>::infinity())) return UINT32_MAX;
    return cells.find(grid.voxelFromWorld(ray.origin + distance * ray.dir));
}

// Appends the rows' photons to `out` in row order, the rows copied in parallel (a moving sun's
// photons are hundreds of thousands: copied by one thread, the others would wait).
template <typename T>
void appendRows(const std::vector<std::vector<T>>& rows, std::vector<T>& out) {
    std::vector<size_t> offset(rows.size() + 1, out.size());
    for (size_t j = 0; j < rows.size(); ++j) offset[j + 1] = offset[j] + rows[j].size();
    out.resize(offset.back());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, rows.size(), 8),
                      [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t j = r.begin(); j < r.end(); ++j)
                              std::copy(rows[j].begin(), rows[j].end(), out.begin() + ptrdiff_t(offset[j]));
                      });
}

// The photons of a light view's grid to trace: rows j0, j0 + 1, …, row j's photons i in
// [rows[j − j0].first, rows[j − j0].second).
struct PhotonRange {
    int j0 = 0;
    std::vector<std::pair<int, int>> rows;
};

// A directional light's view: photons (i, j) of a grid, each traced by `photon(i, j, rng, ray)`
// returning false for texels outside the light's support; `out` gets the cells they land in. Traced in
// packets of 4 × 4 neighbouring photons of 4 rows (parallel rays side by side: a square packet's rays share
// more of their traversal than a row's 16), landed as each packet returns, every row's in order.
template <typename PhotonFn>
void traceView(const RayScene& rays, const CellFinder& cells, const VoxelGrid& grid, const PhotonRange& range,
               uint64_t seed, PhotonFn&& photon, std::vector<uint32_t>& out, InjectionStats& stats) {
    constexpr int kRows = 4, kColumns = 4;
    const int rowCount = int(range.rows.size());
    std::vector<std::vector<uint32_t>> rows(static_cast<size_t>(rowCount));
    std::vector<uint64_t> traced(static_cast<size_t>(rowCount), 0);
    const int groups = (rowCount + kRows - 1) / kRows;
    tbb::parallel_for(tbb::blocked_range<int>(0, groups, 1), [&](const tbb::blocked_range<int>& r) {
        // Per row of the group, its photons' rays (none: outside the light's support).
        struct Photon {
            Ray ray;
            bool traced;
        };
        std::vector<Photon> photons[kRows];
        for (int group = r.begin(); group < r.end(); ++group) {
            const int jr0 = group * kRows, jr1 = std::min(rowCount, jr0 + kRows);
            int columns0 = INT32_MAX, columns1 = INT32_MIN;
            for (int jr = jr0; jr < jr1; ++jr) {
                const int j = range.j0 + jr;
                const auto [first, past] = range.rows[size_t(jr)];
                auto& ps = photons[jr - jr0];
                ps.resize(size_t(std::max(0, past - first)));
                for (int i = first; i < past; ++i) {
                    Rng rng(hashSeed(seed, uint64_t(j), uint64_t(i)), 0x1a7);
                    Photon& p = ps[size_t(i - first)];
                    p.traced = photon(i, j, rng, p.ray);
                    traced[size_t(jr)] += p.traced;
                }
                if (first < past) columns0 = std::min(columns0, first), columns1 = std::max(columns1, past);
                rows[size_t(jr)].reserve(ps.size());  // a photon lands once at most
            }
            // Each packet's photons land as it returns, each row's in column order.
            for (int i0 = columns0; i0 < columns1; i0 += kColumns) {
                Ray batch[16];
                std::vector<uint32_t>* rowOf[16];
                int count = 0;
                for (int jr = jr0; jr < jr1; ++jr) {
                    const auto [first, past] = range.rows[size_t(jr)];
                    for (int i = std::max(i0, first); i < std::min(past, i0 + kColumns); ++i) {
                        const Photon& p = photons[jr - jr0][size_t(i - first)];
                        if (!p.traced) continue;
                        batch[count] = p.ray;
                        rowOf[count++] = &rows[size_t(jr)];
                    }
                }
                float distances[16];
                rays.distance16(batch, count, distances);
                for (int k = 0; k < count; ++k) {
                    const uint32_t cell = landingCell(cells, grid, batch[k], distances[k]);
                    if (cell != UINT32_MAX) rowOf[k]->push_back(cell);
                }
            }
        }
    });
    appendRows(rows, out);
    for (const uint64_t t : traced) stats.photons += t;
}

// The photons of a directional view's grid that can hit anything. The grid (n × n photons of
// `step`, in basis (t, b) around `centre`, over [−radius, radius]²) covers the region's bounding
// sphere seen along the light; only the photons over the shadow of the geometry's bounds are
// traced: the rows over it, and in each row the photons over the shadow's part in that row's band
// (the shadow of a box is the convex hull of its 8 corners' shadows, so the band's part of it is
// spanned by the parts of the segments between corners that cross the band). Sponza at R = 512: a
// third of the grid over the shadow's bounding rectangle, and about 70 % of that over the shadow;
// the rays of the other 30 % would only miss the geometry's bounds, cheaply. They are the same
// photons, with the same seeds, in the same order, so the result keeps its bits.
PhotonRange photonsOverBounds(const Bounds& bounds, vec3 centre, vec3 t, vec3 b, float radius, float step,
                              int n) {
    if (!(bounds.min.x <= bounds.max.x)) return PhotonRange{};  // no geometry
    vec2 corner[8];
    float u0 = std::numeric_limits<float>::max(), u1 = -u0, v0 = u0, v1 = -u0;
    for (int k = 0; k < 8; ++k) {
        const vec3 p(k & 1 ? bounds.max.x : bounds.min.x, k & 2 ? bounds.max.y : bounds.min.y,
                     k & 4 ? bounds.max.z : bounds.min.z);
        corner[k] = vec2(glm::dot(p - centre, t), glm::dot(p - centre, b));
        u0 = std::min(u0, corner[k].x);
        u1 = std::max(u1, corner[k].x);
        v0 = std::min(v0, corner[k].y);
        v1 = std::max(v1, corner[k].y);
    }
    // Photon i lies in [−radius + i·step, −radius + (i + 1)·step); one photon of margin on each
    // side for the rounding of these bounds.
    const auto first = [&](float x) { return std::clamp(int(std::floor((x + radius) / step)) - 1, 0, n); };
    const auto past = [&](float x) { return std::clamp(int(std::ceil((x + radius) / step)) + 1, 0, n); };
    const int i0 = first(u0), i1 = past(u1), j0 = first(v0), j1 = past(v1);
    PhotonRange range{j0, std::vector<std::pair<int, int>>(size_t(std::max(0, j1 - j0)))};
    for (int j = j0; j < j1; ++j) {
        // The band of row j's photons, widened by a photon's margin on either side as above.
        const float lo = -radius + float(j - 1) * step, hi = -radius + float(j + 2) * step;
        float a = std::numeric_limits<float>::max(), z = -a;
        for (int p = 0; p < 8; ++p)
            for (int q = p; q < 8; ++q) {
                const vec2 e = corner[p], f = corner[q];
                if (std::max(e.y, f.y) < lo || std::min(e.y, f.y) > hi) continue;
                // The segment's part in the band: its ends' parameters clamped to it.
                float s0 = 0.0f, s1 = 1.0f;
                if (e.y != f.y) {
                    s0 = std::clamp((lo - e.y) / (f.y - e.y), 0.0f, 1.0f);
                    s1 = std::clamp((hi - e.y) / (f.y - e.y), 0.0f, 1.0f);
                }
                for (const float s : {s0, s1}) {
                    const float u = e.x + s * (f.x - e.x);
                    a = std::min(a, u);
                    z = std::max(z, u);
                }
            }
        auto& row = range.rows[size_t(j - j0)];
        row = a <= z ? std::pair(std::max(first(a), i0), std::min(past(z), i1)) : std::pair(i0, i0);
        row.second = std::max(row.first, row.second);
    }
    return range;
}

// A perspective view from a point or spot light over [−extent, extent]² at unit distance, at up
// to n × n photons. Photons must land at most `spacing` apart, which the full density n only
// needs as far away as the farthest corner of the region: the view is cut into coarse texels of
// kCoarse × kCoarse photons, rays through each texel's corners and centre find how far its
// surfaces are (a miss counts as the farthest), and the texel is traced with m × m photons,
// m = ⌈kCoarse · d / farthest⌉ for the largest of those distances d. Each photon carries the
// solid angle of its own texel, so the light's power is the same at any m.
constexpr int kCoarse = 8;

void tracePerspective(const RayScene& rays, const CellFinder& cells, const VoxelGrid& grid,
                      const Light& light, vec3 forward, vec3 right, vec3 up, float extent, int n,
                      float farthest, uint64_t seed, std::vector<Splat>& out, InjectionStats& stats) {
    const int nc = (n + kCoarse - 1) / kCoarse;
    const float coarseStep = 2.0f * extent / float(nc);
    auto rayAt = [&](float u, float v) {
        const vec3 dir = forward + u * right + v * up;
        return Ray{light.position, glm::normalize(dir)};
    };
    auto distance = [&](float u, float v) {
        const Hit hit = rays.intersect(rayAt(u, v));
        return hit.valid() ? hit.t : farthest;
    };
    // Distances through the coarse corners ((nc + 1)² rays) and centres (nc²).
    std::vector<float> corner(size_t(nc + 1) * size_t(nc + 1)), centre(size_t(nc) * size_t(nc));
    tbb::parallel_for(tbb::blocked_range<int>(0, nc + 1, 4), [&](const tbb::blocked_range<int>& r) {
        for (int j = r.begin(); j < r.end(); ++j)
            for (int i = 0; i <= nc; ++i) {
                corner[size_t(j) * size_t(nc + 1) + size_t(i)] =
                        distance(-extent + float(i) * coarseStep, -extent + float(j) * coarseStep);
                if (i < nc && j < nc)
                    centre[size_t(j) * size_t(nc) + size_t(i)] =
                            distance(-extent + (float(i) + 0.5f) * coarseStep,
                                     -extent + (float(j) + 0.5f) * coarseStep);
            }
    });
    std::vector<std::vector<Splat>> rows(static_cast<size_t>(nc));
    std::vector<uint64_t> traced(static_cast<size_t>(nc), 0);
    tbb::parallel_for(tbb::blocked_range<int>(0, nc, 1), [&](const tbb::blocked_range<int>& r) {
        for (int cj = r.begin(); cj < r.end(); ++cj) {
            auto& row = rows[size_t(cj)];
            for (int ci = 0; ci < nc; ++ci) {
                float d = centre[size_t(cj) * size_t(nc) + size_t(ci)];
                for (int c = 0; c < 4; ++c)
                    d = std::max(d, corner[size_t(cj + (c >> 1)) * size_t(nc + 1) + size_t(ci + (c & 1))]);
                const int m = std::clamp(int(std::ceil(float(kCoarse) * d / std::max(farthest, 1e-6f))), 1,
                                         kCoarse);
                const float step = coarseStep / float(m);
                // The texel's photons in packets of 16 rays (they leave one point side by side).
                Ray batch[16];
                vec3 flux[16];
                int count = 0;
                auto flush = [&] {
                    float distances[16];
                    rays.distance16(batch, count, distances);
                    for (int k = 0; k < count; ++k) {
                        const uint32_t cell = landingCell(cells, grid, batch[k], distances[k]);
                        if (cell != UINT32_MAX) row.push_back(Splat{cell, flux[k], -batch[k].dir});
                    }
                    count = 0;
                };
                for (int b = 0; b < m; ++b)
                    for (int a = 0; a < m; ++a) {
                        Rng rng(hashSeed(seed, uint64_t(cj) * uint64_t(nc) + uint64_t(ci),
                                         uint64_t(b * m + a)),
                                0x1a7);
                        const float u = -extent + float(ci) * coarseStep + (float(a) + rng.next()) * step;
                        const float v = -extent + float(cj) * coarseStep + (float(b) + rng.next()) * step;
                        const vec3 dir = forward + u * right + v * up;
                        const float len2 = glm::dot(dir, dir);
                        const vec3 unit = dir / std::sqrt(len2);
                        float falloff = 1.0f;
                        if (light.type == LightType::Spot) {
                            falloff = spotFalloff(light, glm::dot(unit, light.direction));
                            if (falloff <= 0.0f) continue;
                        }
                        ++traced[size_t(cj)];
                        // Solid angle of the texel: step² · cos³ / 1 at unit distance.
                        flux[count] = light.intensity * (falloff * step * step / (len2 * std::sqrt(len2)));
                        batch[count++] = Ray{light.position, unit};
                        if (count == 16) flush();
                    }
                flush();
            }
        }
    });
    appendRows(rows, out);
    for (const uint64_t t : traced) stats.photons += t;
}

}  // namespace

bool sameLight(const Light& a, const Light& b) {
    return a.type == b.type && a.position == b.position && a.direction == b.direction &&
           a.intensity == b.intensity && a.irradiance == b.irradiance && a.cosInner == b.cosInner &&
           a.cosOuter == b.cosOuter;
}

std::vector<CellLight> injectDeltaLights(const RayScene& rays, const Voxelization& voxels,
                                         const InjectionOptions& options, InjectionStats* statsOut,
                                         InjectionCache* cache, std::vector<uint8_t>* litCells) {
    const Scene& scene = rays.scene();
    const VoxelGrid& g = voxels.grid;
    const float h = g.cellSize();
    const float s = options.photonSpacing * h;  // metres
    const vec3 centre = g.origin + vec3(0.5f * g.size);
    const float radius = 0.5f * g.size * std::sqrt(3.0f);
    InjectionStats stats;
    std::vector<LightPhotons> perLight(scene.lights.size());
    const bool cached = cache && cache->photons.size() == scene.lights.size();
    CellFinder cells(voxels, cache ? std::move(cache->finder) : CellFinderBuffers{});
    uint64_t keptBytes = 0;

    for (size_t li = 0; li < scene.lights.size(); ++li) {
        const Light& light = scene.lights[li];
        LightPhotons& photons = perLight[li];
        if (cached && !cache->photons[li].empty() && sameLight(cache->lights[li], light)) {
            photons = std::move(cache->photons[li]);  // the light holds still: its photons too
            continue;
        }
        if (cached) {
            // A light that moved (or cells that changed): the old photons' memory is re-used
            // (fresh memory for millions of photons every frame would cost the page faults of its
            // growth: most of the Cornell box's point-light injection).
            photons = std::move(cache->photons[li]);
            photons.clear();
        }
        const uint64_t seed = hashSeed(options.seed, li);
        if (light.type == LightType::Directional) {
            if (maxComponent(light.irradiance) <= 0.0f) continue;
            const vec3 d = light.direction;
            vec3 t, b;
            makeBasis(d, t, b);
            const int n = std::max(1, int(std::ceil(2.0f * radius / s)));
            const float step = 2.0f * radius / float(n);
            photons.flux = light.irradiance * step * step;
            photons.toLight = -glm::normalize(d);
            const PhotonRange range = photonsOverBounds(rays.bounds(), centre, t, b, radius, step, n);
            traceView(
                    rays, cells, g, range, seed,
                    [&](int i, int j, Rng& rng, Ray& ray) {
                        const float u = -radius + (float(i) + rng.next()) * step;
                        const float v = -radius + (float(j) + rng.next()) * step;
                        ray = Ray{centre - d * (2.0f * radius) + u * t + v * b, d, 0.0f, 4.0f * radius};
                        return true;
                    },
                    photons.cells, stats);
            continue;
        }
        if (maxComponent(light.intensity) <= 0.0f) continue;
        // Perspective views from the light: a face of a cube map (point) or the plane covering the
        // cone (spot), at an angular spacing that puts photons ≤ s apart at the farthest corner.
        float farthest = 0.0f;
        for (int k = 0; k < 8; ++k) {
            const vec3 corner = g.origin + g.size * vec3(float(k & 1), float((k >> 1) & 1), float(k >> 2));
            farthest = std::max(farthest, glm::length(corner - light.position));
        }
        const float angular = s / std::max(farthest, 1e-6f);
        struct Face {
            vec3 forward, right, up;
            float extent;  // half-size of the image plane at unit distance
        };
        std::vector<Face> faces;
        if (light.type == LightType::Spot) {
            vec3 r, u;
            makeBasis(light.direction, r, u);
            const float tanOuter = std::tan(std::acos(std::clamp(light.cosOuter, -1.0f, 1.0f)));
            faces.push_back({light.direction, r, u, std::min(tanOuter, 1e3f)});
        } else {
            const vec3 axes[3] = {vec3(1, 0, 0), vec3(0, 1, 0), vec3(0, 0, 1)};
            for (int a = 0; a < 3; ++a)
                for (float sign : {1.0f, -1.0f}) {
                    const vec3 f = sign * axes[a];
                    faces.push_back({f, axes[(a + 1) % 3], axes[(a + 2) % 3], 1.0f});
                }
        }
        for (size_t fi = 0; fi < faces.size(); ++fi) {
            const Face& face = faces[fi];
            const int n = std::clamp(int(std::ceil(2.0f * face.extent / angular)), 1, 4096);
            tracePerspective(rays, cells, g, light, face.forward, face.right, face.up, face.extent, n,
                             farthest, hashSeed(seed, fi), photons.splats, stats);
        }
    }

    // Reduce in a fixed order (the splat list is in light, row, column order), summing into the
    // output itself. Per-cell arrays of hundreds of MB at R = 512: the cache's spare buffer (the
    // last frame's light) is re-used, as fresh memory every frame costs its page faults.
    std::vector<CellLight> out;
    if (cache) out = std::move(cache->spare);
    if (out.capacity() < voxels.cells.size()) {
        out = {};
        out.reserve(voxels.cells.size());
        adviseHugePages(out.data(), out.capacity() * sizeof(CellLight));
    }
    if (out.size() == voxels.cells.size()) {
        // The last frame's buffer: cleared in parallel (51 MB at R = 512 on Crytek Sponza).
        tbb::parallel_for(tbb::blocked_range<size_t>(0, out.size(), 1 << 16),
                          [&](const tbb::blocked_range<size_t>& r) {
                              std::fill(out.begin() + ptrdiff_t(r.begin()), out.begin() + ptrdiff_t(r.end()),
                                        CellLight{});
                          });
    } else {
        out.assign(voxels.cells.size(), CellLight{});
    }
    // Per cell, whether a photon landed in it (then whether it holds light): the cells that the
    // normalisation below visits, found eight flags at a time instead of by a pass over every
    // cell's light (51 MB at R = 512 on Crytek Sponza).
    std::vector<uint8_t> ownFlags;
    std::vector<uint8_t>& flags = litCells ? *litCells : ownFlags;
    flags.assign(out.size(), 0);
    for (const LightPhotons& photons : perLight) {
        // The cells of the photons 64 ahead requested early: the serial sums would wait on their
        // cells' random lines. No prefetch of the cell search's first table entry before a
        // packet's photons land: its address costs the hit point's arithmetic twice (measured
        // slower).
        const std::vector<Splat>& splats = photons.splats;
        for (size_t i = 0, count = splats.size(); i < count; ++i) {
            if (i + 64 < count) __builtin_prefetch(&out[splats[i + 64].cell], 1);
            const Splat& sp = splats[i];
            out[sp.cell].radiance += sp.flux;
            out[sp.cell].lightDir += luminance(sp.flux) * sp.toLight;
            flags[sp.cell] = 1;
        }
        // The same sums for photons of one flux and direction (the same bits as their own splats).
        const std::vector<uint32_t>& lit = photons.cells;
        const vec3 flux = photons.flux, towards = luminance(flux) * photons.toLight;
        for (size_t i = 0, count = lit.size(); i < count; ++i) {
            if (i + 64 < count) __builtin_prefetch(&out[lit[i + 64]], 1);
            out[lit[i]].radiance += flux;
            out[lit[i]].lightDir += towards;
            flags[lit[i]] = 1;
        }
        stats.splatted += photons.size();
    }
    // Σ Φ · ρ/π over the cell's photons, ρ the cell's mean albedo (its colour / opacity), divided
    // by its area: the opacities cancel.
    const float h2 = h * h;
    const auto normalise = [&](size_t c) {
        CellLight& l = out[c];
        flags[c] = 0;
        // A cell whose photons brought nothing stays zero.
        if (l.radiance == vec3(0.0f) && l.lightDir == vec3(0.0f)) return;
        const VoxelCell& cell = voxels.cells[c];
        if (cell.area <= 0.0f) {
            l = CellLight{};
            return;
        }
        l.radiance = cell.color * l.radiance * (kInvPi / (cell.area * h2));
        const float len = glm::length(l.lightDir);
        l.lightDir = len > 0.0f ? cell.opacity * l.lightDir / len : vec3(0.0f);
        flags[c] = uint8_t(l.radiance != vec3(0.0f) || l.lightDir != vec3(0.0f));
    };
    tbb::parallel_for(tbb::blocked_range<size_t>(0, out.size(), 1 << 16),
                      [&](const tbb::blocked_range<size_t>& r) {
                          // The range's flagged cells listed first, then normalised with their
                          // cell and light requested 32 ahead: the lines are scattered, and the
                          // normalisation would wait on them.
                          std::vector<uint32_t> lit;
                          lit.reserve(r.size() / 4);
                          size_t c = r.begin();
                          for (; c < r.end() && r.end() - c >= 8; c += 8) {
                              uint64_t eight;
                              std::memcpy(&eight, &flags[c], sizeof(eight));
                              for (; eight != 0; eight &= eight - 1)
                                  lit.push_back(uint32_t(c + size_t(std::countr_zero(eight)) / 8));
                          }
                          for (; c < r.end(); ++c)
                              if (flags[c]) lit.push_back(uint32_t(c));
                          constexpr size_t kAhead = 32;
                          for (size_t k = 0; k < lit.size(); ++k) {
                              if (k + kAhead < lit.size()) {
                                  __builtin_prefetch(&voxels.cells[lit[k + kAhead]].area);
                                  __builtin_prefetch(&out[lit[k + kAhead]], 1);
                              }
                              normalise(lit[k]);
                          }
                      });
    if (cache) {
        cache->finder = cells.release();
        cache->lights = scene.lights;
        cache->photons.assign(scene.lights.size(), {});
        for (size_t li = 0; li < perLight.size(); ++li) {
            const uint64_t bytes = perLight[li].bytes();
            if (keptBytes + bytes > cache->maxBytes) continue;
            keptBytes += bytes;
            cache->photons[li] = std::move(perLight[li]);
        }
    }
    if (statsOut) *statsOut = stats;
    return out;
}

}  // namespace vct
