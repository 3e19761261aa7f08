// The scene JSON format (docs/scene-format.md): parseSceneJson, loadScene and
// applyBareModelDefaults. The document is parsed by a SAX handler that builds the DOM while it
// tracks the JSON pointer, so that even errors the lexer finds (a number that overflows) name
// where they are; then the whole document is validated before any mesh or image file is read.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vct/core/log.h"
#include "vct/core/math.h"
#include "vct/image/image.h"
#include "vct/scene/load.h"
#include "vct/scene/scene.h"

namespace vct {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using glm::dmat3;
using glm::dvec3;

// A scene document is at most 4 levels deep (/meshes/0/material/albedo); the limit only keeps
// hostile input from using memory in proportion to its nesting.
constexpr size_t kMaxDepth = 64;

constexpr int kMaxImageSide = 16384;
constexpr int64_t kMaxImagePixels = int64_t(1) << 28;
constexpr int kMinVoxelResolution = 16;
constexpr int kMaxVoxelResolution = 1024;
constexpr int kMaxBounces = 64;
constexpr double kMaxSpotOuterDeg = 90.0;
// The clamp of exponentFromRoughness: a lobe narrower than this is a mirror for every cone the
// renderer traces, and larger n only risks overflow in (n+2)/(2π)·cos^n.
constexpr double kMaxPhongExponent = 10000.0;

// The renderer computes in 32-bit floats: the length of a vector beyond sqrt(FLT_MAX) ≈ 1.8e19
// overflows, and with it every direction and area. A margin below that keeps edge vectors and
// their sums finite.
constexpr double kMaxWorldCoordinate = 1e18;
// A bare model smaller than this is framed as if it had this radius: the camera distance must
// stay well above the renderer's 1e-9 m minimum view length.
constexpr double kMinFramingRadius = 1e-6;

constexpr float kBareFovYDeg = 40.0f;
constexpr vec3 kBareSunDirection{-0.3f, -1.0f, -0.5f};
constexpr float kBareSunIrradiance = 3.0f;
constexpr float kBareSkyRadiance = 0.3f;

/// A problem at a place in the document; thrown only inside this file and turned into an Error
/// by parseSceneJson, because every helper below would otherwise need its own Result plumbing.
struct JsonError {
    std::string pointer;
    std::string message;
};

[[noreturn]] void fail(const std::string& pointer, std::string message) {
    throw JsonError{pointer, std::move(message)};
}

/// RFC 6901 escaping; control characters are additionally shown as \u00XX so that a message
/// never carries raw control bytes to the terminal.
std::string escapePointerToken(std::string_view key) {
    std::string out;
    out.reserve(key.size());
    for (const char ch : key) {
        if (ch == '~') {
            out += "~0";
        } else if (ch == '/') {
            out += "~1";
        } else if (static_cast<unsigned char>(ch) < 0x20) {
            out += fmt::format("\\u{:04X}", static_cast<unsigned>(ch));
        } else {
            out += ch;
        }
    }
    return out;
}

std::string child(const std::string& pointer, std::string_view key) {
    return pointer + "/" + escapePointerToken(key);
}
std::string child(const std::string& pointer, size_t index) {
    return pointer + "/" + std::to_string(index);
}

const char* typeName(const Json& j) {
    switch (j.type()) {
        case Json::value_t::null:
            return "null";
        case Json::value_t::boolean:
            return "a boolean";
        case Json::value_t::number_integer:
        case Json::value_t::number_unsigned:
        case Json::value_t::number_float:
            return "a number";
        case Json::value_t::string:
            return "a string";
        case Json::value_t::array:
            return "an array";
        case Json::value_t::object:
            return "an object";
        default:
            return "an unsupported value";
    }
}

/// A number as it was written (dump of a scalar is not recursive and cannot throw).
std::string show(const Json& j) {
    return j.dump();
}

/// 1-based line and column (in code points) of byte `index` of `text`.
std::pair<size_t, size_t> lineColumn(std::string_view text, size_t index) {
    index = std::min(index, text.size());
    size_t line = 1;
    size_t column = 1;
    for (size_t i = 0; i < index; ++i) {
        if (text[i] == '\n') {
            ++line;
            column = 1;
        } else if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) {
            ++column;
        }
    }
    return {line, column};
}

/// nlohmann's message without its "[json.exception…] parse error at line…: " prefix (we compute
/// the place ourselves) and without the "last read: '…'" echo, which can carry raw input bytes.
std::string cleanParseMessage(const std::string& what) {
    std::string message = what;
    if (const size_t at = message.find("parse error"); at != std::string::npos) {
        if (const size_t colon = message.find(": ", at); colon != std::string::npos) {
            message = message.substr(colon + 2);
        }
    }
    if (const size_t lastRead = message.find("; last read:"); lastRead != std::string::npos) {
        const size_t expected = message.rfind("; expected");
        std::string tail =
                expected != std::string::npos && expected > lastRead ? message.substr(expected) : "";
        message = message.substr(0, lastRead) + tail;
    }
    return message;
}

/// Builds the DOM like nlohmann's own SAX DOM parser, and in addition knows the JSON pointer of
/// the value being read, rejects duplicate keys (the DOM would silently keep the last one) and
/// limits the nesting depth.
class DomBuilder {
  public:
    explicit DomBuilder(std::string_view text) : text_(text) {}

