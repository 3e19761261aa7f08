#include "vct/render/ray_scene.h"

#include <algorithm>
#include <limits>

#include <embree3/rtcore.h>
#include <fmt/format.h>

#include "vct/core/check.h"

namespace vct {

struct RayScene::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    // Per Embree geometry: its mesh, and the mesh's triangle of each of its primitives (empty: the
    // same index). A mesh whose materials are partly alpha-masked is two geometries, the masked
    // triangles and the others, so that only hits on the masked ones call the alpha test (Crytek
    // Sponza is one mesh of 24 materials: its shadow rays, photons and primary rays all gain).
    struct Source {
        uint32_t mesh = UINT32_MAX;
        std::vector<uint32_t> triangles;
        uint32_t triangle(uint32_t prim) const { return triangles.empty() ? prim : triangles[prim]; }
    };
    std::vector<Source> sources;
    bool native16 = false;  // the CPU traces 16-ray packets as such (AVX-512)
    struct FilterData {
        const RayScene* owner;
        const Source* source;
    };
    std::vector<std::unique_ptr<FilterData>> filterData;
};

namespace {

void alphaFilter(const RTCFilterFunctionNArguments* args) {
    const auto* data = static_cast<const RayScene::Impl::FilterData*>(args->geometryUserPtr);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        const uint32_t triangle = data->source->triangle(RTCHitN_primID(args->hit, args->N, i));
        const float u = RTCHitN_u(args->hit, args->N, i);
        const float v = RTCHitN_v(args->hit, args->N, i);
        if (data->owner->isHole(data->source->mesh, triangle, u, v)) args->valid[i] = 0;
    }
}

// Whether triangle t of the mesh takes the alpha test (RayScene::isHole); a mesh without texture
// coordinates never does.
bool triangleHasAlphaMask(const Scene& scene, const Mesh& mesh, uint32_t t) {
    if (mesh.uvs.empty()) return false;
    const uint32_t m = mesh.materialIds[t];
    return m < scene.materials.size() && scene.materials[m].alphaMask;
}

}  // namespace

RayScene::RayScene(const Scene& scene) : scene_(scene), impl_(std::make_unique<Impl>()) {
    impl_->device = rtcNewDevice("threads=0");
    VCT_CHECK(impl_->device != nullptr);
    impl_->native16 = rtcGetDeviceProperty(impl_->device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) != 0;
    impl_->scene = rtcNewScene(impl_->device);
    rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
    world_.resize(scene.meshes.size());
    impl_->sources.reserve(2 * scene.meshes.size());  // at most two geometries per mesh
    for (uint32_t mi = 0; mi < scene.meshes.size(); ++mi) {
        const Mesh& mesh = scene.meshes[mi];
        WorldMesh& wm = world_[mi];
        wm.positions.resize(mesh.positions.size());
        for (size_t i = 0; i < mesh.positions.size(); ++i) {
            wm.positions[i] = vec3(mesh.worldFromObject * vec4(mesh.positions[i], 1.0f));
            bounds_.extend(wm.positions[i]);
        }
        if (!mesh.normals.empty()) {
            const mat3 normalFromObject = glm::transpose(glm::inverse(mat3(mesh.worldFromObject)));
            wm.normals.resize(mesh.normals.size());
            for (size_t i = 0; i < mesh.normals.size(); ++i) {
                const vec3 n = normalFromObject * mesh.normals[i];
                const float len = glm::length(n);
                wm.normals[i] = len > 0.0f ? n / len : vec3(0.0f, 1.0f, 0.0f);
            }
        }
        if (mesh.triangleCount() == 0) continue;

        std::vector<uint32_t> masked, opaque;
        for (uint32_t t = 0; t < mesh.triangleCount(); ++t)
            (triangleHasAlphaMask(scene, mesh, t) ? masked : opaque).push_back(t);
        // The mesh's vertices, in one buffer that its geometries share (an Embree vertex buffer is
        // read 16 bytes at a time: one float of padding).
        RTCBuffer vertices = rtcNewBuffer(impl_->device, (3 * wm.positions.size() + 1) * sizeof(float));
        auto* vb = static_cast<float*>(rtcGetBufferData(vertices));
        for (size_t i = 0; i < wm.positions.size(); ++i) {
            vb[3 * i] = wm.positions[i].x;
            vb[3 * i + 1] = wm.positions[i].y;
            vb[3 * i + 2] = wm.positions[i].z;
        }
        vb[3 * wm.positions.size()] = 0.0f;
        // One geometry of the triangles in `triangles` (empty: all), alpha-tested or not.
        auto attach = [&](std::vector<uint32_t> triangles, bool alphaTested) {
            const size_t count = triangles.empty() ? mesh.triangleCount() : triangles.size();
            RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
            rtcSetGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices, 0,
                                 3 * sizeof(float), wm.positions.size());
            auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
                    geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), count));
            if (triangles.empty())
                std::copy(mesh.indices.begin(), mesh.indices.end(), ib);
            else
                for (size_t k = 0; k < count; ++k)
                    std::copy_n(&mesh.indices[3 * size_t(triangles[k])], 3, ib + 3 * k);
            const unsigned id = rtcAttachGeometry(impl_->scene, geom);
            VCT_CHECK_LT(size_t(id), impl_->sources.capacity());
            if (impl_->sources.size() <= id) impl_->sources.resize(id + 1);
            impl_->sources[id] = Impl::Source{mi, std::move(triangles)};
            if (alphaTested) {
                // The filter data points into sources, which no later attach moves (reserved).
                impl_->filterData.push_back(
                        std::make_unique<Impl::FilterData>(Impl::FilterData{this, &impl_->sources[id]}));
                rtcSetGeometryUserData(geom, impl_->filterData.back().get());
                rtcSetGeometryIntersectFilterFunction(geom, alphaFilter);
                rtcSetGeometryOccludedFilterFunction(geom, alphaFilter);
            }
            rtcCommitGeometry(geom);
            rtcReleaseGeometry(geom);
        };
        if (masked.empty() || opaque.empty()) {
            attach({}, !masked.empty());
        } else {
            attach(std::move(opaque), false);
            attach(std::move(masked), true);
        }
        rtcReleaseBuffer(vertices);  // the geometries hold it
    }
    rtcCommitScene(impl_->scene);
}

