// glTF 2.0 loader (.gltf / .glb through tinygltf): the default scene's node hierarchy, triangle
// primitives (lists, strips, fans), pbrMetallicRoughness materials with their textures, emissive
// (+ KHR_materials_emissive_strength), alpha MASK, normal maps, vertex colours, the first
// perspective camera, KHR_lights_punctual lights and the node animations (translation, rotation,
// scale) of the first animation. Every accessor is validated against its
// buffer before it is read, so a malformed file is an Error, never a crash. The scene is only
// modified once the whole file has been validated.
#include <stb/stb_image.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "vct/core/log.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

namespace tg = tinygltf;

// Deeper than any real asset; a longer chain is a generated bomb and would exhaust the stack.
constexpr int kMaxNodeDepth = 1000;
// A node may be instanced by several parents; a DAG that doubles at each level would otherwise
// produce 2^depth meshes.
constexpr size_t kMaxNodeInstances = size_t{1} << 20;
// Without a bufferView an accessor is all zeros; its count is then not bounded by any buffer.
constexpr size_t kMaxZeroAccessorCount = size_t{1} << 24;
// Animated meshes: their transform is resampled between the keyframes until interpolateAffine
// follows it within this fraction of the meshes' reach (the farthest corner of their box from the
// file's origin) at ¼, ½ and ¾ of every interval, down to intervals of kMinResampleStep.
constexpr double kResampleTolerance = 1e-4;
constexpr double kMinResampleStep = 1.0 / 240.0;  // s
// Keys added by that resampling in a file; beyond, meshes follow the keyframes alone.
constexpr size_t kMaxResampledKeys = size_t{1} << 20;
// All animation keys of a file (keyframes of instanced animated nodes multiply).
constexpr size_t kMaxAnimationKeys = size_t{1} << 21;  // 200 bytes each

const std::set<std::string> kSupportedExtensions = {"KHR_lights_punctual", "KHR_materials_emissive_strength"};

std::string componentTypeName(int componentType) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
            return "BYTE";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return "UNSIGNED_BYTE";
        case TINYGLTF_COMPONENT_TYPE_SHORT:
            return "SHORT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
            return "UNSIGNED_SHORT";
        case TINYGLTF_COMPONENT_TYPE_INT:
            return "INT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
            return "UNSIGNED_INT";
        case TINYGLTF_COMPONENT_TYPE_FLOAT:
            return "FLOAT";
        case TINYGLTF_COMPONENT_TYPE_DOUBLE:
            return "DOUBLE";
        default:
            return fmt::format("componentType {}", componentType);
    }
}

std::string typeName(int type) {
    switch (type) {
        case TINYGLTF_TYPE_SCALAR:
            return "SCALAR";
        case TINYGLTF_TYPE_VEC2:
            return "VEC2";
        case TINYGLTF_TYPE_VEC3:
            return "VEC3";
        case TINYGLTF_TYPE_VEC4:
            return "VEC4";
        case TINYGLTF_TYPE_MAT2:
            return "MAT2";
        case TINYGLTF_TYPE_MAT3:
            return "MAT3";
        case TINYGLTF_TYPE_MAT4:
            return "MAT4";
        default:
            return fmt::format("type {}", type);
    }
}

size_t componentSize(int componentType) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
            return 2;
        case TINYGLTF_COMPONENT_TYPE_INT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT:
            return 4;
        case TINYGLTF_COMPONENT_TYPE_DOUBLE:
            return 8;
        default:
            return 0;
    }
}

size_t componentCount(int type) {
    switch (type) {
        case TINYGLTF_TYPE_SCALAR:
            return 1;
        case TINYGLTF_TYPE_VEC2:
            return 2;
        case TINYGLTF_TYPE_VEC3:
            return 3;
        case TINYGLTF_TYPE_VEC4:
        case TINYGLTF_TYPE_MAT2:
            return 4;
        case TINYGLTF_TYPE_MAT3:
            return 9;
        case TINYGLTF_TYPE_MAT4:
            return 16;
        default:
            return 0;
    }
}

/// What an attribute accepts: the accessor types and the component encodings.
struct AccessorRule {
    enum class Components { Float, FloatOrNormalized, FloatOrAnyNormalized, UnsignedInt };
    const char* expected;  // for messages
    std::vector<int> types;
    Components components;

    bool accepts(const tg::Accessor& a) const {
        if (std::find(types.begin(), types.end(), a.type) == types.end()) return false;
        const int c = a.componentType;
        switch (components) {
            case Components::Float:
                return c == TINYGLTF_COMPONENT_TYPE_FLOAT;
            case Components::FloatOrNormalized:
                return c == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                       (a.normalized && (c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                         c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT));
            case Components::FloatOrAnyNormalized:
                return c == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                       (a.normalized &&
                        (c == TINYGLTF_COMPONENT_TYPE_BYTE || c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                         c == TINYGLTF_COMPONENT_TYPE_SHORT || c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT));
            case Components::UnsignedInt:
                return !a.normalized && (c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                         c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
                                         c == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
        }
        return false;
    }
};

const AccessorRule kPositionRule{"FLOAT VEC3", {TINYGLTF_TYPE_VEC3}, AccessorRule::Components::Float};
const AccessorRule kNormalRule{"FLOAT VEC3", {TINYGLTF_TYPE_VEC3}, AccessorRule::Components::Float};
const AccessorRule kUvRule{"FLOAT or normalized UNSIGNED_BYTE/UNSIGNED_SHORT VEC2",
                           {TINYGLTF_TYPE_VEC2},
                           AccessorRule::Components::FloatOrNormalized};
const AccessorRule kColorRule{"FLOAT or normalized UNSIGNED_BYTE/UNSIGNED_SHORT VEC3/VEC4",
                              {TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4},
                              AccessorRule::Components::FloatOrNormalized};
// Animations (glTF 2.0 §3.11): times, translations and scales are floats; rotations may also be
// normalized integers.
const AccessorRule kTimeRule{"FLOAT SCALAR", {TINYGLTF_TYPE_SCALAR}, AccessorRule::Components::Float};
const AccessorRule kTranslationScaleRule{"FLOAT VEC3", {TINYGLTF_TYPE_VEC3}, AccessorRule::Components::Float};
const AccessorRule kRotationRule{"FLOAT or normalized BYTE/UNSIGNED_BYTE/SHORT/UNSIGNED_SHORT VEC4",
                                 {TINYGLTF_TYPE_VEC4},
                                 AccessorRule::Components::FloatOrAnyNormalized};
const AccessorRule kIndexRule{"UNSIGNED_BYTE/UNSIGNED_SHORT/UNSIGNED_INT SCALAR",
                              {TINYGLTF_TYPE_SCALAR},
                              AccessorRule::Components::UnsignedInt};

// Only the encodings the rules above admit reach these; memcpy because glTF only guarantees
// alignment to the component size relative to the buffer, not to the host allocation.
float readFloatComponent(const uint8_t* p, int componentType, bool normalized) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            std::memcpy(&f, p, sizeof f);
            return f;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return normalized ? p[0] / 255.0f : float(p[0]);
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t v;
            std::memcpy(&v, p, sizeof v);
            return normalized ? v / 65535.0f : float(v);
        }
        default:
            VCT_CHECK(false);
            return 0.0f;
    }
}

// readFloatComponent plus the signed normalized encodings of rotations: f = max(c / (2^(n−1) − 1), −1).
float readAnimationComponent(const uint8_t* p, int componentType, bool normalized) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            int8_t v;
            std::memcpy(&v, p, sizeof v);
            return std::max(v / 127.0f, -1.0f);
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t v;
            std::memcpy(&v, p, sizeof v);
            return std::max(v / 32767.0f, -1.0f);
        }
        default:
            return readFloatComponent(p, componentType, normalized);
    }
}

uint32_t readIndexComponent(const uint8_t* p, int componentType, bool /*normalized*/) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return p[0];
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t v;
            std::memcpy(&v, p, sizeof v);
            return v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t v;
            std::memcpy(&v, p, sizeof v);
            return v;
        }
        default:
            VCT_CHECK(false);
            return 0;
    }
}

// ---- files --------------------------------------------------------------------------------------

// tinygltf opens a buffer or image file to learn whether it exists; a FIFO or device named by a
// uri would block that open or never end, so only regular files exist.
bool regularFileExists(const std::string& path, void* /*user*/) {
    std::error_code ec;
    return std::filesystem::is_regular_file(path, ec);
}

// ---- images -------------------------------------------------------------------------------------