    bool null() { return scalar(Json(nullptr)); }
    bool boolean(bool value) { return scalar(Json(value)); }
    bool number_integer(Json::number_integer_t value) { return scalar(Json(value)); }
    bool number_unsigned(Json::number_unsigned_t value) { return scalar(Json(value)); }
    bool number_float(Json::number_float_t value, const Json::string_t& /*literal*/) {
        return scalar(Json(value));
    }
    bool string(Json::string_t& value) { return scalar(Json(std::move(value))); }
    bool binary(Json::binary_t& /*value*/) { return false; }  // JSON text has no binary values
    bool start_object(std::size_t /*elements*/) { return open(Json::object()); }
    bool key(Json::string_t& key) {
        if (stack_.back()->contains(key)) {
            errorPointer_ = child(containerPointer(), key);
            errorMessage_ = "duplicate key";
            return false;
        }
        key_ = std::move(key);
        return true;
    }
    bool end_object() { return close(); }
    bool start_array(std::size_t /*elements*/) { return open(Json::array()); }
    bool end_array() { return close(); }
    bool parse_error(std::size_t position, const std::string& lastToken, const Json::exception& e) {
        // The lexer has read one character past the offending one (or the end of the input).
        size_t index = position > 0 ? position - 1 : 0;
        if (e.id == 406) {
            // Number overflow: the token is the number's ASCII literal, so its start is exact.
            index = position >= lastToken.size() ? position - lastToken.size() : 0;
            const auto [line, column] = lineColumn(text_, index);
            errorPointer_ = valuePointer();
            errorMessage_ = fmt::format("{} is out of range (line {}, column {})", lastToken, line, column);
            return false;
        }
        const auto [line, column] = lineColumn(text_, index);
        syntaxError_ = fmt::format("{}:{}: {}", line, column, cleanParseMessage(e.what()));
        return false;
    }

    Json& root() { return root_; }
    /// Set when the document was rejected: either a located syntax error "line:column: …"…
    const std::optional<std::string>& syntaxError() const { return syntaxError_; }
    /// …or a problem at a JSON pointer.
    const std::optional<std::string>& errorPointer() const { return errorPointer_; }
    const std::string& errorMessage() const { return errorMessage_; }

  private:
    bool scalar(Json&& value) {
        put(std::move(value));
        return true;
    }
    Json* put(Json&& value) {
        if (stack_.empty()) {
            root_ = std::move(value);
            return &root_;
        }
        Json& top = *stack_.back();
        if (top.is_array()) {
            top.push_back(std::move(value));
            return &top.back();
        }
        return &top.emplace(key_, std::move(value)).first.value();
    }
    bool open(Json&& container) {
        if (stack_.size() >= kMaxDepth) {
            errorPointer_ = valuePointer();
            errorMessage_ = fmt::format("nested deeper than {} levels", kMaxDepth);
            return false;
        }
        segments_.push_back(valuePointer().substr(containerPointer().size()));
        stack_.push_back(put(std::move(container)));
        return true;
    }
    bool close() {
        stack_.pop_back();
        segments_.pop_back();
        return true;
    }
    std::string containerPointer() const {
        std::string pointer;
        for (const std::string& segment : segments_) pointer += segment;
        return pointer;
    }
    /// The pointer of the value about to be read.
    std::string valuePointer() const {
        if (stack_.empty()) return "";
        const Json& top = *stack_.back();
        return top.is_array() ? child(containerPointer(), top.size()) : child(containerPointer(), key_);
    }

    std::string_view text_;
    Json root_;
    std::vector<Json*> stack_;           // open containers, innermost last
    std::vector<std::string> segments_;  // "/key" or "/index" of each open container
    std::string key_;
    std::optional<std::string> syntaxError_;
    std::optional<std::string> errorPointer_;
    std::string errorMessage_;
};

// ---- typed access; every helper names the pointer of what it rejects ----------------------------

void expectObject(const Json& j, const std::string& pointer) {
    if (!j.is_object()) fail(pointer, fmt::format("expected an object, got {}", typeName(j)));
}

void checkKeys(const Json& j, const std::string& pointer, std::initializer_list<std::string_view> known) {
    expectObject(j, pointer);
    for (const auto& [key, value] : j.items()) {
        if (std::find(known.begin(), known.end(), key) == known.end())
            fail(child(pointer, key), "unknown key");
    }
}

const Json* find(const Json& object, const char* key) {
    const auto it = object.find(key);
    return it == object.end() ? nullptr : &*it;
}

double number(const Json& j, const std::string& pointer) {
    if (!j.is_number()) fail(pointer, fmt::format("expected a number, got {}", typeName(j)));
    const double value = j.get<double>();
    // The lexer rejects overflowing literals already; this keeps that a local guarantee.
    if (!std::isfinite(value)) fail(pointer, fmt::format("{} is not a finite number", show(j)));
    return value;
}

/// Every quantity ends up in a float; one that does not fit would become infinite.
float toFloat(double value, const Json& j, const std::string& pointer) {
    if (std::abs(value) > double(FLT_MAX))
        fail(pointer, fmt::format("{} does not fit a 32-bit float", show(j)));
    return float(value);
}

float floatNumber(const Json& j, const std::string& pointer) {
    return toFloat(number(j, pointer), j, pointer);
}

/// An integer value; 640.0 counts (writers of JSON often cannot tell 640 from 640.0).
double integer(const Json& j, const std::string& pointer) {
    if (!j.is_number()) fail(pointer, fmt::format("expected an integer, got {}", typeName(j)));
    const double value = number(j, pointer);
    if (j.is_number_float() && std::floor(value) != value) {
        fail(pointer, fmt::format("expected an integer, got {}", show(j)));
    }
    return value;
}

