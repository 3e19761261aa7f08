// Textures: 8-bit RGBA images with a mip chain, sampled trilinearly with wrap-around (repeat)
// addressing. Colour textures are sRGB-encoded and decoded to linear when sampled; data maps
// (alpha masks, normal maps, metallic-roughness) are linear. UV (0,0) is the top-left texel,
// as in glTF; the OBJ loader flips v on load.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vct/core/math.h"
#include "vct/core/result.h"

namespace vct {

struct Texture {
    struct Level {
        int width = 0;
        int height = 0;
        std::vector<uint8_t> rgba;  // 4 bytes per texel, row-major, top row first
    };
    std::string path;
    bool srgb = true;      // rgb is sRGB-encoded (alpha never is)
    int fileChannels = 4;  // channels in the file (1 grey, 2 grey+alpha, 3 rgb, 4 rgba)
    std::vector<Level> levels;
    // ½·log2(width·height): the lod offset of a footprint measured in UV units (set by makeTexture,
    // as it is read for every textured hit).
    float halfLog2Texels = 0.0f;

    int width() const { return levels.empty() ? 0 : levels[0].width; }
    int height() const { return levels.empty() ? 0 : levels[0].height; }

    /// Linear RGBA at uv, lod = log2 of the footprint in level-0 texels (0 = finest).
    vec4 sample(vec2 uv, float lod) const;
};

/// Builds a texture from 8-bit pixels (channels 1..4, expanded to RGBA: grey → rgb, no alpha →
/// 255) and its mip chain (box filter, averaged in linear space for sRGB textures).
Texture makeTexture(std::string path, int width, int height, int channels, const uint8_t* pixels, bool srgb);

/// Reads an image file (png, jpg, tga, bmp, …) with stb_image. Errors name the file.
Result<Texture> loadTexture(const std::string& path, bool srgb);

}  // namespace vct