// tinygltf's image callback. It only keeps the encoded bytes: images are decoded later, in
// parallel and only when a material uses them. It also replaces tinygltf's own loader, which
// fails the whole file on an image stb cannot decode.
bool keepEncodedImage(tg::Image* image, const int index, std::string* err, std::string* /*warn*/,
                      int /*reqWidth*/, int /*reqHeight*/, const unsigned char* bytes, int size, void* user) {
    // The model being filled: its buffers and bufferViews are parsed before the images.
    const auto& model = *static_cast<const tg::Model*>(user);
    if (image->bufferView >= 0) {
        // tinygltf hands over &buffer.data[view.byteOffset] and view.byteLength unchecked (it has
        // checked the indices): reject a view outside its buffer before its bytes are read.
        const tg::BufferView& view = model.bufferViews[size_t(image->bufferView)];
        const size_t bufferSize = model.buffers[size_t(view.buffer)].data.size();
        if (view.byteOffset > bufferSize || view.byteLength > bufferSize - view.byteOffset) {
            *err += fmt::format(
                    "image {}: bufferView {} (byteOffset {}, byteLength {}) exceeds buffer {} ({} bytes)",
                    index, image->bufferView, view.byteOffset, view.byteLength, view.buffer, bufferSize);
            return false;
        }
    }
    image->image.assign(bytes, bytes + std::max(size, 0));
    image->as_is = true;  // marks "the bytes reached us"; tinygltf skips the callback for missing files
    return true;
}

struct DecodedImage {
    int width = 0;
    int height = 0;
    int channels = 0;
    std::vector<uint8_t> pixels;
    std::string failure;  // why the image cannot be used; empty when decoded
};

DecodedImage decodeImage(const tg::Image& image) {
    DecodedImage out;
    if (!image.as_is) {
        out.failure = "file not found or unreadable";
        return out;
    }
    if (image.image.empty() || image.image.size() > size_t(std::numeric_limits<int>::max())) {
        out.failure = image.image.empty() ? "no data" : "too large";
        return out;
    }
    stbi_uc* pixels = stbi_load_from_memory(image.image.data(), int(image.image.size()), &out.width,
                                            &out.height, &out.channels, 0);
    if (pixels == nullptr) {
        const char* reason = stbi_failure_reason();
        out.failure = reason != nullptr ? printableReason(reason) : "cannot be decoded";
        return out;
    }
    if (out.width > 0 && out.height > 0 && out.channels >= 1 && out.channels <= 4)
        out.pixels.assign(pixels, pixels + size_t(out.width) * size_t(out.height) * size_t(out.channels));
    else
        out.failure = fmt::format("unsupported: {}x{}, {} channels", out.width, out.height, out.channels);
    stbi_image_free(pixels);
    return out;
}

// ---- transforms ---------------------------------------------------------------------------------

bool isFiniteMatrix(const mat4& m) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(m[c][r])) return false;
    return true;
}

/// The node's local transform: its matrix (column-major) or T·R·S.
mat4 localTransform(const tg::Node& node) {
    if (node.matrix.size() == 16) {
        mat4 m;
        for (int i = 0; i < 16; ++i) m[i / 4][i % 4] = float(node.matrix[size_t(i)]);
        return m;
    }
    mat4 t{1.0f}, r{1.0f}, s{1.0f};
    if (node.translation.size() == 3)
        t[3] = vec4(float(node.translation[0]), float(node.translation[1]), float(node.translation[2]), 1.0f);
    if (node.rotation.size() == 4) {
        // glTF quaternions are [x, y, z, w]; written out by hand so no GLM constructor-order
        // convention is involved. Normalized because exporters write slightly off-unit values.
        double x = node.rotation[0], y = node.rotation[1], z = node.rotation[2], w = node.rotation[3];
        const double norm = std::sqrt(x * x + y * y + z * z + w * w);
        if (norm > 0.0) {
            x /= norm, y /= norm, z /= norm, w /= norm;
            r[0] = vec4(float(1 - 2 * (y * y + z * z)), float(2 * (x * y + z * w)),
                        float(2 * (x * z - y * w)), 0);
            r[1] = vec4(float(2 * (x * y - z * w)), float(1 - 2 * (x * x + z * z)),
                        float(2 * (y * z + x * w)), 0);
            r[2] = vec4(float(2 * (x * z + y * w)), float(2 * (y * z - x * w)),
                        float(1 - 2 * (x * x + y * y)), 0);
        } else {
            r = mat4(std::numeric_limits<float>::quiet_NaN());  // reported as a non-finite transform
        }
    }
    if (node.scale.size() == 3) {
        s[0][0] = float(node.scale[0]);
        s[1][1] = float(node.scale[1]);
        s[2][2] = float(node.scale[2]);
    }
    return t * r * s;
}

// ---- animations ---------------------------------------------------------------------------------

enum class Interpolation { Linear, Step, CubicSpline };

/// One sampler as one channel reads it: keyframe times and values, `components` per value (3 for
/// translation and scale, 4 for a rotation x, y, z, w). CUBICSPLINE stores an in-tangent, the value
/// and an out-tangent per keyframe. LINEAR and STEP rotations are normalized when read.
struct KeyframeTrack {
    std::vector<float> times;  // finite, ≥ 0, strictly increasing
    std::vector<double> values;
    size_t components = 3;
    Interpolation interpolation = Interpolation::Linear;
    bool rotation = false;

    const double* value(size_t k) const {
        return values.data() + (interpolation == Interpolation::CubicSpline ? 3 * k + 1 : k) * components;
    }

    /// The channel at time t (glTF 2.0, appendix C), clamped to the end values outside the
    /// keyframes, a keyframe's value as is at its time. `fromLeft`: at a keyframe time, STEP's
    /// value of the segment that ends there (the limit from the left; the others are continuous).
    void evaluate(double t, bool fromLeft, double* out) const {
        const size_t n = times.size(), c = components;
        auto copy = [&](const double* v) {
            std::copy(v, v + c, out);
            if (rotation && interpolation == Interpolation::CubicSpline) normalizeRotation(out, v);
        };
        if (interpolation != Interpolation::Step) fromLeft = false;
        if (n == 1 || t <= double(times[0])) return copy(value(0));
        const double last = times[n - 1];
        if (t > last || (t == last && !fromLeft)) return copy(value(n - 1));
        // Segment k: times[k] ≤ t < times[k+1], or times[k] < t ≤ times[k+1] from the left.
        const auto it = fromLeft ? std::lower_bound(times.begin(), times.end(), t,
                                                    [](float a, double b) { return double(a) < b; })
                                 : std::upper_bound(times.begin(), times.end(), t,
                                                    [](double a, float b) { return a < double(b); });
        const size_t k = size_t(it - times.begin()) - 1;
        if (t == double(times[k])) return copy(value(k));
        const double t0 = times[k], td = double(times[k + 1]) - t0, u = (t - t0) / td;
        const double *v0 = value(k), *v1 = value(k + 1);
        switch (interpolation) {
            case Interpolation::Step:
                return copy(v0);
            case Interpolation::Linear:
                if (!rotation) {
                    for (size_t i = 0; i < c; ++i) out[i] = (1.0 - u) * v0[i] + u * v1[i];
                    return;
                }
                slerp(v0, v1, u, out);
                return;
            case Interpolation::CubicSpline: {
                const double* b0 = v0 + c;  // out-tangent of keyframe k
                const double* a1 = v1 - c;  // in-tangent of keyframe k + 1
                const double u2 = u * u, u3 = u2 * u;
                const double h00 = 2 * u3 - 3 * u2 + 1, h10 = td * (u3 - 2 * u2 + u), h01 = -2 * u3 + 3 * u2,
                             h11 = td * (u3 - u2);
                for (size_t i = 0; i < c; ++i) out[i] = h00 * v0[i] + h10 * b0[i] + h01 * v1[i] + h11 * a1[i];
                if (rotation) normalizeRotation(out, u < 0.5 ? v0 : v1);
                return;
            }
        }
    }

    // The spec's slerp: the shorter arc (v1 negated when v0·v1 < 0), a normalized lerp when the two
    // are (nearly) the same orientation.
    static void slerp(const double* v0, const double* v1, double u, double* out) {
        const double d = v0[0] * v1[0] + v0[1] * v1[1] + v0[2] * v1[2] + v0[3] * v1[3];
        const double s = d < 0.0 ? -1.0 : 1.0;
        const double cosine = std::min(std::abs(d), 1.0);
        const double angle = std::acos(cosine);
        const double sine = std::sin(angle);
        if (sine < 1e-9) {
            for (int i = 0; i < 4; ++i) out[i] = (1.0 - u) * v0[i] + s * u * v1[i];
            normalizeRotation(out, v0);
            return;
        }
        const double w0 = std::sin(angle * (1.0 - u)) / sine, w1 = s * std::sin(angle * u) / sine;
        for (int i = 0; i < 4; ++i) out[i] = w0 * v0[i] + w1 * v1[i];
    }

    // Unit length; a spline that passes through zero (exporters are told to avoid it) takes the
    // nearer keyframe's orientation.
    static void normalizeRotation(double* q, const double* fallback) {
        double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (!(norm > 1e-12)) {
            std::copy(fallback, fallback + 4, q);
            norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        }
        for (int i = 0; i < 4; ++i) q[i] /= norm;
    }
};

/// T·R·S in double precision; q = (x, y, z, w) of unit length.
glm::dmat4 trsMatrix(const double* t, const double* q, const double* s) {
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w), 0) * s[0];
    m[1] = glm::dvec4(2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w), 0) * s[1];
    m[2] = glm::dvec4(2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y), 0) * s[2];
    m[3] = glm::dvec4(t[0], t[1], t[2], 1);
    return m;
}

std::string stripTrailingNewlines(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    return s;
}

