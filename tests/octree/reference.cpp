#include "octree/reference.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "vct/core/check.h"
#include "vct/core/rng.h"
#include "vct/filter/mipmap.h"

namespace vct::test {
namespace {

using glm::dvec3;

// Accumulators in double, so that the reference is independent of the float summation order
// of the code under test (the tests compare with a tolerance).
struct AttributesD {
    double opacity = 0.0;
    dvec3 color{0.0}, normal{0.0}, emission{0.0}, radiance{0.0}, lightDir{0.0};
    void add(double w, const Attributes& a) {
        opacity += w * double(a.opacity);
        color += w * dvec3(a.color);
        normal += w * dvec3(a.normal);
        emission += w * dvec3(a.emission);
        radiance += w * dvec3(a.radiance);
        lightDir += w * dvec3(a.lightDir);
    }
    Attributes get() const {
        return Attributes{float(opacity), vec3(color),    vec3(normal),
                          vec3(emission), vec3(radiance), vec3(lightDir)};
    }
};

struct DirectionalD {
    double opacity = 0.0;
    dvec3 color{0.0}, emission{0.0}, radiance{0.0};
    void add(double w, const Directional& d) {
        opacity += w * double(d.opacity);
        color += w * dvec3(d.color);
        emission += w * dvec3(d.emission);
        radiance += w * dvec3(d.radiance);
    }
};

constexpr double kTent1D[3] = {0.25, 0.5, 0.25};

Directional directionalFromIso(const Attributes& a) {
    return Directional{a.opacity, a.color, a.emission, a.radiance};
}

float relDiff(float v, float r) {
    return std::abs(v - r) / std::max(1.0f, std::abs(r));
}
float relDiff(vec3 v, vec3 r) {
    return std::max({relDiff(v.x, r.x), relDiff(v.y, r.y), relDiff(v.z, r.z)});
}

}  // namespace

VoxelCell makeCell(ivec3 c, float opacity, vec3 albedo, vec3 normal, vec3 emission) {
    VoxelCell cell;
    cell.morton = mortonEncode(uint32_t(c.x), uint32_t(c.y), uint32_t(c.z));
    cell.opacity = opacity;
    cell.color = opacity * albedo;
    cell.normal = opacity * normal;
    cell.emission = opacity * emission;
    return cell;
}

Voxelization makeVoxelization(int resolution, std::vector<VoxelCell> cells) {
    std::sort(cells.begin(), cells.end(),
              [](const VoxelCell& a, const VoxelCell& b) { return a.morton < b.morton; });
    for (size_t i = 1; i < cells.size(); ++i) VCT_CHECK(cells[i - 1].morton != cells[i].morton);
    Voxelization v;
    v.grid.origin = vec3(0.0f);
    v.grid.size = 1.0f;
    v.grid.resolution = resolution;
    v.cells = std::move(cells);
    v.fragments = v.cells.size();
    return v;
}

std::vector<VoxelCell> randomCells(int resolution, uint64_t seed, float density) {
    Rng rng(seed, 7);
    std::vector<VoxelCell> cells;
    const int r = resolution;
    for (int z = 0; z < r; ++z)
        for (int y = 0; y < r; ++y)
            for (int x = 0; x < r; ++x) {
                const bool corner =
                        (x == 0 || x == r - 1) && (y == 0 || y == r - 1) && (z == 0 || z == r - 1);
                if (!corner && rng.next() >= density) continue;
                const float opacity = 0.05f + 0.95f * rng.next();
                const vec3 albedo(rng.next(), rng.next(), rng.next());
                const float cosTheta = 2.0f * rng.next() - 1.0f, phi = kTwoPi * rng.next();
                const float sinTheta = std::sqrt(std::max(0.0f, 1.0f - cosTheta * cosTheta));
                const vec3 normal(sinTheta * std::cos(phi), sinTheta * std::sin(phi), cosTheta);
                const vec3 emission =
                        rng.next() < 0.2f ? 4.0f * vec3(rng.next(), rng.next(), rng.next()) : vec3(0.0f);
                cells.push_back(makeCell(ivec3(x, y, z), opacity, albedo, normal, emission));
                // Half the cells off centre, some on a face (a surface lying in a cell face).
                if (rng.next() < 0.5f) {
                    cells.back().centroid = vec3(rng.next(), rng.next(), rng.next());
                    if (rng.next() < 0.3f) cells.back().centroid[int(rng.next() * 2.99f)] = 0.0f;
                }
            }
    return cells;
}

std::vector<VoxelCell> slabCells(int resolution, int x0, int x1, float opacity, vec3 albedo, vec3 normal,
                                 vec3 emission) {
    std::vector<VoxelCell> cells;
    for (int z = 0; z < resolution; ++z)
        for (int y = 0; y < resolution; ++y)
            for (int x = x0; x < x1; ++x)
                cells.push_back(makeCell(ivec3(x, y, z), opacity, albedo, normal, emission));
    return cells;
}

ivec3 nodeCoords(const Octree& octree, uint32_t node) {
    return mortonDecode(octree.nodeKey[node]);
}

int nodeLevel(const Octree& octree, uint32_t node) {
    for (int l = 0; l < octree.levels(); ++l)
        if (node < octree.levelStart[size_t(l) + 1]) return l;
    return -1;
}

float spacing(int resolution, int level) {
    return float(resolution >> (level + 1));
}

DensePyramid buildDensePyramid(const Voxelization& voxels, const std::vector<CellLight>* light) {
    const int r = voxels.grid.resolution;
    DensePyramid p;
    p.leafLevel = std::countr_zero(unsigned(r)) - 1;
    p.iso.resize(size_t(p.leafLevel) + 1);
    p.dir.resize(size_t(p.leafLevel));

    // Leaf level: corner g is the sum over the cells g − 1 + {0,1}³ of each cell's value times
    // the trilinear weight of its centroid at g (1/8 each for centred centroids: their mean),
    // empty (or outside) = 0.
    std::vector<Attributes> cells(size_t(r) * size_t(r) * size_t(r));
    std::vector<uint8_t> present(cells.size(), 0);
    std::vector<dvec3> centroids(cells.size());
    const auto cellIndex = [r](ivec3 c) {
        return size_t(c.x) + size_t(r) * (size_t(c.y) + size_t(r) * size_t(c.z));
    };
    for (size_t k = 0; k < voxels.cells.size(); ++k) {
        const VoxelCell& c = voxels.cells[k];
        const size_t i = cellIndex(mortonDecode(c.morton));
        const CellLight l = light ? (*light)[k] : CellLight{};
        cells[i] = Attributes{c.opacity, c.color, c.normal, c.emission, l.radiance, l.lightDir};
        present[i] = 1;
        centroids[i] = dvec3(c.centroid);
    }
    Lattice<Attributes>& leaf = p.iso[size_t(p.leafLevel)];
    leaf = Lattice<Attributes>(r);
    for (int z = 0; z <= r; ++z)
        for (int y = 0; y <= r; ++y)
            for (int x = 0; x <= r; ++x) {
                AttributesD acc;
                for (int dz = -1; dz <= 0; ++dz)
                    for (int dy = -1; dy <= 0; ++dy)
                        for (int dx = -1; dx <= 0; ++dx) {
                            const ivec3 c(x + dx, y + dy, z + dz);
                            if (glm::any(glm::lessThan(c, ivec3(0))) ||
                                glm::any(glm::greaterThanEqual(c, ivec3(r))))
                                continue;
                            if (!present[cellIndex(c)]) continue;
                            // g is at cell-local −d: 1 where the cell is below g on an axis.
                            const dvec3 f = centroids[cellIndex(c)];
                            const double w =
                                    (dx ? f.x : 1.0 - f.x) * (dy ? f.y : 1.0 - f.y) * (dz ? f.z : 1.0 - f.z);
                            acc.add(w, cells[cellIndex(c)]);
                        }
                leaf.at(ivec3(x, y, z)) = acc.get();
            }

    for (int level = p.leafLevel - 1; level >= 0; --level) {
        const Lattice<Attributes>& child = p.iso[size_t(level) + 1];
        const int n = 2 << level;
        Lattice<Attributes>& out = p.iso[size_t(level)];
        out = Lattice<Attributes>(n);
        auto& dirOut = p.dir[size_t(level)];
        for (auto& d : dirOut) d = Lattice<Directional>(n);
        // The child level's directional values (its isotropic ones on the leaf level).
        const auto childDir = [&](uint32_t face, ivec3 g) {
            if (level + 1 == p.leafLevel) return directionalFromIso(child.get(g));
            return p.dir[size_t(level) + 1][face].get(g);
        };
        for (int z = 0; z <= n; ++z)
            for (int y = 0; y <= n; ++y)
                for (int x = 0; x <= n; ++x) {
                    const ivec3 k(x, y, z);
                    AttributesD acc;
                    for (int dz = -1; dz <= 1; ++dz)
                        for (int dy = -1; dy <= 1; ++dy)
                            for (int dx = -1; dx <= 1; ++dx)
                                acc.add(kTent1D[dx + 1] * kTent1D[dy + 1] * kTent1D[dz + 1],
                                        child.get(2 * k + ivec3(dx, dy, dz)));
                    out.at(k) = acc.get();
                    for (uint32_t face = 0; face < svo::kFaces; ++face) {
                        const int axis = int(face / 2), u = (axis + 1) % 3, v = (axis + 2) % 3;
                        const bool positive = face & 1;
                        DirectionalD result;
                        double transmittance = 1.0;
                        for (int step = 0; step < 3; ++step) {
                            const int along = positive ? step - 1 : 1 - step;  // front to back
                            DirectionalD layer;
                            for (int dv = -1; dv <= 1; ++dv)
                                for (int du = -1; du <= 1; ++du) {
                                    ivec3 g = 2 * k;
                                    g[axis] += along;
                                    g[u] += du;
                                    g[v] += dv;
                                    layer.add(kTent1D[du + 1] * kTent1D[dv + 1], childDir(face, g));
                                }
                            const double thickness = along == 0 ? 1.0 : 0.5;
                            const double alpha = std::min(layer.opacity, 1.0);
                            const double corrected = 1.0 - std::pow(1.0 - alpha, thickness);
                            const double scale = alpha > 0.0 ? corrected / alpha : thickness;
                            result.opacity += transmittance * corrected;
                            result.color += transmittance * scale * layer.color;
                            result.emission += transmittance * scale * layer.emission;
                            result.radiance += transmittance * scale * layer.radiance;
                            transmittance *= 1.0 - corrected;
                        }
                        dirOut[face].at(k) = Directional{float(result.opacity), vec3(result.color),
                                                         vec3(result.emission), vec3(result.radiance)};
                    }
                }
    }
    return p;
}

Attributes brickSample(const Octree& octree, uint32_t brick, uint32_t offset) {
    const size_t s = svo::brickSampleIndex(brick, offset);
    const BrickPool& b = octree.bricks;
    return Attributes{b.surface[s].opacity, b.color[s],          b.surface[s].normal,
                      b.light[s].emission,  b.light[s].radiance, b.surface[s].lightDir};
}

Directional directionalSample(const Octree& octree, uint32_t brick, uint32_t face, uint32_t offset) {
    const size_t s = svo::directionalIndex(brick, face, offset);
    const DirectionalPool& d = octree.directional;
    return Directional{d.opacityRadiance[s].opacity, d.color[s], d.emission[s],
                       d.opacityRadiance[s].radiance};
}

bool findBrickSample(const Octree& octree, int level, ivec3 g, uint32_t& brick, uint32_t& offset) {
    for (int alt = 0; alt < 8; ++alt) {
        ivec3 node, local;
        bool valid = true;
        for (int a = 0; a < 3; ++a) {
            // Node g/2 at local g%2, or, for even g, node g/2 − 1 at local 2.
            const bool lower = (alt >> a) & 1;
            if (lower && (g[a] & 1)) valid = false;
            node[a] = lower ? g[a] / 2 - 1 : g[a] / 2;
            local[a] = lower ? 2 : g[a] & 1;
        }
        if (!valid) continue;
        const uint32_t n = octree.findNode(level, node);
        if (n == svo::kNull || octree.nodes[n].brick == svo::kNull) continue;
        brick = octree.nodes[n].brick;
        offset = svo::brickSampleOffset(uint32_t(local.x), uint32_t(local.y), uint32_t(local.z));
        return true;
    }
    return false;
}

Attributes trilinear(const Lattice<Attributes>& lattice, float h, vec3 p) {
    const vec3 u = glm::clamp(p / h, vec3(0.0f), vec3(float(lattice.n)));
    const ivec3 i0 = glm::min(ivec3(glm::floor(u)), ivec3(lattice.n - 1));
    const dvec3 f = dvec3(u) - dvec3(i0);
    AttributesD acc;
    for (int k = 0; k < 8; ++k) {
        const ivec3 d(k & 1, (k >> 1) & 1, k >> 2);
        const double w = (d.x ? f.x : 1.0 - f.x) * (d.y ? f.y : 1.0 - f.y) * (d.z ? f.z : 1.0 - f.z);
        acc.add(w, lattice.get(i0 + d));
    }
    return acc.get();
}

Attributes mix(const Attributes& a, const Attributes& b, float t) {
    AttributesD acc;
    acc.add(1.0 - double(t), a);
    acc.add(double(t), b);
    return acc.get();
}

float maxRelativeDifference(const Attributes& value, const Attributes& reference) {
    return std::max({relDiff(value.opacity, reference.opacity), relDiff(value.color, reference.color),
                     relDiff(value.normal, reference.normal), relDiff(value.emission, reference.emission),
                     relDiff(value.radiance, reference.radiance),
                     relDiff(value.lightDir, reference.lightDir)});
}

float maxRelativeDifference(const Directional& value, const Directional& reference) {
    return std::max({relDiff(value.opacity, reference.opacity), relDiff(value.color, reference.color),
                     relDiff(value.emission, reference.emission),
                     relDiff(value.radiance, reference.radiance)});
}

float storedTolerance(int leafLevel, int level) {
    return float(leafLevel - level + 1) * (1.0f / 2048.0f) + 1e-5f;
}

bool isZero(const Attributes& a) {
    const vec3 z(0.0f);
    return a.opacity == 0.0f && a.color == z && a.normal == z && a.emission == z && a.radiance == z &&
           a.lightDir == z;
}

void expectSamePools(const Octree& a, const Octree& b) {
    EXPECT_EQ(a.bricks.surface, b.bricks.surface);
    EXPECT_EQ(a.bricks.light, b.bricks.light);
    EXPECT_EQ(a.bricks.color, b.bricks.color);
    EXPECT_EQ(a.directional.opacityRadiance, b.directional.opacityRadiance);
    EXPECT_EQ(a.directional.color, b.directional.color);
    EXPECT_EQ(a.directional.emission, b.directional.emission);
    EXPECT_EQ(a.bricks.lit, b.bricks.lit);
}

Octree buildTestOctree(const Voxelization& v, bool anisotropic) {
    OctreeOptions options;
    options.anisotropic = anisotropic;
    options.color = true;  // every attribute is checked
    Result<Octree> o = buildOctree(v, options);
    EXPECT_TRUE(o.ok()) << (o.ok() ? "" : o.error().message);
    return std::move(o).value();
}

Voxelization shellScene(int resolution, uint64_t seed) {
    std::vector<VoxelCell> cells = randomCells(resolution, seed, 0.004f);
    std::vector<uint8_t> taken(size_t(resolution) * resolution * resolution, 0);
    for (const VoxelCell& c : cells) {
        const ivec3 p = mortonDecode(c.morton);
        taken[size_t(p.x) + size_t(resolution) * (size_t(p.y) + size_t(resolution) * size_t(p.z))] = 1;
    }
    const vec3 centre(0.45f * float(resolution), 0.5f * float(resolution), 0.55f * float(resolution));
    const float radius = 0.3f * float(resolution);
    for (int z = 0; z < resolution; ++z)
        for (int y = 0; y < resolution; ++y)
            for (int x = 0; x < resolution; ++x) {
                const vec3 p = vec3(x, y, z) + 0.5f;
                if (std::abs(glm::length(p - centre) - radius) > 0.75f) continue;
                if (taken[size_t(x) + size_t(resolution) * (size_t(y) + size_t(resolution) * size_t(z))])
                    continue;
                const vec3 n = glm::normalize(p - centre);
                cells.push_back(makeCell(ivec3(x, y, z), 0.9f, 0.5f + 0.5f * n, n, vec3(0.0f)));
            }
    return makeVoxelization(resolution, std::move(cells));
}

Octree litShellOctree(int resolution, bool anisotropic) {
    Voxelization v = shellScene(resolution, 77);
    Rng rng(uint64_t(resolution), 4);
    std::vector<CellLight> light(v.cells.size());
    for (size_t i = 0; i < v.cells.size(); ++i) {
        const float a = v.cells[i].opacity;
        light[i].radiance = a * vec3(rng.next(), rng.next(), rng.next());
        light[i].lightDir = a * glm::normalize(vec3(rng.next(), rng.next(), rng.next()) - 0.45f);
        if (i % 7 == 0) v.cells[i].emission = a * vec3(rng.next(), 0.5f, rng.next());
    }
    Octree o = buildTestOctree(v, anisotropic);
    writeLeafRadiance(o, v, light);
    filterOctree(o);
    return o;
}

}  // namespace vct::test