int integerIn(const Json& j, const std::string& pointer, int lo, int hi) {
    const double value = integer(j, pointer);
    if (value < lo || value > hi) fail(pointer, fmt::format("{} is not in {}..{}", show(j), lo, hi));
    return int(value);
}

bool boolean(const Json& j, const std::string& pointer) {
    if (!j.is_boolean()) fail(pointer, fmt::format("expected true or false, got {}", typeName(j)));
    return j.get<bool>();
}

std::string nonEmptyString(const Json& j, const std::string& pointer) {
    if (!j.is_string()) fail(pointer, fmt::format("expected a string, got {}", typeName(j)));
    std::string value = j.get<std::string>();
    if (value.empty()) fail(pointer, "is empty");
    return value;
}

void expectTriple(const Json& j, const std::string& pointer) {
    if (!j.is_array()) fail(pointer, fmt::format("expected an array of 3 numbers, got {}", typeName(j)));
    if (j.size() != 3)
        fail(pointer, fmt::format("expected an array of 3 numbers, got {} elements", j.size()));
}

/// A 3-vector kept in double precision (directions are normalized before they become floats).
dvec3 doubleVector(const Json& j, const std::string& pointer) {
    expectTriple(j, pointer);
    dvec3 v;
    for (int i = 0; i < 3; ++i) v[i] = number(j[size_t(i)], child(pointer, size_t(i)));
    return v;
}

vec3 floatVector(const Json& j, const std::string& pointer) {
    expectTriple(j, pointer);
    vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = floatNumber(j[size_t(i)], child(pointer, size_t(i)));
    return v;
}

float floatIn(const Json& j, const std::string& pointer, double lo, double hi) {
    const float value = floatNumber(j, pointer);
    if (value < lo || value > hi) fail(pointer, fmt::format("{} is not in {}..{}", show(j), lo, hi));
    return value;
}

float nonNegative(const Json& j, const std::string& pointer) {
    const float value = floatNumber(j, pointer);
    if (value < 0.0f) fail(pointer, fmt::format("{} is negative", show(j)));
    return value;
}

/// Radiometric colours: components ≥ 0, no upper bound.
vec3 colour(const Json& j, const std::string& pointer) {
    expectTriple(j, pointer);
    vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = nonNegative(j[size_t(i)], child(pointer, size_t(i)));
    return v;
}

/// Reflectances: components in 0..1, since more would create energy at every bounce.
vec3 reflectance(const Json& j, const std::string& pointer, bool allowNumber) {
    if (allowNumber && j.is_number()) return vec3(floatIn(j, pointer, 0.0, 1.0));
    if (allowNumber && !j.is_array()) {
        fail(pointer, fmt::format("expected a number or an array of 3 numbers, got {}", typeName(j)));
    }
    expectTriple(j, pointer);
    vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = floatIn(j[size_t(i)], child(pointer, size_t(i)), 0.0, 1.0);
    return v;
}

/// A unit direction; normalized in double after dividing by the largest component so that
/// neither tiny nor huge (but finite) components underflow or overflow.
vec3 direction(const Json& j, const std::string& pointer) {
    const dvec3 v = doubleVector(j, pointer);
    const double largest = std::max(std::abs(v.x), std::max(std::abs(v.y), std::abs(v.z)));
    if (largest == 0.0) fail(pointer, "has zero length");
    return vec3(glm::normalize(v / largest));
}

std::string lowerExtension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](char ch) { return ch >= 'A' && ch <= 'Z' ? char(ch - 'A' + 'a') : ch; });
    return ext;
}

/// A path written in the JSON, relative to the JSON file's folder unless absolute.
std::string resolve(const std::string& jsonPath, const std::string& file) {
    const fs::path base = fs::path(jsonPath).parent_path();
    return base.empty() ? file : (base / fs::path(file)).string();
}

// ---- animation -------------------------------------------------------------------------------

enum class Animated { Mesh, Camera, DirectionalLight, PointLight, SpotLight };

/// A positive scale: a number (uniform) or 3 numbers. Positive only: zero collapses the mesh (and
/// its normal matrix), and a mirroring scale would flip the handedness of tangent frames that the
/// loaders do not account for.
vec3 positiveScale(const Json& v, const std::string& p) {
    if (v.is_number()) {
        const vec3 scale(floatNumber(v, p));
        if (!(scale.x > 0.0f)) fail(p, fmt::format("{} is not positive", show(v)));
        return scale;
    }
    if (!v.is_array())
        fail(p, fmt::format("expected a number or an array of 3 numbers, got {}", typeName(v)));
    const vec3 scale = floatVector(v, p);
    for (size_t i = 0; i < 3; ++i)
        if (!(scale[int(i)] > 0.0f)) fail(child(p, i), fmt::format("{} is not positive", show(v[i])));
    return scale;
}