RayScene::~RayScene() {
    if (impl_->scene) rtcReleaseScene(impl_->scene);
    if (impl_->device) rtcReleaseDevice(impl_->device);
}

bool RayScene::isHole(uint32_t mesh, uint32_t triangle, float u, float v) const {
    const Mesh& m = scene_.meshes[mesh];
    const Material& mat = scene_.materials[m.materialIds[triangle]];
    if (!mat.alphaMask) return false;
    float alpha = mat.alphaFactor;
    if (mat.alphaTexture >= 0 && !m.uvs.empty()) {
        const uint32_t* idx = &m.indices[3 * size_t(triangle)];
        const vec2 uv = (1.0f - u - v) * m.uvs[idx[0]] + u * m.uvs[idx[1]] + v * m.uvs[idx[2]];
        alpha *= scene_.textures[size_t(mat.alphaTexture)].sample(uv, 0.0f)[mat.alphaChannel];
    }
    return alpha < mat.alphaCutoff;
}

Hit RayScene::intersect(const Ray& ray) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh{};
    rh.ray.org_x = ray.origin.x;
    rh.ray.org_y = ray.origin.y;
    rh.ray.org_z = ray.origin.z;
    rh.ray.dir_x = ray.dir.x;
    rh.ray.dir_y = ray.dir.y;
    rh.ray.dir_z = ray.dir.z;
    rh.ray.tnear = ray.tMin;
    rh.ray.tfar = ray.tMax;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &context, &rh);
    Hit hit;
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
    hit.t = rh.ray.tfar;
    const Impl::Source& source = impl_->sources[rh.hit.geomID];
    hit.mesh = source.mesh;
    hit.triangle = source.triangle(rh.hit.primID);
    hit.u = rh.hit.u;
    hit.v = rh.hit.v;
    return hit;
}