std::vector<std::string> splitLines(const std::string& text) {
    std::vector<std::string> lines;
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        if (end > start) lines.push_back(text.substr(start, end - start));
        start = end + 1;
    }
    return lines;
}

// ---- the loader ---------------------------------------------------------------------------------

class GltfLoader {
  public:
    GltfLoader(const std::string& path, Scene& scene, const MeshImport& import, TextureCache& textures)
        : path_(path),
          fileName_(std::filesystem::path(path).filename().string()),
          scene_(scene),
          import_(import),
          textures_(textures) {}

    Status load() {
        if (auto s = parse(); !s) return s;
        if (auto s = checkExtensions(); !s) return s;
        if (auto s = readAnimations(); !s) return s;
        materialBase_ = scene_.materials.size();
        defaultMaterial_ = materialBase_ + model_.materials.size();
        if (auto s = traverseScene(); !s) return s;
        size_t triangles = 0;
        for (const Mesh& mesh : meshes_) triangles += mesh.triangleCount();
        if (triangles == 0) return Error{path_ + ": no triangles"};
        if (auto s = convertMaterials(); !s) return s;
        if (auto s = convertLights(); !s) return s;
        commit();
        return Ok{};
    }

  private:
    /// A glTF texture reference resolved to an image, before any texture is created.
    struct ImageUse {
        int image = -1;
        bool srgb = true;
    };
    struct PendingMaterial {
        Material material;
        ImageUse albedo, metallicRoughness, emission, normal;
    };
    struct LightNode {
        int light;
        int node;
        mat4 world;
    };
    /// A node's animated properties in the played animation: indices into tracks_.
    struct NodeChannels {
        int translation = -1, rotation = -1, scale = -1;
        bool any() const { return translation >= 0 || rotation >= 0 || scale >= 0; }
    };
    /// The nodes of nodePath_ as one transform: the static ones above the first animated node
    /// multiplied out, and the object-space box of the meshes at its end.
    struct Chain {
        size_t firstAnimated = 0;
        glm::dmat4 prefix{1.0};
        std::vector<glm::dvec4> corners;
    };

    // -- parsing --

    Status parse() {
        std::error_code ec;
        const auto status = std::filesystem::status(path_, ec);
        if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
            return Error{path_ + ": not a regular file"};  // a FIFO or device would block or never end
        std::FILE* file = std::fopen(path_.c_str(), "rb");
        if (file == nullptr) return Error{path_ + ": cannot open file"};
        uint8_t header[20] = {};
        const size_t got = std::fread(header, 1, sizeof header, file);
        // By content, not extension: a .gltf that is really binary (or the reverse) still loads.
        const bool binary = got >= 4 && std::memcmp(header, "glTF", 4) == 0;
        Status layout = binary ? checkGlbLayout(file, header, got) : Status(Ok{});
        std::fclose(file);
        if (!layout) return layout;

        tg::TinyGLTF gltf;
        gltf.SetImageLoader(&keepEncodedImage, &model_);
        gltf.SetFsCallbacks(
                {&regularFileExists, &tg::ExpandFilePath, &tg::ReadWholeFile, &tg::WriteWholeFile, nullptr});
        std::string err, warnings;
        bool ok = false;
        try {
            ok = binary ? gltf.LoadBinaryFromFile(&model_, &err, &warnings, path_)
                        : gltf.LoadASCIIFromFile(&model_, &err, &warnings, path_);
        } catch (const std::exception& e) {
            // tinygltf parses with exceptions off, but its std containers can still throw.
            return Error{fmt::format("{}: {}", path_, e.what())};
        }
        if (!ok) {
            err = stripTrailingNewlines(err);
            // nlohmann's syntax errors quote the input ("last read: '…'"), which can be raw bytes;
            // its line and column say where.
            if (const size_t lastRead = err.find("; last read:"); lastRead != std::string::npos) {
                const size_t expected = err.find("; expected", lastRead);
                err = err.substr(0, lastRead) + (expected != std::string::npos ? err.substr(expected) : "");
            }
            if (err.empty()) err = "tinygltf cannot parse it";
            return Error{fmt::format("{}: {}", path_, err)};
        }
        forwardWarnings(warnings);
        return Ok{};
    }

    /// The GLB header and chunk headers, each field named: tinygltf says only "Invalid glTF
    /// binary." and lets the BIN chunk end up to 8 bytes past the GLB (it does not count the
    /// chunk's own header), which reads past the end of a truncated file.
    Status checkGlbLayout(std::FILE* file, const uint8_t* header, size_t got) const {
        const auto word = [](const uint8_t* p) {
            return uint64_t(p[0]) | uint64_t(p[1]) << 8 | uint64_t(p[2]) << 16 | uint64_t(p[3]) << 24;
        };
        if (std::fseek(file, 0, SEEK_END) != 0) return Error{path_ + ": cannot seek"};
        const long end = std::ftell(file);
        const uint64_t fileSize = end > 0 ? uint64_t(end) : 0;
        if (got < 20)
            return Error{
                    fmt::format("{}: GLB header: the file has {} bytes, fewer than the 20 of the header "
                                "and the JSON chunk header",
                                path_, fileSize)};
        const uint64_t version = word(header + 4), length = word(header + 8);
        const uint64_t jsonLength = word(header + 12), jsonType = word(header + 16);
        if (version != 2) return Error{fmt::format("{}: GLB header: version {}, expected 2", path_, version)};
        if (length > fileSize)
            return Error{fmt::format("{}: GLB header: length {} exceeds the file size {} (truncated?)", path_,
                                     length, fileSize)};
        if (jsonType != 0x4E4F534Au)
            return Error{fmt::format("{}: GLB chunk 0: type 0x{:08X}, expected JSON", path_, jsonType)};
        const uint64_t jsonEnd = 20 + jsonLength;
        if (jsonEnd > length)
            return Error{fmt::format("{}: GLB chunk 0 (JSON): length {} exceeds the GLB length {}", path_,
                                     jsonLength, length)};
        if (jsonEnd == length) return Ok{};  // no BIN chunk
        uint8_t chunk[8] = {};
        if (jsonEnd + 8 > length || std::fseek(file, long(jsonEnd), SEEK_SET) != 0 ||
            std::fread(chunk, 1, sizeof chunk, file) != sizeof chunk)
            return Error{fmt::format("{}: GLB chunk 1: its header at byte {} is cut off by the GLB length {}",
                                     path_, jsonEnd, length)};
        const uint64_t binLength = word(chunk);
        if (jsonEnd + 8 + binLength > length)
            return Error{fmt::format("{}: GLB chunk 1 (BIN): length {} at byte {} exceeds the GLB length {}",
                                     path_, binLength, jsonEnd, length)};
        return Ok{};
    }

    // tinygltf's lines about image files are dropped: each unreadable image is warned about
    // once, by index and uri, when a material uses it.
    void forwardWarnings(const std::string& warnings) {
        std::string kept;
        for (const std::string& line : splitLines(warnings)) {
            const bool aboutImage = line.find("for image[") != std::string::npos ||
                                    line.starts_with("File not found") ||
                                    line.starts_with("File read error") || line.starts_with("File is empty");
            if (aboutImage) continue;
            kept += (kept.empty() ? "" : "; ") + line;
        }
        if (!kept.empty()) warn(fmt::format("{}: {}", path_, kept));
    }

    Status checkExtensions() {
        for (const std::string& name : model_.extensionsRequired)
            if (!kSupportedExtensions.count(name))
                return Error{fmt::format("{}: required extension {} is not supported", path_, name)};
        std::string ignored;
        for (const std::string& name : model_.extensionsUsed)
            if (!kSupportedExtensions.count(name)) ignored += (ignored.empty() ? "" : ", ") + name;
        if (!ignored.empty()) warn(fmt::format("{}: extensions ignored: {}", path_, ignored));
        return Ok{};
    }

    // -- scene graph --

    Status traverseScene() {
        std::vector<int> roots;
        if (!model_.scenes.empty()) {
            const int sceneIndex =
                    model_.defaultScene >= 0 && size_t(model_.defaultScene) < model_.scenes.size()
                            ? model_.defaultScene
                            : 0;
            roots = model_.scenes[size_t(sceneIndex)].nodes;
        } else {
            // No scenes: every node that is nobody's child is a root.
            std::vector<char> isChild(model_.nodes.size(), 0);
            for (const tg::Node& node : model_.nodes)
                for (int child : node.children)
                    if (child >= 0 && size_t(child) < model_.nodes.size()) isChild[size_t(child)] = 1;
            for (size_t i = 0; i < model_.nodes.size(); ++i)
                if (!isChild[i]) roots.push_back(int(i));
        }
        onPath_.assign(model_.nodes.size(), 0);
        for (int root : roots) {
            if (root < 0 || size_t(root) >= model_.nodes.size())
                return Error{fmt::format("{}: scene node {} does not exist", path_, root)};
            if (auto s = visitNode(root, import_.worldFromFile, 0); !s) return s;
        }
        if (skippedLinesOrPoints_) warn(fmt::format("{}: POINTS/LINES primitives are skipped", path_));
        if (ignoredSkins_)
            warn(fmt::format("{}: skins are ignored; skinned meshes are drawn in their node pose", path_));
        if (posedLightsOrCamera_)
            warn(
                    fmt::format("{}: cameras and lights under animated nodes are not animated; they keep "
                                "their pose at t = 0",
                                path_));
        if (resampledKeys_ >= kMaxResampledKeys)
            warn(fmt::format("{}: animations resampled to {} keys; the rest follow the keyframes only", path_,
                             kMaxResampledKeys));
        return Ok{};
    }