/// {"keys": [{"t": s, channels...}, ...], "loop": false}; the channels that `what` may animate.
std::shared_ptr<const Animation> parseAnimation(const Json& j, const std::string& pointer, Animated what) {
    checkKeys(j, pointer, {"keys", "loop"});
    auto a = std::make_shared<Animation>();
    if (const Json* v = find(j, "loop")) a->loop = boolean(*v, child(pointer, "loop"));
    const Json* keys = find(j, "keys");
    const std::string keysPointer = child(pointer, "keys");
    if (!keys) fail(pointer, "missing key \"keys\"");
    if (!keys->is_array()) fail(keysPointer, fmt::format("expected an array, got {}", typeName(*keys)));
    if (keys->empty()) fail(keysPointer, "has no keys");
    for (size_t i = 0; i < keys->size(); ++i) {
        const Json& k = (*keys)[i];
        const std::string kp = child(keysPointer, i);
        switch (what) {
            case Animated::Mesh:
                checkKeys(k, kp, {"t", "translate", "rotate_deg", "scale"});
                break;
            case Animated::Camera:
                checkKeys(k, kp, {"t", "position", "target"});
                break;
            case Animated::DirectionalLight:
                checkKeys(k, kp, {"t", "direction", "irradiance"});
                break;
            case Animated::PointLight:
                checkKeys(k, kp, {"t", "position", "intensity"});
                break;
            case Animated::SpotLight:
                checkKeys(k, kp, {"t", "position", "direction", "intensity"});
                break;
        }
        AnimationKey key;
        const Json* t = find(k, "t");
        if (!t) fail(kp, "missing key \"t\" (seconds)");
        key.t = floatNumber(*t, child(kp, "t"));
        if (!a->keys.empty() && !(key.t > a->keys.back().t))
            fail(child(kp, "t"),
                 fmt::format("{} is not after the previous key's t {}", show(*t), a->keys.back().t));
        if (const Json* v = find(k, "translate")) key.translate = floatVector(*v, child(kp, "translate"));
        if (const Json* v = find(k, "rotate_deg")) key.rotateDeg = floatVector(*v, child(kp, "rotate_deg"));
        if (const Json* v = find(k, "scale")) key.scale = positiveScale(*v, child(kp, "scale"));
        if (const Json* v = find(k, "position")) key.position = floatVector(*v, child(kp, "position"));
        if (const Json* v = find(k, "target")) key.target = floatVector(*v, child(kp, "target"));
        if (const Json* v = find(k, "direction")) key.direction = direction(*v, child(kp, "direction"));
        if (const Json* v = find(k, "intensity")) key.intensity = colour(*v, child(kp, "intensity"));
        if (const Json* v = find(k, "irradiance")) key.irradiance = colour(*v, child(kp, "irradiance"));
        a->keys.push_back(key);
    }
    return a;
}

/// On the +Z side of the bounds' centre, looking at it, with the bounding sphere (radius = half
/// the diagonal) just inside the vertical field of view: d = r / sin(fov/2).
Camera framingCamera(const Bounds& bounds) {
    Camera camera;
    camera.fovYDeg = kBareFovYDeg;
    camera.up = vec3(0.0f, 1.0f, 0.0f);
    if (bounds.empty() || !isFinite(bounds.min) || !isFinite(bounds.max)) return camera;
    const dvec3 lo(bounds.min);
    const dvec3 hi(bounds.max);
    const dvec3 centre = 0.5 * (lo + hi);
    double radius = 0.5 * glm::length(hi - lo);
    // A single point still needs a camera that is not at the target; a tiny model one that is
    // not closer to it than 32-bit floats resolve.
    if (!(radius > 0.0)) radius = 1.0;
    radius = std::max(radius, kMinFramingRadius);
    const double distance = radius / std::sin(0.5 * double(kBareFovYDeg) * (3.14159265358979323846 / 180.0));
    camera.target = vec3(centre);
    camera.position = vec3(centre + dvec3(0.0, 0.0, distance));
    return camera;
}

// ---- the document ----------------------------------------------------------------------------

struct MeshSpec {
    std::string pointer;  // /meshes/N
    std::string path;     // resolved
    bool gltf = false;
    MeshImport import;
    std::optional<Material> material;
    Placement placement;                         // translate, rotate_deg, scale
    std::shared_ptr<const Animation> animation;  // null: static
};

struct EnvironmentSpec {
    Environment environment;
    std::string mapPointer;  // set when a map is to be read
};

Camera parseCamera(const Json& j, const std::string& pointer) {
    checkKeys(j, pointer, {"position", "target", "up", "fov_y_deg", "animation"});
    Camera camera;
    if (const Json* v = find(j, "position")) camera.position = floatVector(*v, child(pointer, "position"));
    if (const Json* v = find(j, "target")) camera.target = floatVector(*v, child(pointer, "target"));
    if (const Json* v = find(j, "up")) camera.up = floatVector(*v, child(pointer, "up"));
    if (const Json* v = find(j, "fov_y_deg")) {
        const std::string p = child(pointer, "fov_y_deg");
        camera.fovYDeg = floatNumber(*v, p);
        if (!(camera.fovYDeg > 0.0f && camera.fovYDeg < 180.0f)) {
            fail(p, fmt::format("{} is not in (0, 180)", show(*v)));
        }
    }
    // A camera without a view direction or with up along it has no orientation.
    const dvec3 view = dvec3(camera.target) - dvec3(camera.position);
    if (glm::length(view) == 0.0 || !std::isfinite(glm::length(view))) {
        fail(child(pointer, "target"), "is the camera position");
    }
    const dvec3 up(camera.up);
    if (glm::length(up) == 0.0) fail(child(pointer, "up"), "has zero length");
    if (glm::length(glm::cross(glm::normalize(view), glm::normalize(up))) < 1e-9) {
        fail(child(pointer, "up"), "is parallel to the view direction (target - position)");
    }
    camera.up = vec3(glm::normalize(up));
    if (const Json* v = find(j, "animation")) {
        const std::string p = child(pointer, "animation");
        camera.animation = parseAnimation(*v, p, Animated::Camera);
        // Every key must leave the camera an orientation.
        for (size_t i = 0; i < camera.animation->keys.size(); ++i) {
            const AnimationKey& k = camera.animation->keys[i];
            const dvec3 d =
                    dvec3(k.target.value_or(camera.target)) - dvec3(k.position.value_or(camera.position));
            const std::string kp = child(child(p, "keys"), i);
            if (glm::length(d) == 0.0) fail(kp, "puts the camera target at its position");
            if (glm::length(glm::cross(glm::normalize(d), up / glm::length(up))) < 1e-9)
                fail(kp, "makes the view direction parallel to up");
        }
    }
    return camera;
}

