// Wavefront OBJ + MTL through tinyobjloader. tinyobjloader reads malformed numbers as 0 and does
// not range-check face indices, so a light pre-scan validates the `v`, `vt`, `vn` and `f` lines
// (and the numbers of the .mtl files that vct uses: Kd, Ks, Ke, Ns) first and names the offending
// line; the loader itself then only converts.
#include <tiny_obj_loader.h>

#include <array>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>
#include <unordered_map>

#include <fmt/format.h>

#include "vct/core/log.h"
#include "vct/scene/load.h"

namespace vct {
namespace {

namespace fs = std::filesystem;

bool parseFloatToken(const char*& p, const char* end, float& out) {
    while (p < end && (*p == ' ' || *p == '\t')) ++p;
    if (p >= end) return false;
    // from_chars takes no '+', which OBJ writers use ("v +1 +2. +3.0").
    if (*p == '+' && end - p > 1 && *(p + 1) != '-') ++p;
    const char* start = p;
    while (p < end && *p != ' ' && *p != '\t' && *p != '\r') ++p;
    auto [ptr, ec] = std::from_chars(start, p, out);
    if (ec == std::errc::result_out_of_range) {
        out = std::numeric_limits<float>::infinity();
        return true;
    }
    return ec == std::errc() && ptr == p;
}

// One line as tinyobjloader reads it: lines end at "\n", "\r" or "\r\n" (so a file with old Mac
// line ends is as many lines to the check as to the parser), and a NUL byte ends what it sees.
bool getObjLine(std::istream& in, std::string& line) {
    line.clear();
    std::streambuf* sb = in.rdbuf();
    for (;;) {
        const int c = sb->sbumpc();
        if (c == std::char_traits<char>::eof()) {
            if (line.empty()) in.setstate(std::ios::eofbit);
            break;
        }
        if (c == '\n') break;
        if (c == '\r') {
            if (sb->sgetc() == '\n') sb->sbumpc();
            break;
        }
        line += char(c);
    }
    if (const size_t nul = line.find('\0'); nul != std::string::npos) line.resize(nul);
    return !line.empty() || !in.eof();
}

// Reads up to `count` numbers of a statement (after its keyword); the first `required` must be
// there, and every one present must be a finite number. Returns how many there were.
Result<int> checkNumbers(const char*& p, const char* end, int required, int count, const std::string& where,
                         const std::string& what) {
    int i = 0;
    for (; i < count; ++i) {
        while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
        if (p >= end && i >= required) break;
        float x = 0.0f;
        const char* tok = p;
        if (!parseFloatToken(p, end, x))
            return Error{fmt::format("{}: {} {} is not a number ('{}')", where, what, i + 1,
                                     std::string(tok, size_t(end - tok)))};
        if (!std::isfinite(x)) return Error{fmt::format("{}: {} {} is not finite", where, what, i + 1)};
    }
    return i;
}

// Per material name: whether its Kd, Ks, Ke was given as one number, which the MTL format means
// as grey (r = g = b) but tinyobjloader reads as (r, 0, 0).
using GreyColours = std::map<std::string, std::array<bool, 3>>;

// The material statements whose numbers vct uses (Kd, Ks, Ke, Ns): tinyobjloader reads a missing
// or malformed number as 0, so a truncated `Kd 0.8 0.1` would silently lose its blue.
Status prescanMtl(const std::string& path, GreyColours& greys) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Ok{};  // tinyobjloader warns about a missing .mtl; the default material is used
    std::string line;
    std::string material;
    size_t lineNo = 0;
    while (getObjLine(in, line)) {
        ++lineNo;
        const char* p = line.data();
        const char* end = p + line.size();
        while (p < end && (*p == ' ' || *p == '\t')) ++p;
        const char* key = p;
        while (p < end && *p != ' ' && *p != '\t' && *p != '\r') ++p;
        const std::string_view keyword(key, size_t(p - key));
        const std::string where = fmt::format("{}:{}", path, lineNo);
        if (keyword == "newmtl" && p < end) {
            // As tinyobjloader names it: the rest of the line, without trailing blanks.
            material.assign(p + 1, end);
            while (!material.empty() &&
                   (material.back() == ' ' || material.back() == '\t' || material.back() == '\r'))
                material.pop_back();
        } else if (keyword == "Kd" || keyword == "Ks" || keyword == "Ke") {
            Result<int> n = checkNumbers(p, end, 1, 3, where, std::string(keyword) + " component");
            if (!n) return n.error();
            if (*n == 2)
                return Error{
                        fmt::format("{}: {} has 2 numbers; it takes 1 (grey) or 3 (r g b)", where, keyword)};
            if (*n == 1) greys[material][keyword == "Kd" ? 0 : keyword == "Ks" ? 1 : 2] = true;
        } else if (keyword == "Ns") {
            if (Result<int> n = checkNumbers(p, end, 1, 1, where, "Ns value"); !n) return n.error();
        }
    }
    return Ok{};
}

// Checks what tinyobjloader would silently accept: non-finite or unparsable vertex coordinates,
// texture coordinates and normals, face indices outside the vertex lists, and the numbers of the
// .mtl files it names. Returns the first problem, with its file and line.
Status prescanObj(const std::string& path, GreyColours& greys) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{fmt::format("{}: cannot open: {}", path, std::strerror(errno))};
    std::string line;
    size_t lineNo = 0;
    int64_t nv = 0, nt = 0, nn = 0;
    std::vector<std::pair<size_t, std::string>> faces;  // checked at the end: counts known then
    while (getObjLine(in, line)) {
        ++lineNo;
        const char* p = line.data();
        const char* end = p + line.size();
        while (p < end && (*p == ' ' || *p == '\t')) ++p;
        if (end - p < 2) continue;
        if (p[0] == 'v' && (p[1] == ' ' || p[1] == '\t')) {
            p += 2;
            if (Result<int> n =
                        checkNumbers(p, end, 3, 3, fmt::format("{}:{}", path, lineNo), "vertex coordinate");
                !n)
                return n.error();
            ++nv;
        } else if (p[0] == 'v' && p[1] == 't' && (p[2] == ' ' || p[2] == '\t')) {
            p += 3;
            if (Result<int> n =
                        checkNumbers(p, end, 1, 3, fmt::format("{}:{}", path, lineNo), "texture coordinate");
                !n)
                return n.error();
            ++nt;
        } else if (p[0] == 'v' && p[1] == 'n' && (p[2] == ' ' || p[2] == '\t')) {
            p += 3;
            if (Result<int> n =
                        checkNumbers(p, end, 3, 3, fmt::format("{}:{}", path, lineNo), "normal component");
                !n)
                return n.error();
            ++nn;
        } else if (p[0] == 'v' && p[1] == 'w' && (p[2] == ' ' || p[2] == '\t')) {
            // Skin weights "vw vertex joint weight ...", unused by vct: tinyobjloader converts each
            // joint to int unchecked, undefined beyond the int range or for NaN. Its own number
            // parser makes NaN of "0e999" and infinity of "1000…0e-400" (digits before the scale),
            // so a joint must be a plain whole number of at most 9 digits (found by fuzz_obj).
            p += 3;
            for (int k = 0;; ++k) {  // k = 0: the vertex; then joint, weight pairs
                while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
                if (p >= end) break;
                const char* token = p;
                float x = 0.0f;
                if (!parseFloatToken(p, end, x) || !std::isfinite(x))
                    return Error{
                            fmt::format("{}:{}: vw value {} is not a finite number", path, lineNo, k + 1)};
                const std::string_view digits(token, size_t(p - token));
                if (k % 2 == 1 && (digits.empty() || digits.size() > 9 ||
                                   digits.find_first_not_of("0123456789") != std::string_view::npos))
                    return Error{
                            fmt::format("{}:{}: vw joint {} is not an index (a whole number of at "
                                        "most 9 digits): {}",
                                        path, lineNo, (k + 1) / 2, digits)};
            }
        } else if (std::string_view(p, size_t(end - p)).starts_with("mtllib") && end - p > 6 &&
                   (p[6] == ' ' || p[6] == '\t')) {
            // tinyobjloader looks the files up beside the OBJ; a missing one is its warning.
            std::istringstream names(std::string(p + 7, end));
            std::string name;
            while (names >> name) {
                const fs::path mtl = fs::path(path).parent_path() / name;
                std::error_code ec;
                if (fs::is_regular_file(mtl, ec))
                    if (Status s = prescanMtl(mtl.string(), greys); !s)
                        return Error{fmt::format("{}:{}: mtllib {}", path, lineNo, s.error().message)};
            }
        } else if (p[0] == 'f' && (p[1] == ' ' || p[1] == '\t')) {
            // Negative indices are relative to the lists as read so far.
            p += 2;
            int corners = 0;
            while (p < end) {
                while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
                if (p >= end) break;
                const int64_t counts[3] = {nv, nt, nn};
                for (int k = 0; k < 3 && p < end && *p != ' ' && *p != '\t' && *p != '\r'; ++k) {
                    if (*p == '/') {
                        ++p;
                        continue;
                    }
                    int64_t idx = 0;
                    auto [ptr, ec] = std::from_chars(p, end, idx);
                    if (ec != std::errc())
                        return Error{fmt::format("{}:{}: malformed face index", path, lineNo)};
                    p = ptr;
                    const int64_t resolved = idx < 0 ? counts[k] + idx : idx - 1;
                    if (idx == 0 || resolved < 0 || resolved >= counts[k]) {
                        static const char* kWhat[3] = {"vertex", "texture coordinate", "normal"};
                        return Error{
                                fmt::format("{}:{}: face {} index {} out of range (1..{} defined so far)",
                                            path, lineNo, kWhat[k], idx, counts[k])};
                    }
                    if (p < end && *p == '/') ++p;
                }
                ++corners;
            }
            if (corners < 3)
                return Error{fmt::format("{}:{}: face with {} corners (at least 3 needed)", path, lineNo,
                                         corners)};
        }
    }
    return Ok{};
}

