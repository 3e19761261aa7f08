// Light injection (inject/inject.h) against closed forms: a lit diffuse plane stores, averaged over
// its cells, the outgoing radiance E·ρ/π; what it reflects in all is ρ × the power that falls on it;
// a cell cut by a shadow edge through its centre stores half. None of it may depend on the voxel
// resolution or the light-view resolution.
//
// Sampling error. The light views are stratified (one jittered photon per texel), so a texel whose
// footprint lies inside the plane always lands on it: only the texels straddling the plane's
// outline (or a shadow edge, or a cell border) are random, each a Bernoulli trial of variance ≤ ¼.
// For N photons on a square-ish patch that is ≈ 4√N texels, so σ(N)/N ≤ √(4√N/4)/N = N^(−3/4);
// with photon weights that vary over the view (point, spot: dΩ ∝ cos³ of the texel) the bound is
// scaled by max/mean weight (≤ 5.2 for a cube face). The tests use 4σ.
#include <gtest/gtest.h>

#include <cmath>

#include "support/test_scenes.h"
#include "vct/inject/inject.h"
#include "vct/render/ray_scene.h"
#include "vct/voxelize/voxelize.h"

namespace vct {
namespace {

constexpr float kRho = 0.5f;
constexpr float kHalf = 0.7f;      // plane half-size (m); the voxel region is [−1, 1]³
constexpr float kPlaneY = 0.013f;  // inside a cell layer at every R (no cell-face ties)

// A horizontal square plane of albedo ρ in the fixed voxel region [−1, 1]³ (h = 2/R): its edges at
// voxel 0.15·R, so the border cells are partly covered and the area weighting matters.
Scene planeScene(const std::vector<Light>& lights) {
    Scene s;
    s.materials.push_back(Material{.name = "plane", .albedo = vec3(kRho)});
    test::addQuad(s, vec3(-kHalf, kPlaneY, -kHalf), vec3(-kHalf, kPlaneY, kHalf), vec3(kHalf, kPlaneY, kHalf),
                  vec3(kHalf, kPlaneY, -kHalf), 0);
    s.render.voxelRegion = Bounds{vec3(-1.0f), vec3(1.0f)};
    s.lights = lights;
    s.hasLights = true;
    return s;
}

struct Injected {
    Voxelization voxels;
    std::vector<CellLight> light;
    InjectionStats stats;
};

Injected inject(const Scene& scene, int resolution, float photonSpacing = 0.5f, uint64_t seed = 1) {
    Injected r;
    Result<VoxelGrid> grid = makeVoxelGrid(scene, resolution);
    EXPECT_TRUE(grid.ok());
    if (!grid.ok()) return r;
    r.voxels = voxelize(scene, *grid);
    const RayScene rays(scene);
    InjectionOptions io;
    io.photonSpacing = photonSpacing;
    io.seed = seed;
    r.light = injectDeltaLights(rays, r.voxels, io, &r.stats);
    return r;
}

// Area-weighted sums over the cells of one layer (or all cells with layer < 0): Σ area (cells of
// h²) and Σ (radiance/opacity)·area, whose ratio is the mean outgoing radiance over the surface.
struct LayerSums {
    double area = 0.0;
    double radianceArea = 0.0;
    size_t cells = 0;
    double mean() const { return radianceArea / area; }
};

LayerSums layerSums(const Injected& in, int layer = -1) {
    LayerSums s;
    for (size_t c = 0; c < in.voxels.cells.size(); ++c) {
        const VoxelCell& cell = in.voxels.cells[c];
        if (layer >= 0 && mortonDecode(cell.morton).y != layer) continue;
        s.area += cell.area;
        s.radianceArea += double(in.light[c].radiance.x / cell.opacity) * cell.area;
        ++s.cells;
    }
    return s;
}

// 4σ of the relative photon-count error of N stratified photons (top comment), × the spread of the
// photon weights, + 1e-4 for float sums.
double countTolerance(uint64_t photons, double weightSpread = 1.0) {
    return 4.0 * weightSpread * std::pow(double(std::max<uint64_t>(photons, 1)), -0.75) + 1e-4;
}

// Solid angle of the rectangle [0,a]×[0,b] seen from height h above its corner (0,0).
double cornerSolidAngle(double a, double b, double h) {
    return std::atan(a * b / (h * std::sqrt(h * h + a * a + b * b)));
}

// Solid angle of the plane seen from p (above it): four corner rectangles.
double planeSolidAngle(vec3 p) {
    const double h = double(p.y - kPlaneY);
    double omega = 0.0;
    for (double ax : {double(kHalf) - p.x, double(kHalf) + p.x})
        for (double az : {double(kHalf) - p.z, double(kHalf) + p.z}) omega += cornerSolidAngle(ax, az, h);
    return omega;
}

const vec3 kSunDir = glm::normalize(vec3(0.5f, -1.0f, 0.3f));  // 40° from the zenith
constexpr float kSunE = 4.0f;                                  // W/m² facing the light
const Light kSun{.type = LightType::Directional, .direction = kSunDir, .irradiance = vec3(kSunE)};
// Above the plane off its centre, low enough (0.587 m) that the plane reaches past 45° from the
// downward axis: the point light's side cube faces take part (their seams with the bottom one).
const vec3 kLampPos(0.1f, kPlaneY + 0.6f, -0.05f);
const Light kPoint{.type = LightType::Point, .position = kLampPos, .intensity = vec3(2.0f)};
// A spot whose inner cone (60°) covers the whole plane (the far corner is at 58.8°): falloff 1 on
// it, so E is the point light's; its view is one wide plane (tan 70° = 2.7).
const Light kSpot{.type = LightType::Spot,
                  .position = kLampPos,
                  .direction = vec3(0, -1, 0),
                  .intensity = vec3(2.0f),
                  .cosInner = std::cos(glm::radians(60.0f)),
                  .cosOuter = std::cos(glm::radians(70.0f))};

// Incident power on the plane (W) and the max/mean photon weight of the light's views.
struct Expected {
    double power;
    double weightSpread;
};

Expected expectedFor(const Light& l) {
    const double area = 4.0 * double(kHalf) * double(kHalf);
    if (l.type == LightType::Directional) return {double(kSunE) * double(-kSunDir.y) * area, 1.0};
    // Point and spot (falloff 1 over the plane): Φ = I·Ω exactly. Their texels' solid angles vary
    // as cos³ over the view: up to 5.2× on a cube face, tan70 makes the spot's ×(1+2.7²)^1.5 ≈ 24
    // at the view's corner, but the plane only reaches 58.8° where cos³ is ×7.
    return {double(l.intensity.x) * planeSolidAngle(l.position), l.type == LightType::Point ? 5.2 : 7.0};
}

const char* lightName(const Light& l) {
    return l.type == LightType::Directional ? "directional" : l.type == LightType::Point ? "point" : "spot";
}

TEST(Injection, LitPlaneMeanIsEtimesRhoOverPiAtEveryResolution) {
    for (const Light& light : {kSun, kPoint, kSpot}) {
        const Scene s = planeScene({light});
        const Expected e = expectedFor(light);
        const double planeArea = 4.0 * double(kHalf) * double(kHalf);
        // Mean E over the plane = Φ/A; the mean outgoing radiance ρ·E/π.
        const double expected = double(kRho) * e.power / planeArea / double(kPi);
        for (int r : {32, 64, 128}) {
            const Injected in = inject(s, r);
            const LayerSums sums = layerSums(in);
            const double h = 2.0 / r;
            // The voxelization's clipped areas add up to the plane (float sums of ~R² cells).
            EXPECT_NEAR(sums.area * h * h, planeArea, planeArea * 1e-4) << lightName(light) << " R " << r;
            const double tol = countTolerance(in.stats.splatted, e.weightSpread);
            const double err = sums.mean() / expected - 1.0;
            EXPECT_NEAR(err, 0.0, tol)
                    << lightName(light) << " R " << r << ", " << in.stats.splatted << " photons";
        }
    }
}

// A photon reflects its cell's mean albedo (the voxelization's colour / opacity), not the texel it
// hits (inject.h). The plane gets a checker texture whose squares (1.4 cells) do not line up with
// the cells, so most cells hold two albedos and their photons hit both in proportions that vary
// with the jitter: with the texel's albedo per photon, a cell's radiance / its albedo would differ
// from the untextured plane's by far. Against the same plane untextured (the same cells, photons
// and seeds, so the same flux per cell), each cell's radiance / its albedo must agree to float
// rounding (1e-5: a few roundings of sums of ≤ 16 photons).
TEST(Injection, PhotonsReflectTheirCellsMeanAlbedo) {
    constexpr int kSquares = 16, kR = 32;
    std::vector<uint8_t> checker(kSquares * kSquares * 4);
    for (int y = 0; y < kSquares; ++y)
        for (int x = 0; x < kSquares; ++x) {
            uint8_t* t = &checker[size_t(y * kSquares + x) * 4];
            t[0] = t[1] = t[2] = (x + y) % 2 ? 230 : 40;
            t[3] = 255;
        }
    const Scene plain = planeScene({kSun});
    Scene textured = planeScene({kSun});
    textured.textures.push_back(makeTexture("checker", kSquares, kSquares, 4, checker.data(), false));
    textured.materials[0].albedoTexture = 0;
    const Injected a = inject(plain, kR), b = inject(textured, kR);
    ASSERT_EQ(a.voxels.cells.size(), b.voxels.cells.size());
    int mixed = 0, lit = 0;
    double worst = 0.0;
    for (size_t c = 0; c < a.voxels.cells.size(); ++c) {
        const VoxelCell &ca = a.voxels.cells[c], &cb = b.voxels.cells[c];
        ASSERT_EQ(ca.morton, cb.morton);
        if (a.light[c].radiance.x <= 0.0f) continue;
        ++lit;
        const float rhoA = ca.color.x / ca.opacity, rhoB = cb.color.x / cb.opacity;
        worst = std::max(
                worst,
                std::abs(double(b.light[c].radiance.x / rhoB) / double(a.light[c].radiance.x / rhoA) - 1.0));
        // Neither square's albedo (40/255 and 230/255) alone.
        mixed += std::abs(rhoB - 40.0f / 255.0f) > 0.02f && std::abs(rhoB - 230.0f / 255.0f) > 0.02f;
    }
    EXPECT_GT(lit, 400);
    EXPECT_GT(mixed, lit / 3) << "the texture should give most cells two albedos";
    EXPECT_LT(worst, 1e-5);
}

TEST(Injection, LitPlaneMeanDoesNotDependOnTheLightViewResolution) {
    for (const Light& light : {kSun, kPoint}) {
        const Scene s = planeScene({light});
        const Expected e = expectedFor(light);
        const double expected = double(kRho) * e.power / (4.0 * double(kHalf) * double(kHalf)) / double(kPi);
        const int r = light.type == LightType::Directional ? 64 : 32;  // point at 0.25: 4× the rays
        std::vector<double> means;
        std::vector<double> tols;
        for (float spacing : {0.25f, 0.5f, 1.0f}) {
            const Injected in = inject(s, r, spacing);
            means.push_back(layerSums(in).mean());
            tols.push_back(countTolerance(in.stats.splatted, e.weightSpread));
            EXPECT_NEAR(means.back() / expected, 1.0, tols.back())
                    << lightName(light) << " spacing " << spacing;
        }
        // Pairwise: the two estimates' errors are independent, so their tolerances add.
        for (size_t i = 1; i < means.size(); ++i)
            EXPECT_NEAR(means[i] / means[0], 1.0, tols[i] + tols[0]) << lightName(light) << " spacing #" << i;
    }
}

TEST(Injection, CellsCutByAShadowEdgeStoreHalf) {
    // Sun straight down; an occluder 0.3 m above the plane covers x < xe, xe the centre of the cell
    // column i = R/2: column i is half lit, i−1 and below fully shadowed, i+1 and above fully lit.
    constexpr int kR = 64;
    constexpr float kSpacing = 0.125f;  // 64 photons per cell: the cut column's count is precise
    const double h = 2.0 / kR;
    const int column = kR / 2;
    const float xe = float(-1.0 + (column + 0.5) * h);
    Scene s = planeScene(
            {Light{.type = LightType::Directional, .direction = vec3(0, -1, 0), .irradiance = vec3(kSunE)}});
    test::addQuad(s, vec3(-0.9f, 0.3f, -0.9f), vec3(-0.9f, 0.3f, 0.9f), vec3(xe, 0.3f, 0.9f),
                  vec3(xe, 0.3f, -0.9f), 0);
    const Injected in = inject(s, kR, kSpacing);
    const int layer = int(std::floor((kPlaneY + 1.0) / h));
    const double lit = double(kRho) * kSunE / double(kPi);

    // Column totals over the fully covered cells (area 1) only: the plane's border cells are cut by
    // its outline, whose photons would add their own noise.
    double cutSum = 0.0, litSum = 0.0, darkMax = 0.0;
    int cutCells = 0, litCells = 0;
    for (size_t c = 0; c < in.voxels.cells.size(); ++c) {
        const VoxelCell& cell = in.voxels.cells[c];
        const ivec3 p = mortonDecode(cell.morton);
        if (p.y != layer || cell.area < 0.9999f) continue;
        const double l = double(in.light[c].radiance.x / cell.opacity);
        if (p.x == column) {
            cutSum += l;
            ++cutCells;
        } else if (p.x > column) {
            litSum += l;
            ++litCells;
        } else {
            darkMax = std::max(darkMax, l);
        }
    }
    ASSERT_GT(cutCells, 20);
    // Photons per lit cell: (1/spacing)² = 64, half of them in a cut cell: nLit over the column.
    // Random ones (top comment): the strata straddling the shadow edge and the column's lit border
    // x = i + 1, 1/spacing per cell each (the shadowed border x = i gets no photons; borders
    // between cells of the column do not change the column's total). The cut cells' mean is
    // 0.5 × count/nLit, so its σ is 0.5·√(nRandom/4)/nLit; 4σ.
    const double nLit = 0.5 / (kSpacing * kSpacing) * cutCells;
    const double nRandom = 2.0 / kSpacing * cutCells;
    const double tol = 4.0 * 0.5 * std::sqrt(nRandom / 4.0) / nLit;
    const double cutRatio = cutSum / cutCells / lit;
    const double litRatio = litSum / litCells / lit;
    EXPECT_NEAR(cutRatio, 0.5, tol);
    // The fully lit cells: the same statistics, bounded by counting two random borders per cell
    // (more than there are: only the lit block's outline is random for the block's total).
    EXPECT_NEAR(litRatio, 1.0,
                4.0 * std::sqrt(2.0 / kSpacing * litCells / 4.0) / (litCells / (kSpacing * kSpacing)));
    // The occluder's shadow is exact (rays straight down): no photon reaches the shadowed cells.
    EXPECT_EQ(darkMax, 0.0);
}

TEST(Injection, ReflectedPowerIsRhoTimesIncidentPower) {
    // Σ (radiance/opacity)·area·h² is the outgoing radiance integrated over the surface; ×π (a
    // Lambertian emitter) the reflected power, which must be ρ × the power falling on the plane.
    // The sun and the lamp as above, and a spot whose whole cone (inner 30°, outer 50°) falls
    // inside the plane: Φ = 2πI(1 − cos inner) + 2πI∫smoothstep dcos = 2πI(1 − (cos in + cos out)/2).
    const Light narrowSpot{.type = LightType::Spot,
                           .position = vec3(0.0f, kPlaneY + 0.3f, 0.0f),
                           .direction = vec3(0, -1, 0),
                           .intensity = vec3(2.0f),
                           .cosInner = std::cos(glm::radians(30.0f)),
                           .cosOuter = std::cos(glm::radians(50.0f))};
    const double spotPower = 2.0 * double(kPi) * narrowSpot.intensity.x *
                             (1.0 - 0.5 * double(narrowSpot.cosInner + narrowSpot.cosOuter));
    const std::pair<Light, double> cases[] = {
            {kSun, expectedFor(kSun).power}, {kPoint, expectedFor(kPoint).power}, {narrowSpot, spotPower}};
    for (const auto& [light, incident] : cases) {
        const Scene s = planeScene({light});
        constexpr int kR = 64;
        const Injected in = inject(s, kR);
        const double h = 2.0 / kR;
        const double reflected = layerSums(in).radianceArea * h * h * double(kPi);
        const double ratio = reflected / (double(kRho) * incident);
        // "A few %": 2% (the count statistics above give < 0.5% at R = 64).
        EXPECT_NEAR(ratio, 1.0, 0.02) << lightName(light);
    }
}

// A directional light's photon grid covers the region's bounding sphere, but only its photons
// over the geometry's shadow are traced (inject.cpp): at least every photon of a texel over the
// plane's shadow (its area is the plane's 1.96 m² × |d.y|), and not many more: the margins of a
// photon or two around the shadow's outline that the bounds' rounding needs are a fifth of it at
// this size (2,062 photons today for 1,738 over the plane; the shadow's bounding rectangle in the
// light's basis holds 3,355, and the whole grid is 12,321). What these photons deposit is
// checked against the closed forms above (a cut-off part of the plane would fail them).
TEST(Injection, TheSunTracesOnlyThePhotonsOverTheGeometry) {
    constexpr int kR = 32;
    const Injected in = inject(planeScene({kSun}), kR);
    const double h = 2.0 / kR, spacing = 0.5 * h;  // the default photon spacing, ½ cell
    const double radius = std::sqrt(3.0);          // of the region [−1, 1]³
    const double n = std::ceil(2.0 * radius / spacing), step = 2.0 * radius / n;
    const double grid = n * n;
    const double overPlane = 4.0 * double(kHalf) * double(kHalf) * double(-kSunDir.y) / (step * step);
    EXPECT_GE(double(in.stats.photons), overPlane);
    EXPECT_LT(double(in.stats.photons), 1.35 * overPlane);
    EXPECT_LT(double(in.stats.photons), 0.5 * grid);
}

}  // namespace
}  // namespace vct