    Status visitNode(int index, const mat4& parentWorld, int depth) {
        if (depth > kMaxNodeDepth)
            return Error{
                    fmt::format("{}: node {}: hierarchy deeper than {} levels", path_, index, kMaxNodeDepth)};
        if (onPath_[size_t(index)])
            return Error{fmt::format("{}: node {} is its own ancestor (cycle in the node hierarchy)", path_,
                                     index)};
        if (++nodeInstances_ > kMaxNodeInstances)
            return Error{
                    fmt::format("{}: node {}: more than {} node instances (nodes shared by too many parents)",
                                path_, index, kMaxNodeInstances)};
        const tg::Node& node = model_.nodes[size_t(index)];
        const mat4 world = parentWorld * localTransform(node);
        if (!isFiniteMatrix(world))
            return Error{fmt::format("{}: node {}: transform is not finite", path_, index)};
        nodePath_.push_back(index);
        const bool animated = isAnimated(index);
        animatedOnPath_ += animated ? 1 : 0;
        // Cameras and lights are not animated: under an animated node, their pose at t = 0.
        const auto posed = [&] {
            if (animatedOnPath_ == 0) return world;
            posedLightsOrCamera_ = true;
            glm::dmat4 w(1.0);
            for (int n : nodePath_) w = w * localAt(n, 0.0, false);
            return import_.worldFromFile * mat4(w);
        };

        if (node.mesh >= 0) {
            if (size_t(node.mesh) >= model_.meshes.size())
                return Error{fmt::format("{}: node {}: mesh {} does not exist", path_, index, node.mesh)};
            if (node.skin >= 0) ignoredSkins_ = true;
            if (auto s = instanceMesh(index, node.mesh, world); !s) return s;
        }
        if (node.camera >= 0 && !cameraNode_) {
            if (size_t(node.camera) >= model_.cameras.size())
                return Error{fmt::format("{}: node {}: camera {} does not exist", path_, index, node.camera)};
            if (model_.cameras[size_t(node.camera)].type == "perspective") cameraNode_ = {index, posed()};
        }
        if (auto it = node.extensions.find("KHR_lights_punctual"); it != node.extensions.end()) {
            const tg::Value& ext = it->second;
            if (!ext.IsObject() || !ext.Has("light") || !ext.Get("light").IsNumber())
                return Error{
                        fmt::format("{}: node {}: KHR_lights_punctual without a light index", path_, index)};
            // Range-checked as a double: casting an absurd value to int would be undefined.
            const double light = ext.Get("light").GetNumberAsDouble();
            if (!(light >= 0.0 && light < double(model_.lights.size())))
                return Error{fmt::format("{}: node {}: light {} does not exist", path_, index, light)};
            lightNodes_.push_back({int(light), index, posed()});
        }

        onPath_[size_t(index)] = 1;
        for (int child : node.children) {
            if (child < 0 || size_t(child) >= model_.nodes.size())
                return Error{fmt::format("{}: node {}: child node {} does not exist", path_, index, child)};
            if (auto s = visitNode(child, world, depth + 1); !s) return s;
        }
        onPath_[size_t(index)] = 0;
        nodePath_.pop_back();
        animatedOnPath_ -= animated ? 1 : 0;
        return Ok{};
    }

    Status instanceMesh(int nodeIndex, int meshIndex, const mat4& world) {
        const tg::Mesh& gltfMesh = model_.meshes[size_t(meshIndex)];
        const tg::Node& node = model_.nodes[size_t(nodeIndex)];
        const std::string meshName =
                gltfMesh.name.empty() ? fmt::format("mesh {}", meshIndex) : gltfMesh.name;
        const std::string nodeName = node.name.empty() ? fmt::format("node {}", nodeIndex) : node.name;
        const size_t first = meshes_.size();
        for (size_t p = 0; p < gltfMesh.primitives.size(); ++p) {
            const auto key = std::make_pair(meshIndex, int(p));
            auto it = primitives_.find(key);
            if (it == primitives_.end()) {
                std::optional<Mesh> converted;
                if (auto s = convertPrimitive(meshIndex, int(p), converted); !s) return s;
                it = primitives_.emplace(key, std::move(converted)).first;
            }
            if (!it->second) continue;  // skipped (points, lines, no positions)
            Mesh& mesh = meshes_.emplace_back(*it->second);
            mesh.name = fmt::format("{}:{}/{}", fileName_, meshName, nodeName);
            if (gltfMesh.primitives.size() > 1) mesh.name += fmt::format(" primitive {}", p);
            mesh.worldFromObject = world;
            mesh.dynamic = import_.dynamic;
        }
        if (animatedOnPath_ == 0 || meshes_.size() == first) return Ok{};

        // Under an animated node: dynamic, the file's transform in the animation's keys, the
        // import's own transform in the placement (a scene file replaces it by its translate,
        // rotate_deg and scale, which worldFromFile is).
        Bounds box;
        for (size_t m = first; m < meshes_.size(); ++m)
            for (const vec3 p : meshes_[m].positions) box.extend(p);
        auto animation = animateChain(nodeIndex, box);
        if (!animation) return animation.error();
        for (size_t m = first; m < meshes_.size(); ++m) {
            Mesh& mesh = meshes_[m];
            mesh.placement = Placement{};
            mesh.placement.fileFromObject = import_.worldFromFile;
            mesh.animation = *animation;
            mesh.dynamic = true;
            mesh.worldFromObject = animatedWorldFromObject(mesh.placement, **animation, 0.0f);
        }
        return Ok{};
    }

    // -- animations --

    /// The node animations of animation 0 (the others are ignored, with a warning): each
    /// translation, rotation or scale channel validated and read into tracks_.
    Status readAnimations() {
        if (model_.animations.empty()) return Ok{};
        const tg::Animation& animation = model_.animations[0];
        if (model_.animations.size() > 1)
            warn(fmt::format("{}: {} animations; only animation 0{} is played, the other {} are ignored",
                             path_, model_.animations.size(),
                             animation.name.empty() ? "" : fmt::format(" '{}'", animation.name),
                             model_.animations.size() - 1));
        nodeChannels_.assign(model_.nodes.size(), NodeChannels{});
        bool weights = false, untargeted = false;
        std::set<std::string> otherPaths;
        for (size_t c = 0; c < animation.channels.size(); ++c) {
            const tg::AnimationChannel& channel = animation.channels[c];
            const std::string where = fmt::format("animation 0 channel {}", c);
            const std::string& target = channel.target_path;
            if (target == "weights") {
                weights = true;
                continue;
            }
            if (channel.target_node < 0 && target.empty()) {
                untargeted = true;
                continue;
            }
            int NodeChannels::*slot = target == "translation" ? &NodeChannels::translation
                                      : target == "rotation"  ? &NodeChannels::rotation
                                      : target == "scale"     ? &NodeChannels::scale
                                                              : nullptr;
            if (slot == nullptr) {
                otherPaths.insert(target);
                continue;
            }
            if (channel.target_node < 0 || size_t(channel.target_node) >= model_.nodes.size())
                return Error{fmt::format("{}: {}: target node {} does not exist", path_, where,
                                         channel.target_node)};
            if (model_.nodes[size_t(channel.target_node)].matrix.size() == 16)
                return Error{
                        fmt::format("{}: {}: target node {} has a matrix; an animated node must have "
                                    "translation, rotation and scale instead",
                                    path_, where, channel.target_node)};
            if (channel.sampler < 0 || size_t(channel.sampler) >= animation.samplers.size())
                return Error{fmt::format("{}: {}: sampler {} does not exist", path_, where, channel.sampler)};
            int& track = nodeChannels_[size_t(channel.target_node)].*slot;
            if (track >= 0)
                return Error{fmt::format("{}: {}: the {} of node {} is animated by an earlier channel too",
                                         path_, where, target, channel.target_node)};
            KeyframeTrack read;
            if (auto s = readTrack(animation, channel.sampler, target, read); !s) return s;
            track = int(tracks_.size());
            tracks_.push_back(std::move(read));
        }
        if (weights)
            warn(fmt::format(
                    "{}: morph target weights animations are ignored (morph targets are not supported)",
                    path_));
        if (untargeted) warn(fmt::format("{}: animation channels without a target node are ignored", path_));
        if (!otherPaths.empty()) {
            std::string list;
            for (const std::string& p : otherPaths) list += (list.empty() ? "'" : ", '") + p + "'";
            warn(fmt::format("{}: animation channels of path {} are ignored", path_, list));
        }
        if (tracks_.empty()) nodeChannels_.clear();
        return Ok{};
    }