// A tangent-space normal map is bluish on average (z up, so b clearly above r and g); a grey
// height map has r ≈ g ≈ b. MTL files use `bump` for both, so the image decides.
bool looksLikeNormalMap(const Texture& t) {
    if (t.fileChannels < 3 || t.levels.empty()) return false;
    const vec4 mean = t.sample(vec2(0.5f), float(t.levels.size() - 1));
    return mean.z > std::max(mean.x, mean.y) + 0.15f;
}

std::string texturePath(const fs::path& dir, std::string name) {
    for (char& c : name)
        if (c == '\\') c = '/';
    return (dir / name).lexically_normal().string();
}

// The bump map's name (map_bump, or bump).
const std::string& bumpName(const tinyobj::material_t& m) {
    return !m.normal_texname.empty() ? m.normal_texname : m.bump_texname;
}

// The texture files that convertMaterial asks for, to decode them all at once beforehand.
void addTextureFiles(const tinyobj::material_t& m, const fs::path& dir,
                     std::vector<TextureCache::Key>& files) {
    for (const auto& [name, srgb] : {std::pair<const std::string&, bool>{m.diffuse_texname, true},
                                     {m.emissive_texname, true},
                                     {m.alpha_texname, false},
                                     {bumpName(m), false}})
        if (!name.empty()) files.emplace_back(texturePath(dir, name), srgb);
}

