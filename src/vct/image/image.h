// Images: linear RGB radiance in W/(m²·sr), row 0 at the top, x to the right.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "vct/core/math.h"
#include "vct/core/result.h"

namespace vct {

struct Image {
    int width = 0;
    int height = 0;
    std::vector<vec3> pixels;  // width * height, row-major, top row first

    Image() = default;
    Image(int w, int h, vec3 fill = vec3(0.0f)) : width(w), height(h), pixels(size_t(w) * size_t(h), fill) {}
    vec3& at(int x, int y) { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
    const vec3& at(int x, int y) const { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
};

struct WriteOptions {
    /// PNG only: pixel values are multiplied by 2^exposureEv, clamped to [0,1], sRGB-encoded.
    float exposureEv = 0.0f;
};

/// Writes a .png (8-bit sRGB) or .exr (RGB float32, linear, no exposure) chosen by the extension.
/// The file is written to a temporary name beside the target and renamed, so a failure leaves
/// no output and an existing file is only replaced by a complete one.
Status writeImage(const std::string& path, const Image& image, const WriteOptions& options = {});

struct ReadOptions {
    /// A file whose header claims more pixels is an error before they are allocated. The default is
    /// the largest image vct writes (16384², the limit of the scene's render block): 3 GiB of floats.
    int64_t maxPixels = int64_t(1) << 28;
};

/// Writes bytes to a temporary file beside `path` and renames it onto `path`: a failure leaves no
/// file and an existing one untouched (writeImage's path, for other outputs too). Errors name
/// the file.
Status writeFileAtomically(const std::string& path, std::span<const unsigned char> bytes);

/// Reads an .exr (linear) or an 8-bit image (.png/.jpg/.tga/.bmp/.hdr; 8-bit ones are linearized
/// from sRGB). Errors name the file.
Result<Image> readImage(const std::string& path, const ReadOptions& options = {});

}  // namespace vct