namespace {

// An N-ray packet (RTCRay8, RTCRay16) of rays [0, count) (count ≤ N); the other lanes are invalid
// copies of ray 0.
template <int N, typename RayN>
void packRays(const Ray* rays, int count, int valid[N], RayN& r) {
    VCT_CHECK(count >= 0 && count <= N);
    for (int i = 0; i < N; ++i) {
        valid[i] = i < count ? -1 : 0;
        const Ray& ray = rays[i < count ? i : 0];
        r.org_x[i] = ray.origin.x;
        r.org_y[i] = ray.origin.y;
        r.org_z[i] = ray.origin.z;
        r.dir_x[i] = ray.dir.x;
        r.dir_y[i] = ray.dir.y;
        r.dir_z[i] = ray.dir.z;
        r.tnear[i] = ray.tMin;
        r.tfar[i] = ray.tMax;
        r.time[i] = 0.0f;
        r.mask[i] = 0xFFFFFFFFu;
        r.id[i] = unsigned(i);
        r.flags[i] = 0;
    }
}

// For packets of rays that start side by side and run nearly parallel.
RTCIntersectContext coherentContext() {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    return context;
}

// rtcIntersect8 or rtcIntersect16 (RTCRayHit8, RTCRayHit16) of rays [0, count): the hits, or
// (hits null) each ray's distance to its first hit or +∞ in `distances`.
template <int N, typename RayHitN, typename IntersectN>
void intersectN(RTCScene scene, const std::vector<RayScene::Impl::Source>& sources, IntersectN intersect,
                const Ray* rays, int count, Hit* hits, float* distances = nullptr) {
    if (count == 0) return;
    RTCIntersectContext context = coherentContext();
    alignas(64) int valid[N];
    alignas(64) RayHitN rh;
    packRays<N>(rays, count, valid, rh.ray);
    for (int i = 0; i < N; ++i) {
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    }
    intersect(valid, scene, &context, &rh);
    if (!hits) {
        for (int i = 0; i < count; ++i)
            distances[i] = rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID
                                   ? std::numeric_limits<float>::infinity()
                                   : rh.ray.tfar[i];
        return;
    }
    for (int i = 0; i < count; ++i) {
        Hit& hit = hits[i];
        hit = Hit{};
        if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
        hit.t = rh.ray.tfar[i];
        const RayScene::Impl::Source& source = sources[rh.hit.geomID[i]];
        hit.mesh = source.mesh;
        hit.triangle = source.triangle(rh.hit.primID[i]);
        hit.u = rh.hit.u[i];
        hit.v = rh.hit.v[i];
    }
}

}  // namespace

void RayScene::intersect8(const Ray* rays, int count, Hit* hits) const {
    intersectN<8, RTCRayHit8>(impl_->scene, impl_->sources, rtcIntersect8, rays, count, hits);
}

void RayScene::intersect16(const Ray* rays, int count, Hit* hits) const {
    if (!impl_->native16) {  // emulated 16-ray packets would be slower than two of 8
        intersect8(rays, std::min(count, 8), hits);
        intersect8(rays + 8, std::max(count - 8, 0), hits + 8);
        return;
    }
    intersectN<16, RTCRayHit16>(impl_->scene, impl_->sources, rtcIntersect16, rays, count, hits);
}

void RayScene::distance16(const Ray* rays, int count, float* distances) const {
    if (!impl_->native16) {
        intersectN<8, RTCRayHit8>(impl_->scene, impl_->sources, rtcIntersect8, rays, std::min(count, 8),
                                  nullptr, distances);
        intersectN<8, RTCRayHit8>(impl_->scene, impl_->sources, rtcIntersect8, rays + 8,
                                  std::max(count - 8, 0), nullptr, distances + 8);
        return;
    }
    intersectN<16, RTCRayHit16>(impl_->scene, impl_->sources, rtcIntersect16, rays, count, nullptr,
                                distances);
}

bool RayScene::occluded(const Ray& ray) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay r{};
    r.org_x = ray.origin.x;
    r.org_y = ray.origin.y;
    r.org_z = ray.origin.z;
    r.dir_x = ray.dir.x;
    r.dir_y = ray.dir.y;
    r.dir_z = ray.dir.z;
    r.tnear = ray.tMin;
    r.tfar = ray.tMax;
    r.mask = 0xFFFFFFFFu;
    rtcOccluded1(impl_->scene, &context, &r);
    return r.tfar < 0.0f;
}

namespace {

template <int N, typename RayN, typename OccludedN>
void occludedN(RTCScene scene, OccludedN occludedFn, const Ray* rays, int count, bool* occluded) {
    if (count == 0) return;
    RTCIntersectContext context = coherentContext();
    alignas(64) int valid[N];
    alignas(64) RayN r;
    packRays<N>(rays, count, valid, r);
    occludedFn(valid, scene, &context, &r);
    for (int i = 0; i < count; ++i) occluded[i] = r.tfar[i] < 0.0f;
}

}  // namespace

void RayScene::occluded8(const Ray* rays, int count, bool* occluded) const {
    occludedN<8, RTCRay8>(impl_->scene, rtcOccluded8, rays, count, occluded);
}

void RayScene::occluded16(const Ray* rays, int count, bool* occluded) const {
    if (!impl_->native16) {
        occluded8(rays, std::min(count, 8), occluded);
        occluded8(rays + 8, std::max(count - 8, 0), occluded + 8);
        return;
    }
    occludedN<16, RTCRay16>(impl_->scene, rtcOccluded16, rays, count, occluded);
}

}  // namespace vct
