#include "vct/render/lights.h"

#include <algorithm>

#include "vct/image/image.h"
#include "vct/render/surface.h"

namespace vct {

vec2 directionToEquirect(vec3 d) {
    const float u = 0.5f + std::atan2(d.x, -d.z) / kTwoPi;
    const float v = std::acos(std::clamp(d.y, -1.0f, 1.0f)) / kPi;
    return vec2(u, v);
}

vec3 equirectToDirection(vec2 uv) {
    const float phi = (uv.x - 0.5f) * kTwoPi;
    const float theta = uv.y * kPi;
    const float s = std::sin(theta);
    return vec3(s * std::sin(phi), std::cos(theta), -s * std::cos(phi));
}

namespace {

// Index of the first cdf entry > u (cdf ascending, last = 1).
size_t sampleCdf(const float* cdf, size_t n, float u) {
    const float* it = std::upper_bound(cdf, cdf + n, u);
    return std::min(size_t(it - cdf), n - 1);
}

}  // namespace

LightSampler::LightSampler(const RayScene& rays) : rays_(rays) {
    const Scene& scene = rays.scene();
    emitterOfTriangle_.resize(scene.meshes.size());
    double total = 0.0;
    std::vector<double> weights;
    for (uint32_t mi = 0; mi < scene.meshes.size(); ++mi) {
        const Mesh& mesh = scene.meshes[mi];
        const WorldMesh& wm = rays.worldMesh(mi);
        for (uint32_t t = 0; t < mesh.triangleCount(); ++t) {
            const Material& mat = scene.materials[mesh.materialIds[t]];
            if (maxComponent(mat.emission) <= 0.0f) continue;
            const uint32_t* idx = &mesh.indices[3 * size_t(t)];
            const float area = 0.5f * glm::length(glm::cross(wm.positions[idx[1]] - wm.positions[idx[0]],
                                                             wm.positions[idx[2]] - wm.positions[idx[0]]));
            if (!(area > 0.0f) || !std::isfinite(area)) continue;
            // Power estimate from the centroid's emission (textures included).
            const float power = luminance(emissionAt(scene, mi, t, 1.0f / 3.0f, 1.0f / 3.0f)) * area;
            if (!(power > 0.0f)) continue;
            if (emitterOfTriangle_[mi].empty())
                emitterOfTriangle_[mi].assign(mesh.triangleCount(), UINT32_MAX);
            emitterOfTriangle_[mi][t] = uint32_t(emitters_.size());
            emitters_.push_back({mi, t, area});
            weights.push_back(power);
            total += power;
        }
    }
    double acc = 0.0;
    for (double w : weights) {
        acc += w;
        emitterCdf_.push_back(float(acc / total));
        emitterProb_.push_back(float(w / total));
    }
    if (!emitterCdf_.empty()) emitterCdf_.back() = 1.0f;

    const Environment& env = scene.environment;
    if (env.map && env.map->width > 0 && env.map->height > 0) {
        const Image& img = *env.map;
        const int w = img.width, h = img.height;
        colCdf_.resize(size_t(w) * size_t(h));
        texelProb_.resize(size_t(w) * size_t(h));
        std::vector<double> rowSum(static_cast<size_t>(h));
        double sum = 0.0;
        for (int y = 0; y < h; ++y) {
            const double sinT = std::sin((double(y) + 0.5) / h * double(kPi));
            double rs = 0.0;
            for (int x = 0; x < w; ++x) {
                const double v = std::max(0.0, double(luminance(img.at(x, y)))) * sinT + 1e-12;
                rs += v;
                colCdf_[size_t(y) * size_t(w) + size_t(x)] = float(rs);
                texelProb_[size_t(y) * size_t(w) + size_t(x)] = float(v);
            }
            for (int x = 0; x < w; ++x) colCdf_[size_t(y) * size_t(w) + size_t(x)] /= float(rs);
            colCdf_[size_t(y) * size_t(w) + size_t(w - 1)] = 1.0f;
            rowSum[size_t(y)] = rs;
            sum += rs;
        }
        double acc2 = 0.0;
        for (int y = 0; y < h; ++y) {
            acc2 += rowSum[size_t(y)];
            rowCdf_.push_back(float(acc2 / sum));
        }
        rowCdf_.back() = 1.0f;
        for (float& p : texelProb_) p = float(double(p) / sum);
        double meanLum = 0.0;
        for (const vec3& c : img.pixels) meanLum += luminance(c);
        envLuminance_ = float(meanLum / double(img.pixels.size())) * env.scale;
    } else {
        envLuminance_ = luminance(env.radiance);
    }
}

vec3 LightSampler::environment(vec3 d) const {
    const Environment& env = rays_.scene().environment;
    if (!env.map || env.map->width == 0) return env.radiance;
    const Image& img = *env.map;
    const vec2 uv = directionToEquirect(glm::normalize(d));
    const int x = std::clamp(int(uv.x * float(img.width)), 0, img.width - 1);
    const int y = std::clamp(int(uv.y * float(img.height)), 0, img.height - 1);
    return img.at(x, y) * env.scale;
}

size_t LightSampler::deltaCount() const {
    return rays_.scene().lights.size();
}

LightSample LightSampler::sampleDelta(size_t i, vec3 p) const {
    const Light& light = rays_.scene().lights[i];
    LightSample s;
    s.delta = true;
    if (light.type == LightType::Directional) {
        s.wi = -light.direction;
        s.radiance = light.irradiance;
        s.distance = std::numeric_limits<float>::infinity();
        return s;
    }
    const vec3 d = light.position - p;
    const float dist2 = glm::dot(d, d);
    if (!(dist2 > 0.0f)) return s;
    s.distance = std::sqrt(dist2);
    s.wi = d / s.distance;
    vec3 intensity = light.intensity;
    if (light.type == LightType::Spot) intensity *= spotFalloff(light, glm::dot(-s.wi, light.direction));
    s.radiance = intensity / dist2;
    return s;
}

LightSample LightSampler::sampleEmitter(vec3 p, Rng& rng) const {
    LightSample s;
    if (emitters_.empty()) return s;
    const size_t k = sampleCdf(emitterCdf_.data(), emitterCdf_.size(), rng.next());
    const Emitter& e = emitters_[k];
    const Mesh& mesh = rays_.scene().meshes[e.mesh];
    const WorldMesh& wm = rays_.worldMesh(e.mesh);
    const uint32_t* idx = &mesh.indices[3 * size_t(e.triangle)];
    float b1 = rng.next(), b2 = rng.next();
    if (b1 + b2 > 1.0f) b1 = 1.0f - b1, b2 = 1.0f - b2;
    const vec3 p0 = wm.positions[idx[0]], p1 = wm.positions[idx[1]], p2 = wm.positions[idx[2]];
    const vec3 y = (1.0f - b1 - b2) * p0 + b1 * p1 + b2 * p2;
    const vec3 ng = glm::normalize(glm::cross(p1 - p0, p2 - p0));
    const vec3 d = y - p;
    const float dist2 = glm::dot(d, d);
    if (!(dist2 > 0.0f)) return s;
    s.distance = std::sqrt(dist2);
    s.wi = d / s.distance;
    const float cosL = std::abs(glm::dot(ng, s.wi));
    if (cosL <= 1e-6f) return s;
    s.pdf = emitterProb_[k] / e.area * dist2 / cosL;
    s.radiance = emissionAt(rays_.scene(), e.mesh, e.triangle, b1, b2);
    s.point = y;
    s.normal = ng;
    s.onSurface = true;
    return s;
}

float LightSampler::pdfEmitter(vec3 p, uint32_t mesh, uint32_t triangle, vec3 y, vec3 ngAtY) const {
    if (mesh >= emitterOfTriangle_.size() || emitterOfTriangle_[mesh].empty()) return 0.0f;
    const uint32_t k = emitterOfTriangle_[mesh][triangle];
    if (k == UINT32_MAX) return 0.0f;
    const vec3 d = y - p;
    const float dist2 = glm::dot(d, d);
    const float cosL = std::abs(glm::dot(ngAtY, d)) / std::sqrt(dist2);
    if (cosL <= 1e-6f) return 0.0f;
    return emitterProb_[k] / emitters_[k].area * dist2 / cosL;
}

LightSample LightSampler::sampleEnvironment(vec3 n, Rng& rng) const {
    LightSample s;
    s.distance = std::numeric_limits<float>::infinity();
    const float u1 = rng.next(), u2 = rng.next();
    if (rowCdf_.empty()) {
        s.wi = sampleCosineHemisphere(n, u1, u2);
    } else {
        const Image& img = *rays_.scene().environment.map;
        const size_t y = sampleCdf(rowCdf_.data(), rowCdf_.size(), u1);
        const size_t x = sampleCdf(&colCdf_[y * size_t(img.width)], size_t(img.width), u2);
        // Uniform within the texel (in uv): jitter with fresh numbers.
        const vec2 uv((float(x) + rng.next()) / float(img.width),
                      (float(y) + rng.next()) / float(img.height));
        s.wi = equirectToDirection(uv);
    }
    s.pdf = pdfEnvironment(n, s.wi);
    s.radiance = environment(s.wi);
    return s;
}

float LightSampler::pdfEnvironment(vec3 n, vec3 wi) const {
    if (rowCdf_.empty()) return std::max(0.0f, glm::dot(n, wi)) * kInvPi;
    const Image& img = *rays_.scene().environment.map;
    const vec2 uv = directionToEquirect(wi);
    const int x = std::clamp(int(uv.x * float(img.width)), 0, img.width - 1);
    const int y = std::clamp(int(uv.y * float(img.height)), 0, img.height - 1);
    const float sinT = std::sqrt(std::max(0.0f, 1.0f - wi.y * wi.y));
    if (sinT <= 1e-6f) return 0.0f;
    // Texel probability over its solid angle (2π/w)·(π/h)·sinθ.
    return texelProb_[size_t(y) * size_t(img.width) + size_t(x)] * float(img.width) * float(img.height) /
           (2.0f * kPi * kPi * sinT);
}

}  // namespace vct
