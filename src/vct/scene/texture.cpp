// Mip-mapped 8-bit textures. sRGB decoding goes through a 256-entry table so that texels stay
// 4 bytes (Crytek Sponza's textures would take ~1.8 GB as float RGBA).
#include "vct/scene/texture.h"

#include <stb/stb_image.h>

#include <algorithm>
#include <array>
#include <cmath>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <fmt/format.h>

#include "vct/core/log.h"

namespace vct {
namespace {

// A byte's value as a linear float: decoded from sRGB, or v / 255.
struct DecodeTables {
    std::array<float, 256> srgb, linear;
};

const DecodeTables& decodeTables() {
    static const DecodeTables tables = [] {
        DecodeTables t{};
        for (int i = 0; i < 256; ++i) {
            t.srgb[size_t(i)] = srgbToLinear(float(i) / 255.0f);
            t.linear[size_t(i)] = float(i) / 255.0f;
        }
        return t;
    }();
    return tables;
}

uint8_t encode(float linear, bool srgb) {
    const float v = srgb ? linearToSrgb(std::clamp(linear, 0.0f, 1.0f)) : std::clamp(linear, 0.0f, 1.0f);
    return uint8_t(std::lround(v * 255.0f));
}

Texture::Level downsample(const Texture::Level& src, bool srgb) {
    Texture::Level dst;
    dst.width = std::max(1, src.width / 2);
    dst.height = std::max(1, src.height / 2);
    dst.rgba.resize(size_t(dst.width) * size_t(dst.height) * 4);
    const DecodeTables& tables = decodeTables();
    for (int y = 0; y < dst.height; ++y) {
        for (int x = 0; x < dst.width; ++x) {
            for (int c = 0; c < 4; ++c) {
                const bool decode = srgb && c < 3;
                float sum = 0.0f;
                int n = 0;
                for (int dy = 0; dy < 2; ++dy) {
                    for (int dx = 0; dx < 2; ++dx) {
                        const int sx = std::min(2 * x + dx, src.width - 1);
                        const int sy = std::min(2 * y + dy, src.height - 1);
                        const uint8_t v =
                                src.rgba[(size_t(sy) * size_t(src.width) + size_t(sx)) * 4 + size_t(c)];
                        sum += decode ? tables.srgb[v] : tables.linear[v];
                        ++n;
                    }
                }
                dst.rgba[(size_t(y) * size_t(dst.width) + size_t(x)) * 4 + size_t(c)] =
                        encode(sum / float(n), decode);
            }
        }
    }
    return dst;
}

// A texel index (an integer-valued float) wrapped into [0, size), in floating point so that huge
// UVs do not overflow the integer conversion; exact below 2^24 (integers there are exact floats,
// and a misrounded quotient is corrected by one period). Not fmod and a modulo per texel: they
// would be a large part of a textured sample's time.
int wrapTexel(float x, int size) {
    const float s = float(size);
    float w = x - s * std::floor(x * (1.0f / s));
    if (w >= s) w -= s;
    if (w < 0.0f) w += s;
    return w >= 0.0f && w < s ? int(w) : 0;
}

// Four channels of a texel as linear floats, in an SSE register where there is one (glm's vec4
// lerp is four scalar ones).
#if defined(__SSE2__)
using Texel = __m128;
[[gnu::always_inline]] inline Texel splat(float v) {
    return _mm_set1_ps(v);
}
// glm::mix's a·(1 − t) + b·t.
[[gnu::always_inline]] inline Texel lerp(Texel a, Texel b, Texel t) {
    return _mm_add_ps(_mm_mul_ps(a, _mm_sub_ps(_mm_set1_ps(1.0f), t)), _mm_mul_ps(b, t));
}
[[gnu::always_inline]] inline vec4 toVec4(Texel t) {
    alignas(16) float f[4];
    _mm_store_ps(f, t);
    return vec4(f[0], f[1], f[2], f[3]);
}
#else
using Texel = vec4;
inline Texel splat(float v) {
    return vec4(v);
}
inline Texel lerp(Texel a, Texel b, Texel t) {
    return glm::mix(a, b, t);
}
inline vec4 toVec4(Texel t) {
    return t;
}
#endif

// The texel's RGBA: rgb through `rgb` (the sRGB table, or the linear one), alpha always linear.
[[gnu::always_inline]] inline Texel decode(const uint8_t* p, const float* rgb, const float* linear) {
#if defined(__SSE2__)
    return _mm_setr_ps(rgb[p[0]], rgb[p[1]], rgb[p[2]], linear[p[3]]);
#else
    return vec4(rgb[p[0]], rgb[p[1]], rgb[p[2]], linear[p[3]]);
#endif
}

vec4 bilinear(const Texture::Level& level, vec2 uv, bool srgb) {
    const float fx = uv.x * float(level.width) - 0.5f;
    const float fy = uv.y * float(level.height) - 0.5f;
    const float x0 = std::floor(fx);
    const float y0 = std::floor(fy);
    const Texel tx = splat(fx - x0);
    const Texel ty = splat(fy - y0);
    const int width = level.width, height = level.height;
    // Inside the level (most lookups) the four texels are two pairs of neighbours, else they wrap.
    int ix, iy, ix1, iy1;
    if (x0 >= 0.0f && x0 < float(width - 1)) {
        ix = int(x0), ix1 = ix + 1;
    } else {
        ix = wrapTexel(x0, width), ix1 = ix + 1 == width ? 0 : ix + 1;
    }
    if (y0 >= 0.0f && y0 < float(height - 1)) {
        iy = int(y0), iy1 = iy + 1;
    } else {
        iy = wrapTexel(y0, height), iy1 = iy + 1 == height ? 0 : iy + 1;
    }
    const uint8_t* row0 = level.rgba.data() + size_t(iy) * size_t(width) * 4;
    const uint8_t* row1 = level.rgba.data() + size_t(iy1) * size_t(width) * 4;
    const DecodeTables& tables = decodeTables();
    const float* rgb = srgb ? tables.srgb.data() : tables.linear.data();
    const float* linear = tables.linear.data();
    const Texel a = decode(row0 + size_t(ix) * 4, rgb, linear);
    const Texel b = decode(row0 + size_t(ix1) * 4, rgb, linear);
    const Texel c = decode(row1 + size_t(ix) * 4, rgb, linear);
    const Texel d = decode(row1 + size_t(ix1) * 4, rgb, linear);
    return toVec4(lerp(lerp(a, b, tx), lerp(c, d, tx), ty));
}

}  // namespace

vec4 Texture::sample(vec2 uv, float lod) const {
    if (levels.empty()) return vec4(1.0f);
    if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = vec2(0.0f);
    const float maxLevel = float(levels.size() - 1);
    const float l = std::isfinite(lod) ? std::clamp(lod, 0.0f, maxLevel) : 0.0f;
    const int l0 = int(l);
    const int l1 = std::min(l0 + 1, int(levels.size()) - 1);
    const float t = l - float(l0);
    const vec4 a = bilinear(levels[size_t(l0)], uv, srgb);
    if (t <= 0.0f || l0 == l1) return a;
    return glm::mix(a, bilinear(levels[size_t(l1)], uv, srgb), t);
}

Texture makeTexture(std::string path, int width, int height, int channels, const uint8_t* pixels, bool srgb) {
    VCT_CHECK_GT(width, 0);
    VCT_CHECK_GT(height, 0);
    VCT_CHECK(channels >= 1 && channels <= 4);
    Texture tex;
    tex.path = std::move(path);
    tex.srgb = srgb;
    tex.fileChannels = channels;
    Texture::Level base;
    base.width = width;
    base.height = height;
    base.rgba.resize(size_t(width) * size_t(height) * 4);
    for (size_t i = 0; i < size_t(width) * size_t(height); ++i) {
        const uint8_t* s = pixels + i * size_t(channels);
        uint8_t* d = &base.rgba[i * 4];
        switch (channels) {
            case 1:
                d[0] = d[1] = d[2] = s[0], d[3] = 255;
                break;
            case 2:
                d[0] = d[1] = d[2] = s[0], d[3] = s[1];
                break;
            case 3:
                d[0] = s[0], d[1] = s[1], d[2] = s[2], d[3] = 255;
                break;
            default:
                d[0] = s[0], d[1] = s[1], d[2] = s[2], d[3] = s[3];
                break;
        }
    }
    tex.levels.push_back(std::move(base));
    tex.halfLog2Texels = 0.5f * std::log2(float(std::max(1, width * height)));
    while (tex.levels.back().width > 1 || tex.levels.back().height > 1)
        tex.levels.push_back(downsample(tex.levels.back(), srgb));
    return tex;
}

Result<Texture> loadTexture(const std::string& path, bool srgb) {
    int w = 0, h = 0, n = 0;
    stbi_uc* data = stbi_load(path.c_str(), &w, &h, &n, 0);
    if (!data)
        return Error{
                fmt::format("'{}': cannot read image ({})", path, printableReason(stbi_failure_reason()))};
    if (w <= 0 || h <= 0 || n < 1 || n > 4) {
        stbi_image_free(data);
        return Error{fmt::format("'{}': unsupported image ({}x{}, {} channels)", path, w, h, n)};
    }
    Texture tex = makeTexture(path, w, h, n, data, srgb);
    stbi_image_free(data);
    return tex;
}

}  // namespace vct
