// The built-in demo scene: the Cornell box as published by the Cornell Program of Computer
// Graphics (www.graphics.cornell.edu/online/box/data.html), millimetres converted to metres.
// Their camera looks down +Z from z = −0.8 m; +X is to the camera's left (red wall).
#include "vct/scene/load.h"

namespace vct {
namespace {

struct Quad {
    float v[4][3];  // mm, counter-clockwise as published
    int material;
};

// 0 white, 1 red, 2 green.
constexpr Quad kQuads[] = {
        // floor, ceiling, back wall
        {{{552.8f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 559.2f}, {549.6f, 0.0f, 559.2f}}, 0},
        {{{556.0f, 548.8f, 0.0f}, {556.0f, 548.8f, 559.2f}, {0.0f, 548.8f, 559.2f}, {0.0f, 548.8f, 0.0f}}, 0},
        {{{549.6f, 0.0f, 559.2f}, {0.0f, 0.0f, 559.2f}, {0.0f, 548.8f, 559.2f}, {556.0f, 548.8f, 559.2f}}, 0},
        // right wall (green), left wall (red)
        {{{0.0f, 0.0f, 559.2f}, {0.0f, 0.0f, 0.0f}, {0.0f, 548.8f, 0.0f}, {0.0f, 548.8f, 559.2f}}, 2},
        {{{552.8f, 0.0f, 0.0f}, {549.6f, 0.0f, 559.2f}, {556.0f, 548.8f, 559.2f}, {556.0f, 548.8f, 0.0f}}, 1},
        // short block
        {{{130.0f, 165.0f, 65.0f},
          {82.0f, 165.0f, 225.0f},
          {240.0f, 165.0f, 272.0f},
          {290.0f, 165.0f, 114.0f}},
         0},
        {{{290.0f, 0.0f, 114.0f}, {290.0f, 165.0f, 114.0f}, {240.0f, 165.0f, 272.0f}, {240.0f, 0.0f, 272.0f}},
         0},
        {{{130.0f, 0.0f, 65.0f}, {130.0f, 165.0f, 65.0f}, {290.0f, 165.0f, 114.0f}, {290.0f, 0.0f, 114.0f}},
         0},
        {{{82.0f, 0.0f, 225.0f}, {82.0f, 165.0f, 225.0f}, {130.0f, 165.0f, 65.0f}, {130.0f, 0.0f, 65.0f}}, 0},
        {{{240.0f, 0.0f, 272.0f}, {240.0f, 165.0f, 272.0f}, {82.0f, 165.0f, 225.0f}, {82.0f, 0.0f, 225.0f}},
         0},
        // tall block
        {{{423.0f, 330.0f, 247.0f},
          {265.0f, 330.0f, 296.0f},
          {314.0f, 330.0f, 456.0f},
          {472.0f, 330.0f, 406.0f}},
         0},
        {{{423.0f, 0.0f, 247.0f}, {423.0f, 330.0f, 247.0f}, {472.0f, 330.0f, 406.0f}, {472.0f, 0.0f, 406.0f}},
         0},
        {{{472.0f, 0.0f, 406.0f}, {472.0f, 330.0f, 406.0f}, {314.0f, 330.0f, 456.0f}, {314.0f, 0.0f, 456.0f}},
         0},
        {{{314.0f, 0.0f, 456.0f}, {314.0f, 330.0f, 456.0f}, {265.0f, 330.0f, 296.0f}, {265.0f, 0.0f, 296.0f}},
         0},
        {{{265.0f, 0.0f, 296.0f}, {265.0f, 330.0f, 296.0f}, {423.0f, 330.0f, 247.0f}, {423.0f, 0.0f, 247.0f}},
         0},
};

}  // namespace

Scene makeCornellBox() {
    Scene scene;
    scene.materials = {
            Material{.name = "white", .albedo = vec3(0.73f)},
            Material{.name = "red", .albedo = vec3(0.63f, 0.065f, 0.05f)},
            Material{.name = "green", .albedo = vec3(0.14f, 0.45f, 0.09f)},
    };
    Mesh mesh;
    mesh.name = "builtin:cornell-box";
    for (const Quad& q : kQuads) {
        const auto base = uint32_t(mesh.positions.size());
        for (const auto& v : q.v) mesh.positions.push_back(vec3(v[0], v[1], v[2]) * 0.001f);
        for (uint32_t t : {0u, 1u, 2u, 0u, 2u, 3u}) mesh.indices.push_back(base + t);
        mesh.materialIds.push_back(uint32_t(q.material));
        mesh.materialIds.push_back(uint32_t(q.material));
    }
    scene.meshes.push_back(std::move(mesh));

    // Cornell's camera: 35 mm lens on a 25 mm film → 2·atan(12.5/35) = 39.3° vertical.
    scene.camera = Camera{.position = vec3(0.278f, 0.273f, -0.800f),
                          .target = vec3(0.278f, 0.273f, 0.0f),
                          .up = vec3(0.0f, 1.0f, 0.0f),
                          .fovYDeg = 39.3f};
    scene.hasCamera = true;
    // A point light 5 cm under the centre of the ceiling, where the published light quad sits,
    // roughly as bright as that quad (L ≈ 12 W/(m²·sr) over 0.0137 m² ≈ 0.17 W/sr straight
    // down), raised so that the box reads well at exposure 0.
    Light light;
    light.type = LightType::Point;
    light.position = vec3(0.278f, 0.4988f, 0.2795f);
    light.intensity = vec3(0.5f, 0.45f, 0.38f);
    scene.lights.push_back(light);
    scene.hasLights = true;
    scene.render.width = 512;
    scene.render.height = 512;
    return scene;
}

}  // namespace vct