Material convertMaterial(const tinyobj::material_t& m, const fs::path& dir, Scene& scene,
                         TextureCache& textures, const GreyColours& greys) {
    Material out;
    out.name = m.name;
    out.albedo = vec3(m.diffuse[0], m.diffuse[1], m.diffuse[2]);
    out.specular = vec3(m.specular[0], m.specular[1], m.specular[2]);
    out.exponent = std::max(0.0f, m.shininess);
    out.emission = vec3(m.emission[0], m.emission[1], m.emission[2]);
    if (auto it = greys.find(m.name); it != greys.end()) {
        if (it->second[0]) out.albedo = vec3(m.diffuse[0]);
        if (it->second[1]) out.specular = vec3(m.specular[0]);
        if (it->second[2]) out.emission = vec3(m.emission[0]);
    }
    if (!m.diffuse_texname.empty())
        out.albedoTexture = textures.get(texturePath(dir, m.diffuse_texname), true);
    if (!m.emissive_texname.empty())
        out.emissionTexture = textures.get(texturePath(dir, m.emissive_texname), true);
    if (!m.alpha_texname.empty()) {
        out.alphaTexture = textures.get(texturePath(dir, m.alpha_texname), false);
        if (out.alphaTexture >= 0) {
            const int ch = scene.textures[size_t(out.alphaTexture)].fileChannels;
            out.alphaMask = true;
            out.alphaChannel = (ch == 2 || ch == 4) ? 3 : 0;
        }
    }
    const std::string& bump = bumpName(m);
    if (!bump.empty()) {
        const int t = textures.get(texturePath(dir, bump), false);
        if (t >= 0 && looksLikeNormalMap(scene.textures[size_t(t)])) {
            out.normalTexture = t;
        } else if (t >= 0) {
            warn(fmt::format("material '{}': bump map '{}' is a height map, not a normal map; ignored",
                             m.name, bump));
        }
    }
    // Negative light would follow from a negative value in any of them, not only in Kd.
    bool replaced = false;
    for (float* v : {&out.albedo.x, &out.albedo.y, &out.albedo.z, &out.specular.x, &out.specular.y,
                     &out.specular.z, &out.emission.x, &out.emission.y, &out.emission.z, &out.exponent}) {
        if (!std::isfinite(*v) || *v < 0.0f) {
            *v = 0.0f;
            replaced = true;
        }
    }
    if (replaced) warn(fmt::format("material '{}': negative or non-finite values replaced by 0", m.name));
    return out;
}

