// Closed-form cases for direct light and the reference path tracer: a lit diffuse plane
// (L = E·ρ/π for each light type) and the furnace (a closed emitting sphere).
#include <gtest/gtest.h>

#include <memory>

#include "support/test_scenes.h"
#include "vct/image/image.h"
#include "vct/render/renderer.h"

namespace vct {
namespace {

using test::makeFurnaceSphere;
using test::makeLitPlane;
using test::meanPixel;

Image renderOrDie(const Scene& scene, RenderMode mode, int spp, int bounces = 0) {
    RenderOptions o;
    o.mode = mode;
    o.width = scene.render.width;
    o.height = scene.render.height;
    o.spp = spp;
    o.bounces = bounces;
    Result<Image> img = renderImage(scene, o);
    EXPECT_TRUE(img.ok()) << (img.ok() ? "" : img.error().message);
    return img.ok() ? std::move(img).value() : Image();
}

constexpr float kRho = 0.5f;

struct PlaneCase {
    const char* name;
    Light light;
    vec3 environment;
    float expected;  // radiance of the plane at its centre
    float tolerance;
};

std::vector<PlaneCase> planeCases() {
    std::vector<PlaneCase> cases;
    const vec3 dir = glm::normalize(vec3(0.3f, -1.0f, 0.2f));
    {
        Light l{.type = LightType::Directional, .direction = dir, .irradiance = vec3(5.0f)};
        // Point sources and the sun are evaluated exactly: only float rounding (1e-4 rel).
        cases.push_back({"directional", l, vec3(0), 5.0f * -dir.y * kRho / kPi, 1e-4f});
    }
    {
        Light l{.type = LightType::Point, .position = vec3(0, 2, 0), .intensity = vec3(3.0f)};
        // Pixels see points within r ≈ 0.044 m of the centre: E varies by cos³ ≈ 1 − 1.5(r/h)² ≈ 7e-4.
        cases.push_back({"point", l, vec3(0), 3.0f / 4.0f * kRho / kPi, 1e-3f});
    }
    {
        Light l{.type = LightType::Spot,
                .position = vec3(0, 2, 0),
                .direction = vec3(0, -1, 0),
                .intensity = vec3(10.0f),
                .cosInner = std::cos(glm::radians(20.0f)),
                .cosOuter = std::cos(glm::radians(30.0f))};
        cases.push_back({"spot", l, vec3(0), 10.0f / 4.0f * kRho / kPi, 1e-3f});
    }
    return cases;
}

TEST(LitPlane, DeltaLightsGiveEtimesRhoOverPiInDirectAndReference) {
    for (const PlaneCase& c : planeCases()) {
        Scene s = makeLitPlane(kRho);
        s.lights = {c.light};
        for (RenderMode mode : {RenderMode::Direct, RenderMode::Reference}) {
            const vec3 m = meanPixel(renderOrDie(s, mode, 4));
            EXPECT_NEAR(m.x, c.expected, c.expected * c.tolerance) << c.name << " mode " << int(mode);
            EXPECT_NEAR(m.y, c.expected, c.expected * c.tolerance) << c.name;
        }
    }
}

TEST(LitPlane, SpotFalloffBetweenInnerAndOuterCone) {
    Scene s = makeLitPlane(kRho);
    Light l{.type = LightType::Spot,
            .position = vec3(0, 2, 0),
            .direction = vec3(0, -1, 0),
            .intensity = vec3(10.0f),
            .cosInner = std::cos(glm::radians(20.0f)),
            .cosOuter = std::cos(glm::radians(30.0f))};
    s.lights = {l};
    const float theta = glm::radians(25.0f);
    const float x = 2.0f * std::tan(theta);
    s.camera.position = vec3(x, 5.0f, 0.0f);
    s.camera.target = vec3(x, 0.0f, 0.0f);
    const float t = (std::cos(theta) - l.cosOuter) / (l.cosInner - l.cosOuter);
    const float falloff = t * t * (3 - 2 * t);
    // E = I·falloff·cosθ / d², d = h / cosθ.
    const float expected = 10.0f * falloff * std::pow(std::cos(theta), 3.0f) / 4.0f * kRho / kPi;
    const vec3 m = meanPixel(renderOrDie(s, RenderMode::Direct, 1));
    // The 1° view spans ±0.044 m around the target, ±0.3° of θ where the falloff is steep
    // (d ln L/dθ ≈ 6 per rad): the mean moves by < 1%.
    EXPECT_NEAR(m.x, expected, expected * 0.01f);
}

TEST(LitPlane, UniformSkyGivesRhoTimesSkyRadiance) {
    Scene s = makeLitPlane(kRho);
    s.lights.clear();
    s.environment.radiance = vec3(0.3f);
    for (RenderMode mode : {RenderMode::Direct, RenderMode::Reference}) {
        const vec3 m = meanPixel(renderOrDie(s, mode, 256));
        // 64 pixels × 256 samples of a cosine-sampled sky with MIS: the estimator's relative
        // standard deviation is below 1%, the plane (±50 m seen from 0) hides nothing above.
        EXPECT_NEAR(m.x, kRho * 0.3f, kRho * 0.3f * 0.02f) << int(mode);
    }
}

TEST(LitPlane, EnvironmentMapIsImportanceSampledWithoutBias) {
    // An equirectangular map: the upper hemisphere a sky gradient, the lower one black except
    // a bright band (seen only from below, so it must not light the plane's upper side).
    auto map = std::make_shared<Image>(64, 32);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x) {
            const bool upper = y < 16;
            map->at(x, y) =
                    upper ? vec3(0.2f + 0.6f * float(x) / 63.0f) : (y == 24 ? vec3(50.0f) : vec3(0.0f));
        }
    // E = ∫ L cosθ dω over the upper hemisphere; per texel row, cosθ·sinθ dθ dφ.
    double e = 0.0;
    for (int y = 0; y < 16; ++y) {
        const double t0 = y * kPi / 32.0, t1 = (y + 1) * kPi / 32.0;
        const double rowWeight =
                0.5 * (std::sin(t1) * std::sin(t1) - std::sin(t0) * std::sin(t0));  // ∫cos sin dθ
        for (int x = 0; x < 64; ++x) e += double(map->at(x, y).x) * rowWeight * (2.0 * kPi / 64.0);
    }
    Scene s = makeLitPlane(kRho);
    s.lights.clear();
    s.environment.map = map;
    s.environment.scale = 2.0f;
    const float expected = float(2.0 * e) * kRho / kPi;
    for (RenderMode mode : {RenderMode::Direct, RenderMode::Reference}) {
        const vec3 m = meanPixel(renderOrDie(s, mode, 256));
        // 64 pixels × 256 MIS samples of a smooth map: < 1% noise; 2% bound.
        EXPECT_NEAR(m.x, expected, expected * 0.02f) << int(mode);
    }
}

TEST(Furnace, ClosedEmittingSphereConvergesToGeometricSeries) {
    const float a = 0.5f;
    const vec3 le(1.0f);
    const Scene s = makeFurnaceSphere(a, le);
    for (int bounces : {0, 1, 3, 12}) {
        float expected = 0.0f;
        for (int k = 0; k <= bounces + 1; ++k) expected += std::pow(a, float(k));
        const vec3 m = meanPixel(renderOrDie(s, RenderMode::Reference, 64, bounces));
        // Every point of a closed Lambertian enclosure sees only the enclosure, so the exact
        // radiance is Le·Σ_{k≤B+1} a^k at every pixel; 256 pixels × 64 paths keep the noise of
        // the mean well under 1% (emitter sampling by area, Russian roulette past 3 bounces).
        EXPECT_NEAR(m.x, expected, expected * 0.01f) << "bounces " << bounces;
    }
    // Direct mode is the B = 0 case: Le (seen) + a·Le (reflected once).
    const vec3 d = meanPixel(renderOrDie(s, RenderMode::Direct, 64));
    EXPECT_NEAR(d.x, 1.0f + a, (1.0f + a) * 0.01f);
}

TEST(Renderer, DegenerateCameraIsAnError) {
    Scene s = makeLitPlane(kRho);
    s.camera.target = s.camera.position;
    RenderOptions o;
    o.width = o.height = 4;
    Result<Image> r = renderImage(s, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("camera"), std::string::npos);
    s = makeLitPlane(kRho);
    s.camera.up = vec3(0, -1, 0);  // along the view direction
    r = renderImage(s, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("up"), std::string::npos);
}

}  // namespace
}  // namespace vct
