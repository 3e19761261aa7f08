// Small quality scenes built in code, so that they run everywhere (no ../shared/scenes): a room in a
// sunlit exterior (ground plane, sun, uniform sky, the voxel region fitted to all of it), closed
// and with a window, and the Cornell box lit by a lamp (an emissive quad) instead of its point
// light. Each compares --mode vct with the path tracer (or with the closed form of a sealed room:
// no light inside) through one-sided bounds: an improvement never fails them, a regression does.
//
// "Indirect" is the render at B = 1 less the render at B = 0 on each side (vct: --mode direct, the
// exact direct part of vct for the same seed; the path tracer: B = 0 with another seed), so that
// the direct light and the pixel sampling cancel.
#include <gtest/gtest.h>

#include <string>

#include "support/test_scenes.h"
#include "vct/image/image.h"
#include "vct/image/metrics.h"
#include "vct/render/renderer.h"
#include "vct/scene/load.h"
#include "vct/voxelize/voxelize.h"

namespace vct {
namespace {

using test::addQuad;
using test::meanPixel;

struct Render {
    RenderMode mode = RenderMode::Vct;
    int size = 32;
    int spp = 0;
    int bounces = 1;
    int resolution = 128;
    uint64_t seed = 1;
};

Image render(const Scene& scene, const Render& r) {
    RenderOptions o;
    o.mode = r.mode;
    o.width = o.height = r.size;
    o.spp = r.spp;
    o.bounces = r.bounces;
    o.voxelResolution = r.resolution;
    o.seed = r.seed;
    Result<Image> img = renderImage(scene, o);
    EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().message);
    return img.ok() ? std::move(img).value() : Image(r.size, r.size);
}

// vct's indirect light against the path tracer's: the energy ratio (means of luminance) and the
// relative mean absolute error per pixel and on 4×4 blocks (where the reference's per-pixel noise
// averages out); and the two B = 1 renders, for a failure's images.
struct Indirect {
    double energy = 0.0, maePixel = 0.0, maeBlock = 0.0;
    Image vct, reference;
    void writeImages(const std::string& name) const {
        test::writeFailureImage(name + "_vct.exr", vct);
        test::writeFailureImage(name + "_reference.exr", reference);
    }
};

Indirect compareIndirect(const Scene& s, int size, int spp, int resolution) {
    Indirect r;
    r.reference =
            render(s, {.mode = RenderMode::Reference, .size = size, .spp = spp, .bounces = 1, .seed = 1});
    const Image ref0 =
            render(s, {.mode = RenderMode::Reference, .size = size, .spp = spp, .bounces = 0, .seed = 3});
    r.vct = render(s, {.size = size, .resolution = resolution});
    const Image direct = render(s, {.mode = RenderMode::Direct, .size = size, .resolution = resolution});
    const Image refIndirect = subtract(r.reference, ref0), vctIndirect = subtract(r.vct, direct);
    const Result<ImageMetrics> pixel = compareImages(vctIndirect, refIndirect);
    const Result<ImageMetrics> block =
            compareImages(boxDownsample(vctIndirect, 4), boxDownsample(refIndirect, 4));
    EXPECT_TRUE(pixel.ok() && block.ok());
    if (!pixel.ok() || !block.ok()) return r;
    r.energy = pixel->energyRatio;
    r.maePixel = pixel->maeRel;
    r.maeBlock = block->maeRel;
    return r;
}

// ---------------------------------------------------------------------------------------------
// A room in a sunlit exterior.

// The axis-aligned rectangle {p[axis] = c, [lo, hi] on the axes axis + 1 and axis + 2 (mod 3)}.
void addRect(Scene& s, int axis, float c, vec2 lo, vec2 hi, uint32_t material) {
    const auto p = [&](float u, float v) {
        vec3 q;
        q[axis] = c;
        q[(axis + 1) % 3] = u;
        q[(axis + 2) % 3] = v;
        return q;
    };
    addQuad(s, p(lo.x, lo.y), p(hi.x, lo.y), p(hi.x, hi.y), p(lo.x, hi.y), material);
}

// The same rectangle less the hole [holeLo, holeHi] (inside it): four rectangles around the hole.
void addRectWithHole(Scene& s, int axis, float c, vec2 lo, vec2 hi, vec2 holeLo, vec2 holeHi,
                     uint32_t material) {
    addRect(s, axis, c, lo, vec2(hi.x, holeLo.y), material);
    addRect(s, axis, c, vec2(lo.x, holeHi.y), hi, material);
    addRect(s, axis, c, vec2(lo.x, holeLo.y), vec2(holeLo.x, holeHi.y), material);
    addRect(s, axis, c, vec2(holeHi.x, holeLo.y), vec2(hi.x, holeHi.y), material);
}

constexpr float kGroundHalf = 5.0f;  // the ground plane: ±5 m, the scene's largest extent
constexpr float kRhoOut = 0.6f;      // every surface's albedo
constexpr float kSunE = 8.0f;        // W/m² facing the sun
constexpr float kSky = 0.4f;         // W/(m²·sr), uniform
const vec3 kSun = glm::normalize(vec3(-1.0f, -1.0f, 0.25f));  // from +x, 44° above the horizon
constexpr float kInHalf = 1.5f;                               // the interior: 3 m × 3 m, 2.4 m high
constexpr float kInHeight = 2.4f;
// The window, in the wall facing the sun (x = +): 2 m wide, 1.4 m high, 0.5 m above the floor.
constexpr float kWindowHalf = 1.0f, kWindowSill = 0.5f, kWindowTop = 1.9f;

// The leaf cell of the region fitted to the scene (voxelize.h): the ground's extent × (1 + 2
// margins) / R.
float cellSize(int resolution) {
    return 2.0f * kGroundHalf * (1.0f + 2.0f * kVoxelRegionMargin) / float(resolution);
}

// The ground plane y = 0 and on it a room of walls, floor and roof `thick` m thick (an outer box and
// an inner one, the floor's underside is the ground); with a window through the wall x = +, whose
// sun patch falls on the floor in view. The camera stands inside near the window's wall and looks
// at the far walls and the floor. The exterior (the ground and the room's outer faces) has its own
// albedo.
Scene sunlitRoom(float thick, bool window, float exteriorRho = kRhoOut) {
    Scene s;
    s.materials.push_back(Material{.name = "white", .albedo = vec3(kRhoOut)});
    s.materials.push_back(Material{.name = "exterior", .albedo = vec3(exteriorRho)});
    addRect(s, 1, 0.0f, vec2(-kGroundHalf), vec2(kGroundHalf), 1);  // axis y: (z, x)
    const float t = thick;
    const vec3 inLo(-kInHalf, t, -kInHalf), inHi(kInHalf, t + kInHeight, kInHalf);
    const vec3 outLo(-kInHalf - t, 0.0f, -kInHalf - t), outHi(kInHalf + t, 2.0f * t + kInHeight, kInHalf + t);
    // The window's hole on the planes x = const: (y, z) ranges.
    const vec2 holeLo(t + kWindowSill, -kWindowHalf), holeHi(t + kWindowTop, kWindowHalf);
    for (int box = 0; box < 2; ++box) {
        const vec3 lo = box == 0 ? outLo : inLo, hi = box == 0 ? outHi : inHi;
        for (int axis = 0; axis < 3; ++axis) {
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            const vec2 rlo(lo[u], lo[v]), rhi(hi[u], hi[v]);
            const uint32_t m = box == 0 ? 1 : 0;
            if (!(box == 0 && axis == 1)) addRect(s, axis, lo[axis], rlo, rhi, m);  // the ground is its floor
            if (window && axis == 0)
                addRectWithHole(s, axis, hi[axis], rlo, rhi, holeLo, holeHi, m);
            else
                addRect(s, axis, hi[axis], rlo, rhi, m);
        }
    }
    if (window) {  // the reveals: the hole's sides through the wall
        addRect(s, 1, holeLo.x, vec2(holeLo.y, inHi.x), vec2(holeHi.y, outHi.x), 0);  // (z, x)
        addRect(s, 1, holeHi.x, vec2(holeLo.y, inHi.x), vec2(holeHi.y, outHi.x), 0);
        addRect(s, 2, holeLo.y, vec2(inHi.x, holeLo.x), vec2(outHi.x, holeHi.x), 0);  // (x, y)
        addRect(s, 2, holeHi.y, vec2(inHi.x, holeLo.x), vec2(outHi.x, holeHi.x), 0);
    }
    s.lights.push_back(Light{.type = LightType::Directional, .direction = kSun, .irradiance = vec3(kSunE)});
    s.hasLights = true;
    s.environment.radiance = vec3(kSky);
    s.camera = Camera{.position = vec3(1.1f, t + 1.5f, 1.1f),
                      .target = vec3(-kInHalf, t + 0.6f, -0.9f),
                      .up = vec3(0, 1, 0),
                      .fovYDeg = 80};
    s.hasCamera = true;
    return s;
}

// The sunlit ground outside, far from the room: ρ·E·cos θ/π from the sun and ρ·L from the whole sky.
float outsideRadiance() {
    return kRhoOut * (kSunE * -kSun.y / kPi + kSky);
}

TEST(VctQualityScenes, ClosedRoomInASunlitExteriorStaysDark) {
    // Walls 4 and 2 leaf cells thick at R = 64 and 128 (2 cells at R = 64 is the wall of 4 at
    // R = 128). Inside, the exact answer is 0; the mean interior radiance relative to the sunlit
    // ground outside is, today: 4 cells 0.0068 (R = 64), 0.0099 (R = 128); 2 cells 0.0166, 0.0119 —
    // the wide cones' coarse samples average the lit outer faces with the dark inner ones. The
    // quality issue's target: ≤ 0.005 for walls ≥ 4 cells thick, ≤ 0.01 for 2 cells. Bounds:
    // today's + 10 % (the photons' and cones' jitter moves it by under 0.5 % from seed to seed), so
    // that more leak fails and less never does.
    struct Case {
        int cells, resolution;
        float bound;
    };
    for (const Case& c :
         {Case{4, 64, 0.0075f}, Case{4, 128, 0.0109f}, Case{2, 64, 0.0183f}, Case{2, 128, 0.0132f}}) {
        SCOPED_TRACE(std::to_string(c.cells) + " cells at R " + std::to_string(c.resolution));
        const Scene s = sunlitRoom(float(c.cells) * cellSize(c.resolution), false);
        const Result<VoxelGrid> grid = makeVoxelGrid(s, c.resolution);
        ASSERT_TRUE(grid.ok());
        ASSERT_NEAR(grid->cellSize(), cellSize(c.resolution), 1e-5f);  // the region holds the ground
        // The path tracer confirms that the room is sealed: no path from the camera gets out.
        const Image ref = render(s, {.mode = RenderMode::Reference, .size = 16, .spp = 4, .bounces = 2});
        EXPECT_EQ(maxComponent(meanPixel(ref)), 0.0f);
        const Image img = render(s, {.size = 32, .resolution = c.resolution});
        const float leak = luminance(meanPixel(img)) / outsideRadiance();
        EXPECT_LE(leak, c.bound) << "mean interior radiance relative to the outside " << outsideRadiance();
        if (HasFailure()) test::writeFailureImage("vct_sunlit_room_closed.exr", img);
    }
}

TEST(VctQualityScenes, SunlitRoomWithAWindowAgainstTheReference) {
    // Walls 4 cells thick at R = 128 (0.32 m); the sun, the sky and the sunlit ground come in
    // through the window. 32×32 pixels, 256 paths: over six pairs of reference seeds the indirect
    // energy moves by ±0.005. Today vct's indirect energy is 0.984 of the truth, but as two errors
    // that cancel: the light through the window alone reaches 0.60 of the truth (the same room with
    // a black exterior, below), and the closed room's leak (above) amounts to 0.44 of this room's
    // true indirect light. The quality issue's target is 0.85–1.15 with the light coming in only
    // through the window. Ceiling 1.15, the target's: more light than the truth is no improvement.
    // Floor 0.55, under the window's own share, so that a renderer that leaks nothing still passes
    // and one that also loses window light fails.
    const Indirect m = compareIndirect(sunlitRoom(4.0f * cellSize(128), true), 32, 256, 128);
    EXPECT_GE(m.energy, 0.55) << "indirect energy";
    EXPECT_LE(m.energy, 1.15) << "indirect energy";
    if (HasFailure()) m.writeImages("vct_sunlit_room_window");
}

TEST(VctQualityScenes, LightThroughAWindowAloneAgainstTheReference) {
    // The room with the window, its exterior black (the ground and the walls' outer faces): no
    // lit surface outside, so that all of the light inside came in through the window, as the sun
    // patch on the floor and the sky on the walls, and no leak adds to it. Today's indirect
    // energy is 0.60 of the truth (0.60–0.61 over vct's seeds, ±0.01 over the reference's), its
    // mae_rel on 4×4 blocks 0.477 (per pixel 0.58, mostly the reference's noise). The quality
    // issue's target: energy 0.85–1.15. Bounds: a floor under today's energy, 0.55, so that a loss
    // fails; the target's ceiling, 1.15; the block error today's + 10 %, 0.53.
    const Indirect m = compareIndirect(sunlitRoom(4.0f * cellSize(128), true, 0.0f), 32, 256, 128);
    EXPECT_GE(m.energy, 0.55) << "indirect energy";
    EXPECT_LE(m.energy, 1.15) << "indirect energy";
    EXPECT_LE(m.maeBlock, 0.53) << "indirect mae_rel on 4x4 blocks";
    if (HasFailure()) m.writeImages("vct_window_light");
}

// ---------------------------------------------------------------------------------------------
// The Cornell box with a lamp.

// The built-in box with an emissive quad (emitting on both sides) 1 cm under the ceiling,
// 0.13 m × 0.105 m (a quarter of the ceiling's width: the published light's quad), instead of its
// point light. At R = 64 (9 mm cells) the lamp lies about a cell under the
// ceiling.
Scene cornellWithLamp() {
    Scene s = makeCornellBox();
    s.lights.clear();
    s.materials.push_back(Material{.name = "lamp", .albedo = vec3(0.0f), .emission = vec3(12.0f)});
    addQuad(s, vec3(0.343f, 0.5388f, 0.227f), vec3(0.343f, 0.5388f, 0.332f), vec3(0.213f, 0.5388f, 0.332f),
            vec3(0.213f, 0.5388f, 0.227f), uint32_t(s.materials.size() - 1));
    return s;
}

TEST(VctQualityScenes, CornellBoxWithALampAgainstTheReference) {
    // 32×32 pixels, R = 64; the reference at 1024 paths, as the ceiling beside the lamp, lit from
    // 1 cm, makes its indirect light noisy: over six pairs of seeds the indirect energy moves by
    // ±0.02 and the block error by ±0.02. Today vct's indirect energy is 0.734 of the truth, its
    // mae_rel 0.370 on 4×4 blocks and 0.524 per pixel. The quality issue's targets: energy
    // 0.90–1.10, mae_rel ≤ 0.25 on blocks and per pixel. Bounds: a floor under today's energy, 0.66, so that
    // a loss fails, and a ceiling at the target's 1.10 (more light than the truth is no improvement); the
    // errors today's + ~15 % (the reference's noise and a margin): 0.42 on blocks, 0.60 per pixel.
    const Indirect m = compareIndirect(cornellWithLamp(), 32, 1024, 64);
    EXPECT_GE(m.energy, 0.66) << "indirect energy";
    EXPECT_LE(m.energy, 1.10) << "indirect energy";
    EXPECT_LE(m.maeBlock, 0.42) << "indirect mae_rel on 4x4 blocks";
    EXPECT_LE(m.maePixel, 0.60) << "indirect mae_rel per pixel";
    if (HasFailure()) m.writeImages("vct_cornell_lamp");
}

}  // namespace
}  // namespace vct
