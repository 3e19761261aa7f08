// Shading of ray hits: interpolation, textures with ray-footprint mip selection, tangent-space
// normal maps with per-triangle tangents, and the Lambert + normalized Phong BSDF.
#include "vct/render/surface.h"

#include <algorithm>

namespace vct {
namespace {

vec3 reflect(vec3 wo, vec3 n) {
    return 2.0f * glm::dot(wo, n) * n - wo;
}

float specularProbability(const SurfacePoint& sp) {
    const float s = luminance(sp.specular);
    const float d = luminance(sp.albedo);
    return s + d > 0.0f ? s / (s + d) : 0.0f;
}

}  // namespace

vec3 sampleCosineHemisphere(vec3 n, float u1, float u2) {
    const float r = std::sqrt(u1);
    const float phi = kTwoPi * u2;
    vec3 t, b;
    makeBasis(n, t, b);
    return glm::normalize(r * std::cos(phi) * t + r * std::sin(phi) * b +
                          std::sqrt(std::max(0.0f, 1.0f - u1)) * n);
}

vec3 emissionAt(const Scene& scene, uint32_t mesh, uint32_t triangle, float u, float v) {
    const Mesh& m = scene.meshes[mesh];
    const Material& mat = scene.materials[m.materialIds[triangle]];
    vec3 e = mat.emission;
    if (mat.emissionTexture >= 0 && !m.uvs.empty() && maxComponent(e) > 0.0f) {
        const uint32_t* idx = &m.indices[3 * size_t(triangle)];
        const vec2 uv = (1.0f - u - v) * m.uvs[idx[0]] + u * m.uvs[idx[1]] + v * m.uvs[idx[2]];
        e *= vec3(scene.textures[size_t(mat.emissionTexture)].sample(uv, 0.0f));
    }
    return e;
}

SurfacePoint makeSurfacePoint(const RayScene& rays, const Hit& hit, vec3 dir, float footprint) {
    const Scene& scene = rays.scene();
    const Mesh& mesh = scene.meshes[hit.mesh];
    const WorldMesh& wm = rays.worldMesh(hit.mesh);
    const uint32_t* idx = &mesh.indices[3 * size_t(hit.triangle)];
    const float w0 = 1.0f - hit.u - hit.v;
    const vec3 p0 = wm.positions[idx[0]], p1 = wm.positions[idx[1]], p2 = wm.positions[idx[2]];

    SurfacePoint sp;
    sp.mesh = hit.mesh;
    sp.triangle = hit.triangle;
    sp.position = w0 * p0 + hit.u * p1 + hit.v * p2;
    const vec3 e1 = p1 - p0, e2 = p2 - p0;
    const vec3 cross = glm::cross(e1, e2);
    const float area2 = glm::length(cross);
    vec3 ng = area2 > 0.0f ? cross / area2 : vec3(0.0f, 1.0f, 0.0f);
    if (glm::dot(ng, dir) > 0.0f) ng = -ng;
    sp.ng = ng;
    vec3 n = ng;
    if (!wm.normals.empty()) {
        const vec3 ns = w0 * wm.normals[idx[0]] + hit.u * wm.normals[idx[1]] + hit.v * wm.normals[idx[2]];
        const float len = glm::length(ns);
        if (len > 1e-8f) n = ns / len;
        if (glm::dot(n, ng) < 0.0f) n = -n;
    }

    const Material& mat = scene.materials[mesh.materialIds[hit.triangle]];
    vec4 base(mat.albedo, 1.0f);
    float lodBias = 0.0f;
    vec2 duv1(0.0f), duv2(0.0f);
    if (!mesh.uvs.empty()) {
        const vec2 t0 = mesh.uvs[idx[0]], t1 = mesh.uvs[idx[1]], t2 = mesh.uvs[idx[2]];
        sp.uv = w0 * t0 + hit.u * t1 + hit.v * t2;
        duv1 = t1 - t0;
        duv2 = t2 - t0;
        // Texels per metre on this triangle: sqrt(uv area / world area); the mip level is log2 of
        // the footprint in texels, foreshortened by the viewing angle.
        const float uvArea2 = std::abs(duv1.x * duv2.y - duv2.x * duv1.y);
        const float cosView =
                std::max(std::abs(glm::dot(dir, ng)) / std::max(glm::length(dir), 1e-20f), 0.05f);
        if (area2 > 0.0f && uvArea2 > 0.0f && footprint > 0.0f)
            lodBias = std::log2(footprint * std::sqrt(uvArea2 / area2) / std::sqrt(cosView));
        else
            lodBias = -100.0f;
    }
    auto texLod = [&](int tex) { return lodBias + scene.textures[size_t(tex)].halfLog2Texels; };
    auto sampleTex = [&](int tex) { return scene.textures[size_t(tex)].sample(sp.uv, texLod(tex)); };

    if (mat.albedoTexture >= 0 && !mesh.uvs.empty()) base *= sampleTex(mat.albedoTexture);
    if (!mesh.colors.empty())
        base *= vec4(w0 * mesh.colors[idx[0]] + hit.u * mesh.colors[idx[1]] + hit.v * mesh.colors[idx[2]],
                     1.0f);
    if (mat.metallicWorkflow) {
        float metallic = mat.metallic, roughness = mat.roughness;
        if (mat.metallicRoughnessTexture >= 0 && !mesh.uvs.empty()) {
            const vec4 mr = sampleTex(mat.metallicRoughnessTexture);
            roughness *= mr.y;
            metallic *= mr.z;
        }
        sp.albedo = vec3(base) * (1.0f - metallic);
        sp.specular = glm::mix(vec3(0.04f), vec3(base), metallic);
        sp.exponent = exponentFromRoughness(roughness);
    } else {
        sp.albedo = vec3(base);
        sp.specular = mat.specular;
        sp.exponent = mat.exponent;
    }
    sp.emission = mat.emission;
    if (mat.emissionTexture >= 0 && !mesh.uvs.empty() && maxComponent(sp.emission) > 0.0f)
        sp.emission *= vec3(sampleTex(mat.emissionTexture));

    if (mat.normalTexture >= 0 && !mesh.uvs.empty()) {
        const float det = duv1.x * duv2.y - duv2.x * duv1.y;
        if (std::abs(det) > 1e-12f) {
            vec3 t = (e1 * duv2.y - e2 * duv1.y) / det;
            t -= n * glm::dot(n, t);
            const float tl = glm::length(t);
            if (tl > 1e-12f) {
                t /= tl;
                const vec3 b = glm::cross(n, t);
                const vec4 tex = sampleTex(mat.normalTexture);
                vec3 tn = vec3(tex) * 2.0f - 1.0f;
                tn.x *= mat.normalScale;
                tn.y *= mat.normalScale;
                const vec3 mapped = tn.x * t + tn.y * b + tn.z * n;
                const float ml = glm::length(mapped);
                if (ml > 1e-8f) n = mapped / ml;
                // A normal map must not turn the surface away from the viewer.
                if (glm::dot(n, -dir) <= 0.0f)
                    n = glm::normalize(n + ng * (1e-3f - glm::dot(n, -glm::normalize(dir))));
            }
        }
    }
    sp.n = n;
    return sp;
}

vec3 evalBsdf(const SurfacePoint& sp, vec3 wo, vec3 wi) {
    if (glm::dot(wi, sp.ng) <= 0.0f || glm::dot(wi, sp.n) <= 0.0f) return vec3(0.0f);
    vec3 f = sp.albedo * kInvPi;
    if (maxComponent(sp.specular) > 0.0f) {
        const float c = glm::dot(reflect(wo, sp.n), wi);
        if (c > 0.0f) f += sp.specular * ((sp.exponent + 2.0f) / kTwoPi * std::pow(c, sp.exponent));
    }
    return f;
}

float pdfBsdf(const SurfacePoint& sp, vec3 wo, vec3 wi) {
    const float cosN = glm::dot(wi, sp.n);
    if (cosN <= 0.0f || glm::dot(wi, sp.ng) <= 0.0f) return 0.0f;
    const float ps = specularProbability(sp);
    float pdf = (1.0f - ps) * cosN * kInvPi;
    if (ps > 0.0f) {
        const float c = glm::dot(reflect(wo, sp.n), wi);
        if (c > 0.0f) pdf += ps * (sp.exponent + 1.0f) / kTwoPi * std::pow(c, sp.exponent);
    }
    return pdf;
}

BsdfSample sampleBsdf(const SurfacePoint& sp, vec3 wo, Rng& rng) {
    BsdfSample s;
    const float ps = specularProbability(sp);
    if (ps == 0.0f && maxComponent(sp.albedo) <= 0.0f) return s;
    const float choice = rng.next();
    const float u1 = rng.next(), u2 = rng.next();
    if (choice < ps) {
        // cos α = u^(1/(n+1)) around the mirror direction: pdf (n+1)/(2π) cos^n α.
        const vec3 r = reflect(wo, sp.n);
        const float cosA = std::pow(u1, 1.0f / (sp.exponent + 1.0f));
        const float sinA = std::sqrt(std::max(0.0f, 1.0f - cosA * cosA));
        const float phi = kTwoPi * u2;
        vec3 t, b;
        makeBasis(r, t, b);
        s.wi = glm::normalize(sinA * std::cos(phi) * t + sinA * std::sin(phi) * b + cosA * r);
    } else {
        s.wi = sampleCosineHemisphere(sp.n, u1, u2);
    }
    s.pdf = pdfBsdf(sp, wo, s.wi);
    if (s.pdf <= 0.0f) return BsdfSample{};
    s.f = evalBsdf(sp, wo, s.wi);
    return s;
}

}  // namespace vct