EnvironmentSpec parseEnvironment(const Json& j, const std::string& pointer, const std::string& jsonPath) {
    checkKeys(j, pointer, {"radiance", "map", "scale"});
    EnvironmentSpec spec;
    const Json* radiance = find(j, "radiance");
    const Json* map = find(j, "map");
    const Json* scale = find(j, "scale");
    if (radiance && map) fail(child(pointer, "map"), "excludes radiance: give one of them");
    if (scale && !map) fail(child(pointer, "scale"), "applies only to a map");
    if (radiance) spec.environment.radiance = colour(*radiance, child(pointer, "radiance"));
    if (map) {
        spec.mapPointer = child(pointer, "map");
        spec.environment.mapPath = resolve(jsonPath, nonEmptyString(*map, spec.mapPointer));
    }
    if (scale) spec.environment.scale = nonNegative(*scale, child(pointer, "scale"));
    return spec;
}

Light parseLight(const Json& j, const std::string& pointer) {
    expectObject(j, pointer);
    const Json* type = find(j, "type");
    if (!type) fail(pointer, "missing key \"type\"");
    const std::string typePointer = child(pointer, "type");
    if (!type->is_string()) fail(typePointer, fmt::format("expected a string, got {}", typeName(*type)));
    const std::string name = type->get<std::string>();

    auto require = [&](const char* key) -> const Json& {
        const Json* v = find(j, key);
        if (!v) fail(pointer, fmt::format("missing key \"{}\" (required for a {} light)", key, name));
        return *v;
    };
    Light light;
    if (name == "directional") {
        checkKeys(j, pointer, {"type", "direction", "irradiance", "animation"});
        light.type = LightType::Directional;
        light.direction = direction(require("direction"), child(pointer, "direction"));
        light.irradiance = colour(require("irradiance"), child(pointer, "irradiance"));
    } else if (name == "point") {
        checkKeys(j, pointer, {"type", "position", "intensity", "animation"});
        light.type = LightType::Point;
        light.position = floatVector(require("position"), child(pointer, "position"));
        light.intensity = colour(require("intensity"), child(pointer, "intensity"));
    } else if (name == "spot") {
        checkKeys(j, pointer,
                  {"type", "position", "direction", "intensity", "inner_deg", "outer_deg", "animation"});
        light.type = LightType::Spot;
        light.position = floatVector(require("position"), child(pointer, "position"));
        light.direction = direction(require("direction"), child(pointer, "direction"));
        light.intensity = colour(require("intensity"), child(pointer, "intensity"));
        const Json& outerJson = require("outer_deg");
        const std::string outerPointer = child(pointer, "outer_deg");
        const double outer = number(outerJson, outerPointer);
        if (!(outer > 0.0 && outer <= kMaxSpotOuterDeg)) {
            fail(outerPointer, fmt::format("{} is not in (0, {}]", show(outerJson), kMaxSpotOuterDeg));
        }
        double inner = outer;
        if (const Json* v = find(j, "inner_deg")) {
            const std::string innerPointer = child(pointer, "inner_deg");
            inner = number(*v, innerPointer);
            if (inner < 0.0) fail(innerPointer, fmt::format("{} is negative", show(*v)));
            if (inner > outer) {
                fail(innerPointer, fmt::format("{} is greater than outer_deg {}", show(*v), show(outerJson)));
            }
        }
        constexpr double kRadiansPerDegree = 3.14159265358979323846 / 180.0;
        light.cosInner = float(std::cos(inner * kRadiansPerDegree));
        light.cosOuter = float(std::cos(outer * kRadiansPerDegree));
    } else {
        fail(typePointer, fmt::format("unknown light type \"{}\" (expected directional, point or spot)",
                                      escapePointerToken(name)));
    }
    if (const Json* v = find(j, "animation")) {
        const Animated what = light.type == LightType::Directional ? Animated::DirectionalLight
                              : light.type == LightType::Point     ? Animated::PointLight
                                                                   : Animated::SpotLight;
        light.animation = parseAnimation(*v, child(pointer, "animation"), what);
    }
    return light;
}

std::vector<Light> parseLights(const Json& j, const std::string& pointer) {
    if (!j.is_array()) fail(pointer, fmt::format("expected an array, got {}", typeName(j)));
    std::vector<Light> lights;
    for (size_t i = 0; i < j.size(); ++i) lights.push_back(parseLight(j[i], child(pointer, i)));
    return lights;
}