    /// Sampler `samplerIndex` of `animation` as a channel of `target` (translation, rotation,
    /// scale) reads it: times finite, ≥ 0 and strictly increasing; one value per time (three, with
    /// the tangents, for CUBICSPLINE), finite; rotations of non-zero length.
    Status readTrack(const tg::Animation& animation, int samplerIndex, const std::string& target,
                     KeyframeTrack& track) const {
        const tg::AnimationSampler& sampler = animation.samplers[size_t(samplerIndex)];
        const std::string place = fmt::format("animation 0 sampler {}", samplerIndex);
        if (sampler.interpolation == "LINEAR")
            track.interpolation = Interpolation::Linear;
        else if (sampler.interpolation == "STEP")
            track.interpolation = Interpolation::Step;
        else if (sampler.interpolation == "CUBICSPLINE")
            track.interpolation = Interpolation::CubicSpline;
        else
            return Error{
                    fmt::format("{}: {}: unknown interpolation '{}'", path_, place, sampler.interpolation)};
        const bool cubic = track.interpolation == Interpolation::CubicSpline;

        size_t components = 0;
        const std::string inputUse = "input of " + place;
        if (auto s = readFloats(sampler.input, inputUse, kTimeRule, track.times, components); !s) return s;
        const std::vector<float>& times = track.times;
        if (times.empty())
            return Error{fmt::format("{}: accessor {} ({}): no keyframes", path_, sampler.input, inputUse)};
        for (size_t k = 0; k < times.size(); ++k) {
            if (!std::isfinite(times[k]))
                return Error{fmt::format("{}: accessor {} ({}): time {} is not finite", path_, sampler.input,
                                         inputUse, k)};
            if (k == 0 && times[0] < 0.0f)
                return Error{fmt::format("{}: accessor {} ({}): time 0 is {} s, before 0", path_,
                                         sampler.input, inputUse, times[0])};
            if (k > 0 && !(times[k] > times[k - 1]))
                return Error{
                        fmt::format("{}: accessor {} ({}): time {} ({} s) is not greater than time {} ({} s)",
                                    path_, sampler.input, inputUse, k, times[k], k - 1, times[k - 1])};
        }

        track.rotation = target == "rotation";
        const std::string outputUse = fmt::format("output of {} ({})", place, target);
        std::vector<float> values;
        if (auto s = readAccessor(sampler.output, outputUse,
                                  track.rotation ? kRotationRule : kTranslationScaleRule,
                                  &readAnimationComponent, values, components);
            !s)
            return s;
        track.components = components;
        const size_t count = values.size() / components;
        const size_t expected = times.size() * (cubic ? 3 : 1);
        if (count != expected)
            return Error{fmt::format(
                    "{}: accessor {} ({}): count {} does not match the {} keyframes of accessor "
                    "{}{}",
                    path_, sampler.output, outputUse, count, times.size(), sampler.input,
                    cubic ? " (3 values each: in-tangent, value, out-tangent for CUBICSPLINE)" : "")};
        for (size_t i = 0; i < values.size(); ++i)
            if (!std::isfinite(values[i]))
                return Error{fmt::format("{}: accessor {} ({}): element {} is not finite", path_,
                                         sampler.output, outputUse, i / components)};
        track.values.assign(values.begin(), values.end());
        if (track.rotation) {
            for (size_t k = 0; k < times.size(); ++k) {
                double* q = track.values.data() + (cubic ? 3 * k + 1 : k) * 4;
                const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
                if (!(norm > 0.0))
                    return Error{
                            fmt::format("{}: accessor {} ({}): keyframe {}: the rotation quaternion has "
                                        "zero length",
                                        path_, sampler.output, outputUse, k)};
                // A spline's values are its control points, normalized only after interpolating.
                if (!cubic)
                    for (int i = 0; i < 4; ++i) q[i] /= norm;
            }
        }
        return Ok{};
    }

    bool isAnimated(int node) const { return !nodeChannels_.empty() && nodeChannels_[size_t(node)].any(); }

    /// The node's local transform at time t (its own translation, rotation and scale where a
    /// property is not animated); `fromLeft`: see KeyframeTrack::evaluate.
    glm::dmat4 localAt(int index, double t, bool fromLeft) const {
        const tg::Node& node = model_.nodes[size_t(index)];
        if (!isAnimated(index)) return glm::dmat4(localTransform(node));
        const NodeChannels& channels = nodeChannels_[size_t(index)];
        double translation[3] = {0, 0, 0}, rotation[4] = {0, 0, 0, 1}, scale[3] = {1, 1, 1};
        if (node.translation.size() == 3)
            std::copy(node.translation.begin(), node.translation.end(), translation);
        if (node.scale.size() == 3) std::copy(node.scale.begin(), node.scale.end(), scale);
        if (node.rotation.size() == 4) {
            std::copy(node.rotation.begin(), node.rotation.end(), rotation);
            KeyframeTrack::normalizeRotation(rotation, rotation);
        }
        if (channels.translation >= 0)
            tracks_[size_t(channels.translation)].evaluate(t, fromLeft, translation);
        if (channels.rotation >= 0) tracks_[size_t(channels.rotation)].evaluate(t, fromLeft, rotation);
        if (channels.scale >= 0) tracks_[size_t(channels.scale)].evaluate(t, fromLeft, scale);
        return trsMatrix(translation, rotation, scale);
    }

    /// nodePath_'s transform in the file at time t.
    glm::dmat4 chainWorld(const Chain& chain, double t, bool fromLeft = false) const {
        glm::dmat4 w = chain.prefix;
        for (size_t i = chain.firstAnimated; i < nodePath_.size(); ++i)
            w = w * localAt(nodePath_[i], t, fromLeft);
        return w;
    }

    /// Whether interpolateAffine from ma (at a) to mb (at b) strays from the exact transform by
    /// more than the tolerance at ¼, ½ or ¾ of the interval. The error of an affine map is
    /// largest at a corner of the box, so the corners bound it for every vertex.
    bool strays(const Chain& chain, float a, const mat4& ma, float b, const mat4& mb) const {
        for (const float f : {0.25f, 0.5f, 0.75f}) {
            const glm::dmat4 exact = chainWorld(chain, double(a) + double(f) * (double(b) - double(a)));
            const glm::dmat4 approx(interpolateAffine(ma, mb, f));
            double error = 0.0, reach = 0.0;
            for (const glm::dvec4& c : chain.corners) {
                const glm::dvec4 e = exact * c;
                error = std::max(error, glm::length(glm::dvec3(approx * c - e)));
                reach = std::max(reach, glm::length(glm::dvec3(e)));
            }
            if (error > kResampleTolerance * std::max(reach, 1e-6)) return true;
        }
        return false;
    }

    /// Keys strictly inside (a, b), in order, where the interpolation strays (bisection).
    void resample(const Chain& chain, float a, const mat4& ma, float b, const mat4& mb, int depth,
                  std::vector<AnimationKey>& keys) {
        if (depth >= 48 || resampledKeys_ >= kMaxResampledKeys) return;
        if (!(double(b) - double(a) > kMinResampleStep)) return;
        const float mid = a + 0.5f * (b - a);
        if (!(mid > a && mid < b) || !strays(chain, a, ma, b, mb)) return;
        const mat4 mm(chainWorld(chain, mid));
        resample(chain, a, ma, mid, mm, depth + 1, keys);
        keys.push_back({.t = mid, .matrix = mm});
        ++resampledKeys_;
        resample(chain, mid, mm, b, mb, depth + 1, keys);
    }

    /// The animation of the meshes at the end of nodePath_ (`box`: their object-space bounds): the
    /// file's transform of the chain of nodes, exact at every keyframe time of its channels and
    /// resampled between them. A STEP jump at a keyframe time t gets a key at the float just
    /// before t holding the old value.
    Result<std::shared_ptr<const Animation>> animateChain(int nodeIndex, const Bounds& box) {
        Chain chain;
        while (!isAnimated(nodePath_[chain.firstAnimated])) {
            chain.prefix = chain.prefix *
                           glm::dmat4(localTransform(model_.nodes[size_t(nodePath_[chain.firstAnimated])]));
            ++chain.firstAnimated;
        }
        for (int c = 0; c < 8; ++c)
            chain.corners.emplace_back((c & 1) ? box.max.x : box.min.x, (c & 2) ? box.max.y : box.min.y,
                                       (c & 4) ? box.max.z : box.min.z, 1.0);
        std::vector<float> times;
        for (size_t i = chain.firstAnimated; i < nodePath_.size(); ++i) {
            if (!isAnimated(nodePath_[i])) continue;
            const NodeChannels& ch = nodeChannels_[size_t(nodePath_[i])];
            for (const int track : {ch.translation, ch.rotation, ch.scale})
                if (track >= 0)
                    times.insert(times.end(), tracks_[size_t(track)].times.begin(),
                                 tracks_[size_t(track)].times.end());
        }
        std::sort(times.begin(), times.end());
        times.erase(std::unique(times.begin(), times.end()), times.end());
        if (times.size() > kMaxAnimationKeys - animationKeys_)
            return Error{
                    fmt::format("{}: node {}: more than {} animation keys in all (animated nodes instanced "
                                "too often?)",
                                path_, nodeIndex, kMaxAnimationKeys)};

        auto animation = std::make_shared<Animation>();
        std::vector<AnimationKey>& keys = animation->keys;
        mat4 previous(chainWorld(chain, times[0]));
        keys.push_back({.t = times[0], .matrix = previous});
        for (size_t i = 1; i < times.size(); ++i) {
            const float a = times[i - 1], b = times[i];
            const mat4 atB(chainWorld(chain, b));
            if (mat4(chainWorld(chain, b, true)) != atB) {
                const float before = std::nextafter(b, a);
                if (before > a) {
                    const mat4 held(chainWorld(chain, before));
                    resample(chain, a, previous, before, held, 0, keys);
                    keys.push_back({.t = before, .matrix = held});
                }
            } else {
                resample(chain, a, previous, b, atB, 0, keys);
            }
            keys.push_back({.t = b, .matrix = atB});
            previous = atB;
        }
        for (const AnimationKey& key : keys)
            if (!isFiniteMatrix(*key.matrix))
                return Error{fmt::format("{}: node {}: the animated transform is not finite at t = {} s",
                                         path_, nodeIndex, key.t)};
        animationKeys_ += keys.size();
        if (animationKeys_ > kMaxAnimationKeys)
            return Error{
                    fmt::format("{}: node {}: more than {} animation keys in all (animated nodes instanced "
                                "too often?)",
                                path_, nodeIndex, kMaxAnimationKeys)};
        return std::shared_ptr<const Animation>(std::move(animation));
    }

