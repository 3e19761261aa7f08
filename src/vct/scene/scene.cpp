// Scene-wide queries and the small material/light helpers shared by every pass.
#include "vct/scene/scene.h"

#include <algorithm>

namespace vct {

float exponentFromRoughness(float roughness) {
    const float r = std::clamp(roughness, 0.0f, 1.0f);
    const float alpha = std::max(r * r, 1e-3f);
    const float blinn = 2.0f / (alpha * alpha) - 2.0f;
    return std::clamp(blinn * 0.25f, 1.0f, 10000.0f);
}

float spotFalloff(const Light& light, float cosTheta) {
    if (cosTheta >= light.cosInner) return 1.0f;
    if (cosTheta <= light.cosOuter) return 0.0f;
    const float t = (cosTheta - light.cosOuter) / (light.cosInner - light.cosOuter);
    return t * t * (3.0f - 2.0f * t);
}

size_t Scene::triangleCount() const {
    size_t n = 0;
    for (const Mesh& m : meshes) n += m.triangleCount();
    return n;
}

bool Scene::hasDynamicMeshes() const {
    for (const Mesh& m : meshes)
        if (m.dynamic) return true;
    return false;
}

size_t Scene::vertexCount() const {
    size_t n = 0;
    for (const Mesh& m : meshes) n += m.positions.size();
    return n;
}

Bounds Scene::worldBounds() const {
    Bounds b;
    for (const Mesh& m : meshes)
        for (vec3 p : m.positions) b.extend(vec3(m.worldFromObject * vec4(p, 1.0f)));
    return b;
}

size_t countDegenerateTriangles(const Scene& scene) {
    size_t n = 0;
    for (const Mesh& m : scene.meshes) {
        for (size_t t = 0; t < m.triangleCount(); ++t) {
            const vec3 a = vec3(m.worldFromObject * vec4(m.positions[m.indices[3 * t]], 1.0f));
            const vec3 b = vec3(m.worldFromObject * vec4(m.positions[m.indices[3 * t + 1]], 1.0f));
            const vec3 c = vec3(m.worldFromObject * vec4(m.positions[m.indices[3 * t + 2]], 1.0f));
            const float area2 = glm::length(glm::cross(b - a, c - a));
            if (!(area2 > 0.0f) || !std::isfinite(area2)) ++n;
        }
    }
    return n;
}

}  // namespace vct