Material parseMaterial(const Json& j, const std::string& pointer, const std::string& name) {
    checkKeys(j, pointer, {"albedo", "specular", "exponent", "emission"});
    Material material;  // its defaults are the documented ones: albedo 0.8, no specular, n = 1
    material.name = name;
    if (const Json* v = find(j, "albedo")) material.albedo = reflectance(*v, child(pointer, "albedo"), false);
    if (const Json* v = find(j, "specular")) {
        material.specular = reflectance(*v, child(pointer, "specular"), true);
    }
    if (const Json* v = find(j, "exponent")) {
        material.exponent = floatIn(*v, child(pointer, "exponent"), 0.0, kMaxPhongExponent);
    }
    if (const Json* v = find(j, "emission")) material.emission = colour(*v, child(pointer, "emission"));
    return material;
}

MeshSpec parseMesh(const Json& j, const std::string& pointer, const std::string& jsonPath) {
    checkKeys(j, pointer, {"file", "translate", "rotate_deg", "scale", "dynamic", "material", "animation"});
    MeshSpec spec;
    spec.pointer = pointer;
    const Json* file = find(j, "file");
    if (!file) fail(pointer, "missing key \"file\"");
    const std::string filePointer = child(pointer, "file");
    const std::string name = nonEmptyString(*file, filePointer);
    const std::string ext = lowerExtension(name);
    if (ext == ".gltf" || ext == ".glb") {
        spec.gltf = true;
    } else if (ext != ".obj") {
        fail(filePointer, fmt::format("unsupported mesh file extension \"{}\" (expected .obj, .gltf or .glb)",
                                      escapePointerToken(ext)));
    }
    spec.path = resolve(jsonPath, name);

    Placement& placement = spec.placement;
    if (const Json* v = find(j, "translate"))
        placement.translate = floatVector(*v, child(pointer, "translate"));
    if (const Json* v = find(j, "rotate_deg"))
        placement.rotateDeg = floatVector(*v, child(pointer, "rotate_deg"));
    if (const Json* v = find(j, "scale")) placement.scale = positiveScale(*v, child(pointer, "scale"));
    if (const Json* v = find(j, "dynamic")) spec.import.dynamic = boolean(*v, child(pointer, "dynamic"));
    if (const Json* v = find(j, "animation")) {
        const std::string p = child(pointer, "animation");
        if (!spec.import.dynamic)
            fail(p,
                 "animates a mesh that is not dynamic: add \"dynamic\": true (dynamic meshes are "
                 "voxelized every frame)");
        spec.animation = parseAnimation(*v, p, Animated::Mesh);
    }
    // An animated mesh's file transforms are kept apart (placement.fileFromObject), the placement
    // applied per instant; a static one's are folded into worldFromObject here.
    spec.import.worldFromFile = spec.animation ? mat4(1.0f) : placementMatrix(placement);
    if (const Json* v = find(j, "material")) {
        const std::string p = child(pointer, "material");
        spec.material = parseMaterial(*v, p, jsonPath + ":" + p);
    }
    return spec;
}

/// render.voxel_region: a box given by its min and max corners, both required, with max > min on
/// every axis. A box that is flat on some axis is rejected rather than made cubic: the voxelizer
/// would still get a cube (of the largest extent), but a zero thickness in a hand-written region
/// is far more likely a typo than an intent, and the fitted region already covers flat scenes.
Bounds parseVoxelRegion(const Json& j, const std::string& pointer) {
    checkKeys(j, pointer, {"min", "max"});
    const Json* lo = find(j, "min");
    if (!lo) fail(pointer, "missing key \"min\"");
    const Json* hi = find(j, "max");
    if (!hi) fail(pointer, "missing key \"max\"");
    Bounds region;
    region.min = floatVector(*lo, child(pointer, "min"));
    region.max = floatVector(*hi, child(pointer, "max"));
    const std::string maxPointer = child(pointer, "max");
    for (size_t i = 0; i < 3; ++i) {
        if (!(region.max[int(i)] > region.min[int(i)])) {
            fail(child(maxPointer, i),
                 fmt::format("{} is not greater than min {}", show((*hi)[i]), show((*lo)[i])));
        }
    }
    // Both corners fit a float, but their difference (the cube's edge) must as well.
    if (!isFinite(region.max - region.min)) fail(pointer, "its extent does not fit a 32-bit float");
    return region;
}