    // -- accessors --

    /// Checks that `count` elements of `elemSize` bytes, `stride` apart from `offset` in
    /// bufferView `viewIndex`, lie inside the view and the view inside its buffer.
    Result<const uint8_t*> viewBytes(int viewIndex, size_t offset, size_t stride, size_t count,
                                     size_t elemSize, const std::string& where) const {
        if (viewIndex < 0 || size_t(viewIndex) >= model_.bufferViews.size())
            return Error{fmt::format("{}: {}: bufferView {} does not exist", path_, where, viewIndex)};
        const tg::BufferView& view = model_.bufferViews[size_t(viewIndex)];
        if (view.buffer < 0 || size_t(view.buffer) >= model_.buffers.size())
            return Error{fmt::format("{}: {}: bufferView {}: buffer {} does not exist", path_, where,
                                     viewIndex, view.buffer)};
        const size_t bufferSize = model_.buffers[size_t(view.buffer)].data.size();
        if (view.byteOffset > bufferSize || view.byteLength > bufferSize - view.byteOffset)
            return Error{fmt::format(
                    "{}: {}: bufferView {} (byteOffset {} + byteLength {}) exceeds buffer {} ({} bytes)",
                    path_, where, viewIndex, view.byteOffset, view.byteLength, view.buffer, bufferSize)};
        const uint8_t* base = model_.buffers[size_t(view.buffer)].data.data() + view.byteOffset;
        if (count == 0) return base;
        // byteOffset + stride·(count−1) + elemSize ≤ byteLength, written so that nothing overflows.
        const size_t length = view.byteLength;
        if (offset > length || elemSize > length - offset ||
            (count - 1) > (length - offset - elemSize) / stride)
            return Error{fmt::format(
                    "{}: {}: byteOffset {} + stride {} * (count {} - 1) + element size {} exceeds "
                    "bufferView {} ({} bytes)",
                    path_, where, offset, stride, count, elemSize, viewIndex, length)};
        return base + offset;
    }

    /// Reads accessor `index` (validated against `rule`) into out: count × components values.
    template <typename T, typename Convert>
    Status readAccessor(int index, const std::string& use, const AccessorRule& rule, Convert convert,
                        std::vector<T>& out, size_t& components) const {
        if (index < 0 || size_t(index) >= model_.accessors.size())
            return Error{fmt::format("{}: accessor {} ({}) does not exist", path_, index, use)};
        const tg::Accessor& a = model_.accessors[size_t(index)];
        const std::string where = fmt::format("accessor {} ({})", index, use);
        if (!rule.accepts(a))
            return Error{fmt::format("{}: {}: expected {}, got {}{} {}", path_, where, rule.expected,
                                     a.normalized ? "normalized " : "", componentTypeName(a.componentType),
                                     typeName(a.type))};
        components = componentCount(a.type);
        const size_t compSize = componentSize(a.componentType);
        const size_t elemSize = compSize * components;
        const uint8_t* src = nullptr;
        size_t stride = elemSize;
        if (a.bufferView >= 0) {
            if (size_t(a.bufferView) < model_.bufferViews.size()) {
                const size_t byteStride = model_.bufferViews[size_t(a.bufferView)].byteStride;
                if (byteStride != 0) {
                    if (byteStride < elemSize || byteStride % compSize != 0)
                        return Error{fmt::format(
                                "{}: {}: byteStride {} of bufferView {} does not fit elements of {} "
                                "bytes",
                                path_, where, byteStride, a.bufferView, elemSize)};
                    stride = byteStride;
                }
            }
            auto bytes = viewBytes(a.bufferView, a.byteOffset, stride, a.count, elemSize, where);
            if (!bytes) return bytes.error();
            src = *bytes;
        } else if (a.count > kMaxZeroAccessorCount) {
            return Error{fmt::format("{}: {}: count {} without a bufferView", path_, where, a.count)};
        }

        out.assign(a.count * components, T{});
        if constexpr (std::is_same_v<T, float>) {
            // The common case, tightly packed floats, in one copy.
            if (src != nullptr && a.count > 0 && a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT &&
                stride == elemSize) {
                std::memcpy(out.data(), src, a.count * elemSize);
                src = nullptr;
            }
        }
        if (src != nullptr)
            for (size_t i = 0; i < a.count; ++i)
                for (size_t c = 0; c < components; ++c)
                    out[i * components + c] =
                            convert(src + i * stride + c * compSize, a.componentType, a.normalized);

        if (a.sparse.isSparse) {
            // Sparse substitution: `count` (index, value) pairs replace elements of the base.
            const size_t count = a.sparse.count > 0 ? size_t(a.sparse.count) : 0;
            const int indexType = a.sparse.indices.componentType;
            const size_t indexSize = componentSize(indexType);
            if (a.sparse.count < 0 || count > a.count || a.sparse.indices.byteOffset < 0 ||
                a.sparse.values.byteOffset < 0 ||
                (indexType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                 indexType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                 indexType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
                return Error{
                        fmt::format("{}: {}: invalid sparse count, offsets or index type", path_, where)};
            auto indices = viewBytes(a.sparse.indices.bufferView, size_t(a.sparse.indices.byteOffset),
                                     indexSize, count, indexSize, where + " sparse indices");
            if (!indices) return indices.error();
            auto values = viewBytes(a.sparse.values.bufferView, size_t(a.sparse.values.byteOffset), elemSize,
                                    count, elemSize, where + " sparse values");
            if (!values) return values.error();
            for (size_t k = 0; k < count; ++k) {
                const uint32_t target = readIndexComponent(*indices + k * indexSize, indexType, false);
                if (target >= a.count)
                    return Error{fmt::format("{}: {}: sparse index {} out of range (count {})", path_, where,
                                             target, a.count)};
                for (size_t c = 0; c < components; ++c)
                    out[target * components + c] =
                            convert(*values + k * elemSize + c * compSize, a.componentType, a.normalized);
            }
        }
        return Ok{};
    }

    Status readFloats(int index, const std::string& use, const AccessorRule& rule, std::vector<float>& out,
                      size_t& components) const {
        return readAccessor(index, use, rule, &readFloatComponent, out, components);
    }

    // -- primitives --

    Status convertPrimitive(int meshIndex, int primIndex, std::optional<Mesh>& result) {
        const tg::Primitive& prim = model_.meshes[size_t(meshIndex)].primitives[size_t(primIndex)];
        const std::string place = fmt::format("mesh {} primitive {}", meshIndex, primIndex);
        const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
        if (mode == TINYGLTF_MODE_POINTS || mode == TINYGLTF_MODE_LINE || mode == TINYGLTF_MODE_LINE_LOOP ||
            mode == TINYGLTF_MODE_LINE_STRIP) {
            skippedLinesOrPoints_ = true;
            return Ok{};
        }
        if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
            mode != TINYGLTF_MODE_TRIANGLE_FAN)
            return Error{fmt::format("{}: {}: unknown mode {}", path_, place, mode)};

        auto attribute = [&](const char* name) {
            auto it = prim.attributes.find(name);
            return it == prim.attributes.end() ? -1 : it->second;
        };
        const int positionAccessor = attribute("POSITION");
        if (positionAccessor < 0) {
            // The spec lets a client skip such a primitive (it may be filled by an extension).
            warn(fmt::format("{}: {} has no POSITION; skipped", path_, place));
            return Ok{};
        }

        Mesh mesh;
        std::vector<float> values;
        size_t components = 0;
        if (auto s = readFloats(positionAccessor, "POSITION of " + place, kPositionRule, values, components);
            !s)
            return s;
        const size_t vertexCount = values.size() / 3;
        if (vertexCount > std::numeric_limits<uint32_t>::max())
            return Error{
                    fmt::format("{}: {}: {} vertices do not fit 32-bit indices", path_, place, vertexCount)};
        mesh.positions.resize(vertexCount);
        for (size_t v = 0; v < vertexCount; ++v) {
            mesh.positions[v] = vec3(values[3 * v], values[3 * v + 1], values[3 * v + 2]);
            if (!isFinite(mesh.positions[v]))
                return Error{fmt::format("{}: {} (accessor {}): vertex {} position is not finite", path_,
                                         place, positionAccessor, v)};
        }

        // Optional attributes: same count as POSITION, finite.
        auto optional = [&](const char* name, const AccessorRule& rule, auto store) -> Status {
            const int accessor = attribute(name);
            if (accessor < 0) return Ok{};
            const std::string use = fmt::format("{} of {}", name, place);
            if (auto s = readFloats(accessor, use, rule, values, components); !s) return s;
            if (values.size() / components != vertexCount)
                return Error{fmt::format("{}: accessor {} ({}): count {} differs from POSITION count {}",
                                         path_, accessor, use, values.size() / components, vertexCount)};
            for (size_t i = 0; i < values.size(); ++i)
                if (!std::isfinite(values[i]))
                    return Error{fmt::format("{}: accessor {} ({}): vertex {} is not finite", path_, accessor,
                                             use, i / components)};
            store(components);
            return Ok{};
        };
        if (auto s = optional("NORMAL", kNormalRule,
                              [&](size_t) {
                                  mesh.normals.resize(vertexCount);
                                  for (size_t v = 0; v < vertexCount; ++v)
                                      mesh.normals[v] =
                                              vec3(values[3 * v], values[3 * v + 1], values[3 * v + 2]);
                              });
            !s)
            return s;
        if (auto s = optional("TEXCOORD_0", kUvRule,
                              [&](size_t) {
                                  mesh.uvs.resize(vertexCount);
                                  for (size_t v = 0; v < vertexCount; ++v)
                                      mesh.uvs[v] = vec2(values[2 * v], values[2 * v + 1]);
                              });
            !s)
            return s;
        if (auto s = optional("COLOR_0", kColorRule,
                              [&](size_t n) {
                                  // COLOR_0 is linear in glTF; a VEC4's alpha is not used.
                                  mesh.colors.resize(vertexCount);
                                  for (size_t v = 0; v < vertexCount; ++v)
                                      mesh.colors[v] =
                                              vec3(values[n * v], values[n * v + 1], values[n * v + 2]);
                              });
            !s)
            return s;

        std::vector<uint32_t> order;
        if (prim.indices >= 0) {
            const std::string use = "indices of " + place;
            if (auto s = readAccessor(prim.indices, use, kIndexRule, &readIndexComponent, order, components);
                !s)
                return s;
            for (size_t i = 0; i < order.size(); ++i)
                if (order[i] >= vertexCount)
                    return Error{fmt::format(
                            "{}: accessor {} ({}): index {} at position {} is out of range (vertex "
                            "count {})",
                            path_, prim.indices, use, order[i], i, vertexCount)};
        } else {
            order.resize(vertexCount);
            for (size_t v = 0; v < vertexCount; ++v) order[v] = uint32_t(v);
        }

        if (mode == TINYGLTF_MODE_TRIANGLES) {
            if (order.size() % 3 != 0)
                return Error{fmt::format("{}: {}: {} {} is not a multiple of 3", path_, place, order.size(),
                                         prim.indices >= 0 ? "indices" : "vertices")};
            mesh.indices = std::move(order);
        } else if (order.size() >= 3) {
            // The spec's orderings keep the winding of every triangle the same as the first's.
            mesh.indices.reserve(3 * (order.size() - 2));
            for (size_t i = 0; i + 2 < order.size(); ++i) {
                if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
                    const size_t odd = i % 2;
                    mesh.indices.insert(mesh.indices.end(),
                                        {order[i], order[i + 1 + odd], order[i + 2 - odd]});
                } else {
                    mesh.indices.insert(mesh.indices.end(), {order[i + 1], order[i + 2], order[0]});
                }
            }
        }

        if (prim.material >= 0 && size_t(prim.material) >= model_.materials.size())
            return Error{fmt::format("{}: {}: material {} does not exist", path_, place, prim.material)};
        const size_t material = prim.material >= 0 ? materialBase_ + size_t(prim.material) : defaultMaterial_;
        if (prim.material < 0) needDefaultMaterial_ = true;
        mesh.materialIds.assign(mesh.triangleCount(), uint32_t(material));
        result = std::move(mesh);
        return Ok{};
    }

