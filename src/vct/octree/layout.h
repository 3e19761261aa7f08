// The sparse voxel octree's data layout, written once for the CPU passes and the GPU kernels
// (paper §4.1, GigaVoxels [CNLE09]): a node pool of 2×2×2 node tiles and a brick pool of 3×3×3
// bricks whose samples sit at the node's corners — the corners of its 8 children — so that
// trilinear interpolation inside a node never needs a neighbour's brick.
//
// Everything here is plain data in flat arrays (no pointers), so a GPU can take the arrays as
// they are. Levels count from 0 (the root, the whole voxel region) to the leaf level; a node at
// level L has integer coordinates in [0, 2^L)³ and its Morton key interleaves them.
#pragma once

#include <cstddef>
#include <cstdint>

#include "vct/core/half.h"

namespace vct::svo {

inline constexpr uint32_t kNull = 0xFFFFFFFFu;

/// A node: the index of the first node of its child tile (children c = x + 2y + 4z follow it), or
/// kNull for a node without children; and the index of its brick, or kNull for empty space.
struct Node {
    uint32_t children = kNull;
    uint32_t brick = kNull;
};
static_assert(sizeof(Node) == 8, "the node word pair is two 32-bit words");

inline constexpr int kTileNodes = 8;
inline constexpr int kBrickWidth = 3;
inline constexpr int kBrickSamples = kBrickWidth * kBrickWidth * kBrickWidth;
static_assert(kBrickSamples == 27);

/// Child c of a tile: bit 0 = +x half, bit 1 = +y, bit 2 = +z.
inline constexpr uint32_t childIndex(uint32_t x, uint32_t y, uint32_t z) {
    return x | (y << 1) | (z << 2);
}

/// Sample (x, y, z) ∈ {0,1,2}³ of a brick: x fastest. Sample (0,0,0) is the node's min corner,
/// (2,2,2) its max corner, (1,1,1) its centre; neighbouring nodes share their face samples.
inline constexpr uint32_t brickSampleOffset(uint32_t x, uint32_t y, uint32_t z) {
    return x + 3 * y + 9 * z;
}
inline constexpr size_t brickSampleIndex(uint32_t brick, uint32_t offset) {
    return size_t(brick) * kBrickSamples + offset;
}

/// The six face directions, in the order of the anisotropic values.
enum Face : uint32_t { kNegX = 0, kPosX = 1, kNegY = 2, kPosY = 3, kNegZ = 4, kPosZ = 5 };
inline constexpr int kFaces = 6;

/// Voxel attributes, per brick sample, stored as IEEE binary16 halves (core/half.h: a 16-bit float
/// texture's texels, unpackHalf2x16 in GLSL; 2⁻¹¹ relative precision, magnitudes clamped to
/// 65504). Colour-like values are premultiplied by opacity, so empty space is zero and filtering is
/// a plain weighted sum; directions (normal, light direction) are opacity-weighted sums: divide by
/// opacity to read the averaged, non-normalized direction (its length says how spread it is).
///
/// The attributes are grouped into records by who reads them together, one flat array per record
/// (on a GPU, one 3D texture of RGBA16F texels per 4 halves): every cone lookup reads a
/// SurfaceRecord; an isotropic lookup (the leaves, isotropic octrees) also a LightRecord; colour
/// (its own array of Half3, kept only where asked for: OctreeOptions::color) only the filter and
/// the voxel view. A lookup's pair of x-neighbours
/// is then 2 records of 16 bytes, two loads, where one array per attribute would take 6 (the
/// lookups' instructions are their time). Unused halves are zero.
struct SurfaceRecord {
    Half opacity;
    Half3 normal;    // opacity × averaged unit normal
    Half3 lightDir;  // opacity × averaged unit direction towards the light (light injection)
    Half unused;
    friend bool operator==(const SurfaceRecord&, const SurfaceRecord&) = default;
};
static_assert(sizeof(SurfaceRecord) == 16);

struct LightRecord {
    Half3 radiance;  // opacity × outgoing diffuse radiance, W/(m²·sr) (light injection)
    Half3 emission;  // opacity × emission, W/(m²·sr)
    Half unused[2];
    friend bool operator==(const LightRecord&, const LightRecord&) = default;
};
static_assert(sizeof(LightRecord) == 16);

/// Anisotropic inner levels: per sample and per face direction, the values seen looking along
/// that direction (composited front to back), for the attributes that cones composite: opacity
/// and radiance in one record (one RGBA16F texel) that a lookup reads for 3 faces; emission in an
/// array of Half3; and, only where asked for (OctreeOptions::color: the voxel view; no cone reads
/// it), the colour in another.
struct OpacityRadiance {
    Half opacity;
    Half3 radiance;
    friend bool operator==(const OpacityRadiance&, const OpacityRadiance&) = default;
};
static_assert(sizeof(OpacityRadiance) == 8);

/// Bytes per sample: isotropic (all levels), and per face of an inner sample; the optional colour
/// adds kColorBytes to each.
inline constexpr size_t kSampleBytes = sizeof(SurfaceRecord) + sizeof(LightRecord);
inline constexpr size_t kDirectionalSampleBytes = sizeof(OpacityRadiance) + sizeof(Half3);
inline constexpr size_t kColorBytes = sizeof(Half3);
static_assert(kSampleBytes == 32 && kDirectionalSampleBytes == 14 && kColorBytes == 6);

/// Index of direction `face` of sample `offset` of inner brick `brick` in the anisotropic arrays.
inline constexpr size_t directionalIndex(uint32_t brick, uint32_t face, uint32_t offset) {
    return (size_t(brick) * kFaces + face) * kBrickSamples + offset;
}

}  // namespace vct::svo