RenderSettings parseRender(const Json& j, const std::string& pointer) {
    checkKeys(j, pointer,
              {"width", "height", "voxel_resolution", "voxel_region", "bounces", "diffuse_cones",
               "cone_aperture_deg", "step_factor", "max_distance", "anisotropic", "ao_strength",
               "photon_spacing"});
    RenderSettings render;
    if (const Json* v = find(j, "width"))
        render.width = integerIn(*v, child(pointer, "width"), 1, kMaxImageSide);
    if (const Json* v = find(j, "height")) {
        render.height = integerIn(*v, child(pointer, "height"), 1, kMaxImageSide);
    }
    // Redundant with the per-side bound today (16384² = 2^28), kept so that raising one does not
    // silently allow images whose pixel count overflows 32-bit indices elsewhere.
    if (int64_t(render.width) * render.height > kMaxImagePixels) {
        fail(pointer, fmt::format("{}x{} is more than 2^28 pixels", render.width, render.height));
    }
    if (const Json* v = find(j, "voxel_resolution")) {
        const std::string p = child(pointer, "voxel_resolution");
        const double value = integer(*v, p);
        const bool ok = value >= kMinVoxelResolution && value <= kMaxVoxelResolution &&
                        (int(value) & (int(value) - 1)) == 0;
        if (!ok) {
            fail(p, fmt::format("{} is not a power of two in {}..{}", show(*v), kMinVoxelResolution,
                                kMaxVoxelResolution));
        }
        render.voxelResolution = int(value);
    }
    if (const Json* v = find(j, "voxel_region"))
        render.voxelRegion = parseVoxelRegion(*v, child(pointer, "voxel_region"));
    if (const Json* v = find(j, "bounces"))
        render.bounces = integerIn(*v, child(pointer, "bounces"), 0, kMaxBounces);
    if (const Json* v = find(j, "diffuse_cones"))
        render.cones.diffuseCones = integerIn(*v, child(pointer, "diffuse_cones"), 1, 64);
    if (const Json* v = find(j, "cone_aperture_deg")) {
        const std::string p = child(pointer, "cone_aperture_deg");
        render.cones.apertureDeg = floatIn(*v, p, 0.0, 180.0);
        if (!(render.cones.apertureDeg > 0.0f && render.cones.apertureDeg < 180.0f))
            fail(p, fmt::format("{} is outside (0, 180)", show(*v)));
    }
    if (const Json* v = find(j, "step_factor"))
        render.cones.stepFactor = floatIn(*v, child(pointer, "step_factor"), 0.05, 4.0);
    if (const Json* v = find(j, "max_distance"))
        render.cones.maxDistance = nonNegative(*v, child(pointer, "max_distance"));
    if (const Json* v = find(j, "anisotropic"))
        render.cones.anisotropic = boolean(*v, child(pointer, "anisotropic"));
    if (const Json* v = find(j, "ao_strength"))
        render.cones.aoStrength = floatIn(*v, child(pointer, "ao_strength"), 0.0, 1.0);
    if (const Json* v = find(j, "photon_spacing"))
        render.cones.photonSpacing =
                floatIn(*v, child(pointer, "photon_spacing"), kMinPhotonSpacing, kMaxPhotonSpacing);
    return render;
}

/// Reads the environment map and checks its pixels: an infinite or NaN texel would poison every
/// pixel that sees the sky, while small negative values (from some HDR tools) are clamped.
Status loadEnvironmentMap(Environment& environment, const std::string& jsonPath, const std::string& pointer) {
    Result<Image> image = readImage(environment.mapPath);
    if (!image.ok()) return Error{fmt::format("{}: {}: {}", jsonPath, pointer, image.error().message)};
    if (image->width <= 0 || image->height <= 0) {
        return Error{fmt::format("{}: {}: {}: the image is empty", jsonPath, pointer, environment.mapPath)};
    }
    bool clamped = false;
    for (size_t i = 0; i < image->pixels.size(); ++i) {
        vec3& p = image->pixels[i];
        if (!isFinite(p)) {
            return Error{fmt::format("{}: {}: {}: pixel ({}, {}) is not finite", jsonPath, pointer,
                                     environment.mapPath, i % size_t(image->width),
                                     i / size_t(image->width))};
        }
        if (p.x < 0.0f || p.y < 0.0f || p.z < 0.0f) {
            p = glm::max(p, vec3(0.0f));
            clamped = true;
        }
    }
    if (clamped) warn(fmt::format("{}: negative pixels clamped to 0", environment.mapPath));
    environment.map = std::make_shared<const Image>(std::move(image).value());
    return Ok{};
}

/// Checks that the vertices of meshes[firstMesh..] stay where 32-bit floats can compute with them,
/// after their transforms (which can overflow even when the file's numbers are finite).
Status checkWorldRange(const Scene& scene, size_t firstMesh, const std::string& where) {
    for (size_t m = firstMesh; m < scene.meshes.size(); ++m) {
        const Mesh& mesh = scene.meshes[m];
        for (size_t v = 0; v < mesh.positions.size(); ++v) {
            const vec3 p = vec3(mesh.worldFromObject * vec4(mesh.positions[v], 1.0f));
            for (int c = 0; c < 3; ++c) {
                if (!(std::abs(double(p[c])) <= kMaxWorldCoordinate)) {
                    return Error{fmt::format(
                            "{}: mesh '{}': vertex {} is at ({}, {}, {}) m; vct computes in 32-bit floats "
                            "and takes coordinates up to {:g} m: scale the model down",
                            where, mesh.name, v, p.x, p.y, p.z, kMaxWorldCoordinate)};
                }
            }
        }
    }
    return Ok{};
}

/// Points every triangle the file produced at one new material. The file's own materials are
/// dropped (only its meshes used them); its textures stay, because the shared TextureCache may
/// hand them to a later file.
void overrideMaterial(Scene& scene, size_t firstMesh, size_t firstMaterial, Material material) {
    scene.materials.resize(std::min(firstMaterial, scene.materials.size()));
    const auto id = uint32_t(scene.materials.size());
    scene.materials.push_back(std::move(material));
    for (size_t m = firstMesh; m < scene.meshes.size(); ++m) {
        Mesh& mesh = scene.meshes[m];
        mesh.materialIds.assign(mesh.triangleCount(), id);
        // Vertex colours multiply albedo, so they are part of the look being replaced.
        mesh.colors.clear();
    }
}

