// Image comparison metrics for validating renders against a reference. In every metric A is the
// image under test and B the reference; luminance Y is Rec.709 (luminance() in math.h). Non-finite
// pixels propagate into non-finite metrics rather than being skipped.
#pragma once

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

}  // namespace vct