    // -- materials --

    /// Resolves a material's texture reference to an image; -1 (with a warning) when it cannot
    /// be used. Decodes and creates nothing.
    Result<ImageUse> resolveTexture(int textureIndex, int texCoord, bool srgb,
                                    const std::string& materialName, const char* slot) {
        if (textureIndex < 0) return ImageUse{-1, srgb};
        if (size_t(textureIndex) >= model_.textures.size())
            return Error{fmt::format("{}: material '{}': {} texture {} does not exist", path_, materialName,
                                     slot, textureIndex)};
        if (texCoord != 0) {
            warn(fmt::format(
                    "{}: material '{}': {} texture uses TEXCOORD_{}; only TEXCOORD_0 is supported, ignored",
                    path_, materialName, slot, texCoord));
            return ImageUse{-1, srgb};
        }
        const int source = model_.textures[size_t(textureIndex)].source;
        if (source < 0) {
            // No core image: only an extension (KTX2, WebP, …) provides one.
            warn(fmt::format(
                    "{}: material '{}': {} texture {} has no supported image; using the constant factor",
                    path_, materialName, slot, textureIndex));
            return ImageUse{-1, srgb};
        }
        if (size_t(source) >= model_.images.size())
            return Error{fmt::format("{}: texture {}: image {} does not exist", path_, textureIndex, source)};
        return ImageUse{source, srgb};
    }

    int textureFor(ImageUse use) {
        if (use.image < 0) return -1;
        // One image can be colour (sRGB) in one slot and data (linear) in another.
        const auto key = std::make_pair(use.image, use.srgb);
        if (auto it = textureIds_.find(key); it != textureIds_.end()) return it->second;
        const tg::Image& image = model_.images[size_t(use.image)];
        const DecodedImage& decoded = decoded_[size_t(use.image)];
        std::string name;
        if (!image.uri.empty())
            name = (std::filesystem::path(path_).parent_path() / image.uri).string();
        else
            name = fmt::format("{}:image {}", path_, use.image);
        const int id = textures_.add(makeTexture(std::move(name), decoded.width, decoded.height,
                                                 decoded.channels, decoded.pixels.data(), use.srgb));
        textureIds_.emplace(key, id);
        return id;
    }

    Status convertMaterials() {
        std::vector<std::string> blended;
        for (size_t i = 0; i < model_.materials.size(); ++i) {
            const tg::Material& gm = model_.materials[i];
            PendingMaterial& pending = pendingMaterials_.emplace_back();
            Material& m = pending.material;
            const std::string name = gm.name.empty() ? fmt::format("material {}", i) : gm.name;
            m.name = fmt::format("{}:{}", fileName_, name);
            const tg::PbrMetallicRoughness& pbr = gm.pbrMetallicRoughness;

            vec4 base{1.0f};
            if (pbr.baseColorFactor.size() == 4)
                base = vec4(float(pbr.baseColorFactor[0]), float(pbr.baseColorFactor[1]),
                            float(pbr.baseColorFactor[2]), float(pbr.baseColorFactor[3]));
            vec3 emissive{0.0f};
            if (gm.emissiveFactor.size() == 3)
                emissive = vec3(float(gm.emissiveFactor[0]), float(gm.emissiveFactor[1]),
                                float(gm.emissiveFactor[2]));
            if (auto it = gm.extensions.find("KHR_materials_emissive_strength"); it != gm.extensions.end()) {
                const tg::Value& ext = it->second;
                if (ext.IsObject() && ext.Has("emissiveStrength") && ext.Get("emissiveStrength").IsNumber())
                    emissive *= float(ext.Get("emissiveStrength").GetNumberAsDouble());
            }
            const float metallic = float(pbr.metallicFactor);
            const float roughness = float(pbr.roughnessFactor);
            if (!isFinite(vec3(base)) || !std::isfinite(base.w) || !isFinite(emissive) ||
                !std::isfinite(metallic) || !std::isfinite(roughness) || !std::isfinite(gm.alphaCutoff) ||
                !std::isfinite(gm.normalTexture.scale))
                return Error{fmt::format("{}: material {} '{}': a factor is not finite", path_, i, name)};

            // Material::albedo holds the base colour in the metallic workflow; specular and
            // exponent are the constant-factor conversion, for users that ignore the textures.
            m.metallicWorkflow = true;
            m.metallic = glm::clamp(metallic, 0.0f, 1.0f);
            m.roughness = glm::clamp(roughness, 0.0f, 1.0f);
            m.albedo = glm::clamp(vec3(base), 0.0f, 1.0f);
            m.specular = glm::mix(vec3(0.04f), m.albedo, m.metallic);
            m.exponent = exponentFromRoughness(m.roughness);
            // glTF emissive is relative luminance; taken as W/(m²·sr) directly.
            m.emission = glm::max(emissive, vec3(0.0f));
            m.normalScale = float(gm.normalTexture.scale);

            auto resolve = [&](const auto& info, bool srgb, const char* slot, ImageUse& out) -> Status {
                auto use = resolveTexture(info.index, info.texCoord, srgb, name, slot);
                if (!use) return use.error();
                out = *use;
                return Ok{};
            };
            if (auto s = resolve(pbr.baseColorTexture, true, "baseColor", pending.albedo); !s) return s;
            if (auto s = resolve(pbr.metallicRoughnessTexture, false, "metallicRoughness",
                                 pending.metallicRoughness);
                !s)
                return s;
            if (auto s = resolve(gm.emissiveTexture, true, "emissive", pending.emission); !s) return s;
            if (auto s = resolve(gm.normalTexture, false, "normal", pending.normal); !s) return s;

            if (gm.alphaMode == "MASK" || gm.alphaMode == "BLEND") {
                m.alphaMask = true;
                m.alphaCutoff = gm.alphaMode == "MASK" ? float(gm.alphaCutoff) : 0.5f;
                m.alphaFactor = glm::clamp(base.w, 0.0f, 1.0f);
                m.alphaChannel = 3;
                if (gm.alphaMode == "BLEND") blended.push_back(name);
            } else if (gm.alphaMode != "OPAQUE") {
                warn(fmt::format("{}: material '{}': unknown alphaMode '{}', treated as OPAQUE", path_, name,
                                 gm.alphaMode));
            }
        }
        decodeImages();
        if (!blended.empty())
            warn(fmt::format("{}: alphaMode BLEND is treated as MASK with cutoff 0.5 (material '{}'{})",
                             path_, blended.front(),
                             blended.size() > 1 ? fmt::format(" and {} more", blended.size() - 1) : ""));
        return Ok{};
    }

