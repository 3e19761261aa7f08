// Image comparison metrics for validating renders against a reference. In every metric A is the
// image under test and B the reference; luminance Y is Rec.709 (luminance() in math.h). Non-finite
// pixels propagate into non-finite metrics rather than being skipped.
#pragma once

#include <cstddef>
#include <span>

#include "vct/core/result.h"
#include "vct/image/image.h"

namespace vct {

struct ImageMetrics {
    /// mean Y(A) / mean Y(B): 1 when A carries the reference's total energy. When mean Y(B) is 0 it
    /// is 1 if mean Y(A) is 0 too, else +inf.
    double energyRatio = 1.0;
    /// mean |Y(A) - Y(B)| / mean Y(B), dimensionless. When mean Y(B) is 0 it is 0 if A equals B in
    /// luminance, else +inf.
    double maeRel = 0.0;
    /// Mean over pixels and the 3 RGB channels of (A - B)² / (B² + 0.01); the 0.01 (in squared
    /// radiance units) keeps dark reference pixels from dominating.
    double relMse = 0.0;
    /// sqrt(mean over pixels and channels of (A - B)²), in W/(m²·sr).
    double rmse = 0.0;
    /// Mean SSIM (Wang, Bovik, Sheikh, Simoncelli 2004) of the display luminances
    /// v = linearToSrgb(clamp(Y, 0, 1)): SSIM's constants assume a bounded range (L = 1), so both
    /// images get this same fixed mapping. 11×11 Gaussian window, σ = 1.5, K1 = 0.01, K2 = 0.03,
    /// averaged over the window positions that lie fully inside the image. Along an axis shorter
    /// than 11 pixels the window is cut to the image's extent (central taps) and renormalized.
    /// In [-1, 1]; 1 means structurally identical.
    double ssim = 1.0;
    /// mean Y(A) and mean Y(B), W/(m²·sr).
    double meanA = 0.0;
    double meanB = 0.0;
};

/// Compares A against the reference B. Errors if the sizes differ (the message names both sizes)
/// or the images are empty.
Result<ImageMetrics> compareImages(const Image& a, const Image& b);

/// Mean SSIM of A and B as defined for ImageMetrics::ssim. Sizes must be equal and non-zero (CHECK).
double ssim(const Image& a, const Image& b);

/// Per-pixel a - b (e.g. the indirect part of a render: full minus direct). Sizes must be equal
/// (CHECK). Values may be negative.
Image subtract(const Image& a, const Image& b);

/// The mean of every factor×factor block of pixels (a partial block at the right or bottom edge
/// is dropped): compares renders at a scale where a noisy reference's per-pixel noise averages
/// out. factor ≥ 1 and at most the image's width and height (CHECK).
Image boxDownsample(const Image& image, int factor);

/// Grain: the high-frequency part of an indirect image I on smooth surfaces, where a smooth
/// render should be smooth too (noise, blotches, banding of a few pixels' scale):
///
///     grain = mean over S of |Y(I) − box5(Y(I))|  /  mean over S of Y(I)
///
/// with box5 the mean of the 25 pixels of the 5×5 window centred on a pixel (the pixel itself
/// included), Y the Rec.709 luminance, and S the smooth pixels: those whose 5×5 window lies inside
/// the image (at least 2 pixels from every border) and has no edge of the direct image D, that is
/// whose direct box5 residual |Y(D) − box5(Y(D))| is under kGrainEdgeThreshold (1 %) of the mean
/// Y(D) over the whole image (the pixel's own residual is the test: a silhouette, a crease or a
/// shadow boundary of D anywhere in the window makes it large, short of contrived symmetric
/// patterns). A linear gradient leaves it 0 (the box mean of a linear function is its centre
/// value), so smoothly shaded surfaces count as smooth. The threshold is relative to the whole
/// image's mean: a texture in a dim part of D may pass it, and then counts as grain of I wherever
/// I carries it too (as an albedo texture does). A checkerboard of amplitude
/// a about m (m ± a) has grain (24/25)·a/m: the window holds 13 pixels of one sign and 12 of the
/// other.
///
/// Units: I and D in W/(m²·sr) (I may be negative, as a difference of renders is); grain is
/// dimensionless. Where S is empty (an image under 5×5, a black or everywhere-edged D) the grain is
/// NaN; where the mean of Y(I) over S is 0 it is 0 if every residual is 0, else +inf (as
/// ImageMetrics does for a black reference). Sizes must be equal (CHECK).
inline constexpr double kGrainEdgeThreshold = 0.01;
struct Grain {
    double grain = 0.0;
    double meanIndirect = 0.0;  // mean Y(I) over S, W/(m²·sr)
    size_t pixels = 0;          // the size of S
};
Grain indirectGrain(const Image& indirect, const Image& direct);

/// A picture of the signed luminance difference d = Y(diff) per pixel (e.g. the indirect light of
/// A minus that of B): red where d > 0 (A too bright), blue where d < 0 (A too dark), black where
/// they agree; the channel is |d| / scale, clamped to 1, so a pixel is saturated where A is off
/// by `scale` or more (e.g. the reference's mean indirect light). In linear radiance units, as
/// writeImage expects (a PNG sRGB-encodes it). scale must be > 0 and finite (CHECK).
Image signedDifferenceImage(const Image& diff, double scale);

/// The images side by side, left to right, separated by `gap` columns of `gapColor`, top-aligned;
/// a shorter image is padded below with gapColor. At least one image (CHECK).
Image sideBySide(std::span<const Image> images, int gap = 0, vec3 gapColor = vec3(1.0f));

}  // namespace vct