struct VertexKey {
    int v, t, n;
    int64_t flatOrGroup;  // face index (flat) or -(smoothing group)−1 (smooth) when n < 0
    bool operator==(const VertexKey&) const = default;
};
struct VertexKeyHash {
    size_t operator()(const VertexKey& k) const {
        uint64_t h = uint64_t(uint32_t(k.v)) * 0x9E3779B97F4A7C15ull;
        h ^= uint64_t(uint32_t(k.t)) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
        h ^= uint64_t(uint32_t(k.n)) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
        h ^= uint64_t(k.flatOrGroup) * 0x27D4EB2F165667C5ull + (h << 6) + (h >> 2);
        return size_t(h);
    }
};

}  // namespace

Status loadObj(const std::string& path, Scene& scene, const MeshImport& import, TextureCache& textures) {
    if (!fs::is_regular_file(path)) return Error{fmt::format("{}: cannot open: no such file", path)};
    GreyColours greys;
    if (Status s = prescanObj(path, greys); !s) return s;

    const fs::path dir = fs::path(path).parent_path();
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.vertex_color = true;
    config.mtl_search_path = dir.string();
    tinyobj::ObjReader reader;
    if (!reader.ParseFromFile(path, config))
        return Error{fmt::format("{}: {}", path, reader.Error().empty() ? "cannot parse" : reader.Error())};
    if (!reader.Warning().empty()) {
        std::string w = reader.Warning();
        while (!w.empty() && (w.back() == '\n' || w.back() == '\r')) w.pop_back();
        for (char& c : w)
            if (c == '\n') c = ';';
        warn(fmt::format("{}: {}", path, w));
    }
    const tinyobj::attrib_t& attrib = reader.GetAttrib();

    const auto materialBase = uint32_t(scene.materials.size());
    std::vector<TextureCache::Key> files;
    for (const tinyobj::material_t& m : reader.GetMaterials()) addTextureFiles(m, dir, files);
    textures.prefetch(files);
    for (const tinyobj::material_t& m : reader.GetMaterials())
        scene.materials.push_back(convertMaterial(m, dir, scene, textures, greys));
    uint32_t defaultMaterial = UINT32_MAX;

    Mesh mesh;
    mesh.name = path;
    mesh.worldFromObject = import.worldFromFile;
    mesh.dynamic = import.dynamic;
    std::unordered_map<VertexKey, uint32_t, VertexKeyHash> vertexOf;
    bool anyNormals = false;
    bool anyColor = false;
    bool anyUv = !attrib.texcoords.empty();
    const size_t nv = attrib.vertices.size() / 3;
    for (size_t i = 0; i < attrib.colors.size(); ++i) anyColor |= attrib.colors[i] != 1.0f;
    // The prescan has checked every index by its line; this keeps a disagreement between it and
    // tinyobjloader about what a line is from becoming an out-of-bounds read.
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        for (const tinyobj::index_t& ix : shape.mesh.indices) {
            if (ix.vertex_index < 0 || size_t(ix.vertex_index) >= nv ||
                ix.texcoord_index >= int64_t(attrib.texcoords.size() / 2) ||
                ix.normal_index >= int64_t(attrib.normals.size() / 3))
                return Error{fmt::format(
                        "{}: shape '{}': face index out of range (vertex {}, texture "
                        "coordinate {}, normal {})",
                        path, shape.name, ix.vertex_index + 1, ix.texcoord_index + 1, ix.normal_index + 1)};
        }
    }

    // Smooth normals for faces without `vn` but in a smoothing group: area-weighted per position.
    std::unordered_map<uint64_t, vec3> smoothNormal;  // key: (group << 32) | position index
    auto position = [&](int i) {
        return vec3(attrib.vertices[3 * size_t(i)], attrib.vertices[3 * size_t(i) + 1],
                    attrib.vertices[3 * size_t(i) + 2]);
    };
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        const auto& idx = shape.mesh.indices;
        for (size_t f = 0; f * 3 + 2 < idx.size(); ++f) {
            const unsigned group =
                    f < shape.mesh.smoothing_group_ids.size() ? shape.mesh.smoothing_group_ids[f] : 0;
            if (group == 0) continue;
            const vec3 a = position(idx[3 * f].vertex_index), b = position(idx[3 * f + 1].vertex_index),
                       c = position(idx[3 * f + 2].vertex_index);
            const vec3 n = glm::cross(b - a, c - a);
            for (int k = 0; k < 3; ++k)
                smoothNormal[(uint64_t(group) << 32) | uint32_t(idx[3 * f + size_t(k)].vertex_index)] += n;
        }
    }

    // A file with neither `vn` nor smoothing groups is flat everywhere: share its vertices and
    // let the renderer use the geometric normal.
    const bool allFlat = attrib.normals.empty() && smoothNormal.empty();
    int64_t faceCounter = 0;
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        const auto& idx = shape.mesh.indices;
        for (size_t f = 0; f * 3 + 2 < idx.size(); ++f, ++faceCounter) {
            const int mid = f < shape.mesh.material_ids.size() ? shape.mesh.material_ids[f] : -1;
            uint32_t material;
            if (mid >= 0 && size_t(mid) < reader.GetMaterials().size()) {
                material = materialBase + uint32_t(mid);
            } else {
                if (defaultMaterial == UINT32_MAX) {
                    defaultMaterial = uint32_t(scene.materials.size());
                    scene.materials.push_back(Material{.name = "default"});
                }
                material = defaultMaterial;
            }
            const unsigned group =
                    f < shape.mesh.smoothing_group_ids.size() ? shape.mesh.smoothing_group_ids[f] : 0;
            const vec3 a = position(idx[3 * f].vertex_index), b = position(idx[3 * f + 1].vertex_index),
                       c = position(idx[3 * f + 2].vertex_index);
            const vec3 faceNormal = glm::cross(b - a, c - a);
            for (int k = 0; k < 3; ++k) {
                const tinyobj::index_t& ix = idx[3 * f + size_t(k)];
                VCT_CHECK(ix.vertex_index >= 0 && size_t(ix.vertex_index) < nv);  // prescan guarantees it
                VertexKey key{ix.vertex_index, ix.texcoord_index, ix.normal_index, 0};
                if (ix.normal_index < 0 && !allFlat)
                    key.flatOrGroup = group ? -int64_t(group) - 1 : faceCounter;
                auto [it, inserted] = vertexOf.try_emplace(key, uint32_t(mesh.positions.size()));
                if (inserted) {
                    mesh.positions.push_back(position(ix.vertex_index));
                    vec3 n;
                    if (ix.normal_index >= 0) {
                        n = vec3(attrib.normals[3 * size_t(ix.normal_index)],
                                 attrib.normals[3 * size_t(ix.normal_index) + 1],
                                 attrib.normals[3 * size_t(ix.normal_index) + 2]);
                        anyNormals = true;
                    } else if (group) {
                        n = smoothNormal[(uint64_t(group) << 32) | uint32_t(ix.vertex_index)];
                        anyNormals = true;
                    } else {
                        n = faceNormal;
                    }
                    const float len = glm::length(n);
                    mesh.normals.push_back(len > 0.0f && std::isfinite(len) ? n / len
                                                                            : vec3(0.0f, 1.0f, 0.0f));
                    if (anyUv) {
                        mesh.uvs.push_back(
                                ix.texcoord_index >= 0
                                        ? vec2(attrib.texcoords[2 * size_t(ix.texcoord_index)],
                                               1.0f - attrib.texcoords[2 * size_t(ix.texcoord_index) + 1])
                                        : vec2(0.0f));
                    }
                    if (anyColor) {
                        const size_t ci = 3 * size_t(ix.vertex_index);
                        mesh.colors.push_back(ci + 2 < attrib.colors.size()
                                                      ? vec3(attrib.colors[ci], attrib.colors[ci + 1],
                                                             attrib.colors[ci + 2])
                                                      : vec3(1.0f));
                    }
                }
                mesh.indices.push_back(it->second);
            }
            mesh.materialIds.push_back(material);
        }
    }
    if (mesh.indices.empty()) return Error{fmt::format("{}: no triangles", path)};
    if (allFlat || !anyNormals) mesh.normals.clear();
    scene.meshes.push_back(std::move(mesh));
    return Ok{};
}

}  // namespace vct