    /// Decodes every image a material uses (in parallel: JPEG decoding dominates the load time
    /// of textured assets); a texture whose image cannot be decoded falls back to the factor.
    void decodeImages() {
        std::vector<char> needed(model_.images.size(), 0);
        for (const PendingMaterial& p : pendingMaterials_)
            for (const ImageUse* use : {&p.albedo, &p.metallicRoughness, &p.emission, &p.normal})
                if (use->image >= 0) needed[size_t(use->image)] = 1;
        std::vector<size_t> list;
        for (size_t i = 0; i < needed.size(); ++i)
            if (needed[i]) list.push_back(i);
        decoded_.resize(model_.images.size());
        tbb::parallel_for(size_t{0}, list.size(),
                          [&](size_t k) { decoded_[list[k]] = decodeImage(model_.images[list[k]]); });
        for (PendingMaterial& p : pendingMaterials_) {
            for (ImageUse* use : {&p.albedo, &p.metallicRoughness, &p.emission, &p.normal}) {
                if (use->image < 0 || decoded_[size_t(use->image)].failure.empty()) continue;
                const tg::Image& image = model_.images[size_t(use->image)];
                const std::string label = !image.uri.empty() ? image.uri
                                          : image.bufferView >= 0
                                                  ? fmt::format("bufferView {}", image.bufferView)
                                                  : std::string("data URI");
                warn(fmt::format("{}: image {} '{}' cannot be read ({}); using the constant factor", path_,
                                 use->image, label, decoded_[size_t(use->image)].failure));
                use->image = -1;
            }
        }
    }

    // -- lights --

    Status convertLights() {
        bool rangeIgnored = false;
        for (const LightNode& ln : lightNodes_) {
            const tg::Light& gl = model_.lights[size_t(ln.light)];
            vec3 color{1.0f};
            if (gl.color.size() == 3)
                color = vec3(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]));
            const float intensity = float(gl.intensity);
            if (!isFinite(color) || !std::isfinite(intensity))
                return Error{fmt::format("{}: light {}: color or intensity is not finite", path_, ln.light)};
            if (gl.range > 0.0) rangeIgnored = true;

            Light light;
            light.position = vec3(ln.world[3]);
            const vec3 forward = mat3(ln.world) * vec3(0.0f, 0.0f, -1.0f);
            const bool hasDirection = glm::length(forward) > 0.0f;
            if (hasDirection) light.direction = glm::normalize(forward);
            // Photometric → radiometric at the luminous efficacy of 555 nm light.
            const vec3 watts = color * intensity / kLumensPerWatt;
            if (gl.type == "point") {
                light.type = LightType::Point;
                light.intensity = watts;  // cd → W/sr
            } else if (gl.type == "spot" || gl.type == "directional") {
                if (!hasDirection)
                    return Error{fmt::format("{}: node {}: light {} has a degenerate (zero-scale) direction",
                                             path_, ln.node, ln.light)};
                if (gl.type == "spot") {
                    light.type = LightType::Spot;
                    light.intensity = watts;
                    light.cosOuter = std::cos(float(gl.spot.outerConeAngle));
                    light.cosInner = std::cos(float(gl.spot.innerConeAngle));
                    // spotFalloff divides by cosInner − cosOuter.
                    if (!(light.cosInner > light.cosOuter))
                        light.cosInner = std::min(1.0f, light.cosOuter + 1e-4f);
                } else {
                    light.type = LightType::Directional;
                    light.irradiance = watts;  // lx → W/m²
                }
            } else {
                warn(fmt::format("{}: light {}: unknown type '{}', ignored", path_, ln.light, gl.type));
                continue;
            }
            lights_.push_back(light);
        }
        if (rangeIgnored) warn(fmt::format("{}: the range of KHR_lights_punctual lights is ignored", path_));
        return Ok{};
    }

    // -- commit --

    void commit() {
        for (PendingMaterial& pending : pendingMaterials_) {
            Material& m = pending.material;
            m.albedoTexture = textureFor(pending.albedo);
            m.metallicRoughnessTexture = textureFor(pending.metallicRoughness);
            m.emissionTexture = textureFor(pending.emission);
            m.normalTexture = textureFor(pending.normal);
            if (m.alphaMask) m.alphaTexture = m.albedoTexture;
            scene_.materials.push_back(std::move(m));
        }
        if (needDefaultMaterial_) {
            Material m;
            m.name = fileName_ + ":default";
            scene_.materials.push_back(std::move(m));
        }
        for (Mesh& mesh : meshes_) scene_.meshes.push_back(std::move(mesh));

        if (!scene_.hasCamera && cameraNode_) {
            const auto& [node, world] = *cameraNode_;
            const tg::PerspectiveCamera& p =
                    model_.cameras[size_t(model_.nodes[size_t(node)].camera)].perspective;
            const vec3 forward = mat3(world) * vec3(0.0f, 0.0f, -1.0f);
            const vec3 up = mat3(world) * vec3(0.0f, 1.0f, 0.0f);
            const float fov = glm::degrees(float(p.yfov));
            if (glm::length(forward) > 0.0f && glm::length(up) > 0.0f && std::isfinite(fov) && fov > 0.0f &&
                fov < 180.0f) {
                scene_.camera.position = vec3(world[3]);
                scene_.camera.target = scene_.camera.position + glm::normalize(forward);
                scene_.camera.up = glm::normalize(up);
                scene_.camera.fovYDeg = fov;
                scene_.hasCamera = true;
            } else {
                warn(fmt::format("{}: node {}: camera ignored (degenerate transform or yfov {})", path_, node,
                                 p.yfov));
            }
        }
        if (!scene_.hasLights && !lights_.empty()) {
            scene_.lights.insert(scene_.lights.end(), lights_.begin(), lights_.end());
            scene_.hasLights = true;
        }
    }

    const std::string& path_;
    const std::string fileName_;
    Scene& scene_;
    const MeshImport& import_;
    TextureCache& textures_;

    tg::Model model_;
    std::vector<DecodedImage> decoded_;  // per glTF image; filled for the images materials use
    size_t materialBase_ = 0;
    size_t defaultMaterial_ = 0;
    bool needDefaultMaterial_ = false;

    std::vector<char> onPath_;  // per node: on the current root-to-node path (cycle check)
    size_t nodeInstances_ = 0;
    bool skippedLinesOrPoints_ = false;
    bool ignoredSkins_ = false;
    std::map<std::pair<int, int>, std::optional<Mesh>> primitives_;  // (mesh, primitive), converted once
    std::vector<Mesh> meshes_;
    std::optional<std::pair<int, mat4>> cameraNode_;  // first perspective camera: node, world
    std::vector<LightNode> lightNodes_;
    std::vector<Light> lights_;
    std::vector<KeyframeTrack> tracks_;       // the channels of the played animation
    std::vector<NodeChannels> nodeChannels_;  // per node; empty when no node is animated
    std::vector<int> nodePath_;               // the nodes from the root to the one being visited
    size_t animatedOnPath_ = 0;               // how many of them are animated
    size_t animationKeys_ = 0;
    size_t resampledKeys_ = 0;
    bool posedLightsOrCamera_ = false;
    std::vector<PendingMaterial> pendingMaterials_;
    std::map<std::pair<int, bool>, int> textureIds_;  // (image, srgb) → Scene::textures index
};

}  // namespace

Status loadGltf(const std::string& path, Scene& scene, const MeshImport& import, TextureCache& textures) {
    return GltfLoader(path, scene, import, textures).load();
}

}  // namespace vct