Result<Scene> parseOrThrow(const std::string& text, const std::string& path) {
    DomBuilder builder(text);
    if (!Json::sax_parse(text, &builder)) {
        if (builder.syntaxError()) return Error{fmt::format("{}:{}", path, *builder.syntaxError())};
        fail(builder.errorPointer().value_or(""), builder.errorMessage());
    }
    const Json& root = builder.root();
    checkKeys(root, "", {"camera", "environment", "lights", "meshes", "render"});

    Scene scene;
    scene.sourcePath = path;
    // Set before any mesh is loaded: the glTF loader brings its own camera and lights only when
    // the scene has none yet, so a JSON camera or lights list (even an empty one) replaces them.
    if (const Json* v = find(root, "camera")) {
        scene.camera = parseCamera(*v, "/camera");
        scene.hasCamera = true;
    }
    EnvironmentSpec environment;
    if (const Json* v = find(root, "environment")) environment = parseEnvironment(*v, "/environment", path);
    if (const Json* v = find(root, "lights")) {
        scene.lights = parseLights(*v, "/lights");
        scene.hasLights = true;
    }
    std::vector<MeshSpec> meshes;
    const Json* meshesJson = find(root, "meshes");
    if (!meshesJson) fail("/meshes", "no meshes");
    if (!meshesJson->is_array())
        fail("/meshes", fmt::format("expected an array, got {}", typeName(*meshesJson)));
    if (meshesJson->empty()) fail("/meshes", "no meshes");
    for (size_t i = 0; i < meshesJson->size(); ++i) {
        meshes.push_back(parseMesh((*meshesJson)[i], child("/meshes", i), path));
    }
    if (const Json* v = find(root, "render")) scene.render = parseRender(*v, "/render");

    // Everything is valid; now the files.
    scene.environment = std::move(environment.environment);
    if (!environment.mapPointer.empty()) {
        if (Status status = loadEnvironmentMap(scene.environment, path, environment.mapPointer);
            !status.ok()) {
            return status.error();
        }
    }
    TextureCache textures(scene);
    for (const MeshSpec& spec : meshes) {
        const size_t firstMesh = scene.meshes.size();
        const size_t firstMaterial = scene.materials.size();
        const Status status = spec.gltf ? loadGltf(spec.path, scene, spec.import, textures)
                                        : loadObj(spec.path, scene, spec.import, textures);
        if (!status.ok())
            return Error{fmt::format("{}: {}/file: {}", path, spec.pointer, status.error().message)};
        for (size_t m = firstMesh; m < scene.meshes.size(); ++m) {
            Mesh& mesh = scene.meshes[m];
            mesh.placement = spec.placement;
            if (!spec.animation) continue;
            mesh.placement.fileFromObject = mesh.worldFromObject;
            mesh.worldFromObject = placementMatrix(mesh.placement);
            mesh.animation = spec.animation;
        }
        if (Status range = checkWorldRange(scene, firstMesh, fmt::format("{}: {}", path, spec.pointer));
            !range)
            return range.error();
        if (spec.material) overrideMaterial(scene, firstMesh, firstMaterial, *spec.material);
    }
    // Neither the JSON nor a glTF file had a camera: frame the scene as for a bare model. (Lights
    // and sky are not invented here: a scene file says what lights it wants.)
    if (!scene.hasCamera) {
        scene.camera = framingCamera(scene.worldBounds());
        scene.hasCamera = true;
    }
    return scene;
}

}  // namespace

Result<Scene> parseSceneJson(const std::string& text, const std::string& path) {
    try {
        return parseOrThrow(text, path);
    } catch (const JsonError& e) {
        return Error{e.pointer.empty() ? fmt::format("{}: {}", path, e.message)
                                       : fmt::format("{}: {}: {}", path, e.pointer, e.message)};
    } catch (const std::exception& e) {
        // Out of memory, or a loader that let an exception escape: still an error, not a crash.
        return Error{fmt::format("{}: {}", path, e.what())};
    }
}

Result<Scene> loadScene(const std::string& path) {
    std::error_code ec;
    const fs::file_status type = fs::status(path, ec);
    if (fs::is_directory(type)) return Error{path + ": is a directory"};
    // A FIFO or a device would block the read or never end it.
    if (fs::exists(type) && !fs::is_regular_file(type)) return Error{path + ": not a regular file"};
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{path + ": cannot open"};
    const std::string ext = lowerExtension(path);
    if (ext == ".json") {
        std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
        if (in.bad()) return Error{path + ": read error"};
        return parseSceneJson(text, path);
    }
    if (ext == ".obj" || ext == ".gltf" || ext == ".glb") {
        in.close();
        Scene scene;
        scene.sourcePath = path;
        TextureCache textures(scene);
        const Status status = ext == ".obj" ? loadObj(path, scene, MeshImport{}, textures)
                                            : loadGltf(path, scene, MeshImport{}, textures);
        if (!status.ok()) return status.error();
        if (Status range = checkWorldRange(scene, 0, path); !range) return range.error();
        applyBareModelDefaults(scene);
        return scene;
    }
    if (ext.empty()) return Error{path + ": no file extension (expected .json, .obj, .gltf or .glb)"};
    return Error{
            fmt::format("{}: unsupported scene file extension \"{}\" (expected .json, .obj, .gltf or .glb)",
                        path, escapePointerToken(ext))};
}

void applyBareModelDefaults(Scene& scene) {
    if (!scene.hasCamera) {
        scene.camera = framingCamera(scene.worldBounds());
        scene.hasCamera = true;
    }
    if (!scene.hasLights) {
        Light sun;
        sun.type = LightType::Directional;
        sun.direction = glm::normalize(kBareSunDirection);
        sun.irradiance = vec3(kBareSunIrradiance);
        scene.lights.push_back(sun);
        scene.hasLights = true;
    }
    if (!scene.environment.map && scene.environment.radiance == vec3(0.0f)) {
        scene.environment.radiance = vec3(kBareSkyRadiance);
    }
}

}  // namespace vct
