#include "vct/image/metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

namespace vct {
namespace {

constexpr int kSsimWindow = 11;
constexpr double kSsimSigma = 1.5;
constexpr double kSsimK1 = 0.01;
constexpr double kSsimK2 = 0.03;
constexpr double kSsimRange = 1.0;  // L: display values lie in [0, 1]
constexpr double kRelMseEpsilon = 0.01;

// The circular Gaussian is separable, so the 2D window (and its truncation to a rectangle, once
// renormalized) is the outer product of two 1D windows.
std::vector<double> ssimTaps(int extent) {
    const int size = std::min(kSsimWindow, extent);
    const int first = (kSsimWindow - size) / 2;
    std::vector<double> taps(size_t(size), 0.0);
    double sum = 0.0;
    for (int i = 0; i < size; ++i) {
        const double d = double(first + i - kSsimWindow / 2);
        taps[size_t(i)] = std::exp(-d * d / (2.0 * kSsimSigma * kSsimSigma));
        sum += taps[size_t(i)];
    }
    for (double& t : taps) t /= sum;
    return taps;
}

std::vector<double> displayLuminance(const Image& image) {
    std::vector<double> v(image.pixels.size());
    for (size_t i = 0; i < v.size(); ++i)
        v[i] = double(linearToSrgb(glm::clamp(luminance(image.pixels[i]), 0.0f, 1.0f)));
    return v;
}

}  // namespace

double ssim(const Image& a, const Image& b) {
    VCT_CHECK_EQ(a.width, b.width);
    VCT_CHECK_EQ(a.height, b.height);
    VCT_CHECK_GT(a.width, 0);
    VCT_CHECK_GT(a.height, 0);
    const int width = a.width;
    const int height = a.height;
    const std::vector<double> x = displayLuminance(a);
    const std::vector<double> y = displayLuminance(b);
    const std::vector<double> tapsX = ssimTaps(width);
    const std::vector<double> tapsY = ssimTaps(height);
    const int kx = int(tapsX.size());
    const int ky = int(tapsY.size());
    const int outWidth = width - kx + 1;
    const int outHeight = height - ky + 1;
    const double c1 = (kSsimK1 * kSsimRange) * (kSsimK1 * kSsimRange);
    const double c2 = (kSsimK2 * kSsimRange) * (kSsimK2 * kSsimRange);

    // Horizontal passes of the five moments (x, y, x², y², xy) are kept for the last ky rows only,
    // so memory stays O(ky · width) for large renders.
    constexpr int kMoments = 5;
    std::vector<double> rows(size_t(ky) * kMoments * size_t(outWidth));
    const auto row = [&](int inputRow, int moment) {
        return rows.data() + (size_t(inputRow % ky) * kMoments + size_t(moment)) * size_t(outWidth);
    };

    double sum = 0.0;
    for (int iy = 0; iy < height; ++iy) {
        const double* px = x.data() + size_t(iy) * size_t(width);
        const double* py = y.data() + size_t(iy) * size_t(width);
        for (int ox = 0; ox < outWidth; ++ox) {
            std::array<double, kMoments> m{};
            for (int k = 0; k < kx; ++k) {
                const double w = tapsX[size_t(k)];
                const double vx = px[ox + k];
                const double vy = py[ox + k];
                m[0] += w * vx;
                m[1] += w * vy;
                m[2] += w * vx * vx;
                m[3] += w * vy * vy;
                m[4] += w * vx * vy;
            }
            for (int q = 0; q < kMoments; ++q) row(iy, q)[ox] = m[size_t(q)];
        }
        if (iy < ky - 1) continue;
        const int oy = iy - ky + 1;
        for (int ox = 0; ox < outWidth; ++ox) {
            std::array<double, kMoments> m{};
            for (int k = 0; k < ky; ++k)
                for (int q = 0; q < kMoments; ++q) m[size_t(q)] += tapsY[size_t(k)] * row(oy + k, q)[ox];
            const double muX = m[0];
            const double muY = m[1];
            const double varX = m[2] - muX * muX;
            const double varY = m[3] - muY * muY;
            const double covXY = m[4] - muX * muY;
            sum += ((2.0 * muX * muY + c1) * (2.0 * covXY + c2)) /
                   ((muX * muX + muY * muY + c1) * (varX + varY + c2));
        }
    }
    return sum / (double(outWidth) * double(outHeight));
}

Result<ImageMetrics> compareImages(const Image& a, const Image& b) {
    if (a.width != b.width || a.height != b.height)
        return Error{fmt::format("cannot compare images of different sizes: {}x{} vs {}x{} (reference)",
                                 a.width, a.height, b.width, b.height)};
    if (a.pixels.empty()) return Error{fmt::format("cannot compare empty images ({}x{})", a.width, a.height)};

    const double n = double(a.pixels.size());
    double sumYA = 0.0;
    double sumYB = 0.0;
    double sumAbsDY = 0.0;
    double sumRel = 0.0;
    double sumSq = 0.0;
    for (size_t i = 0; i < a.pixels.size(); ++i) {
        const vec3 pa = a.pixels[i];
        const vec3 pb = b.pixels[i];
        const double ya = luminance(pa);
        const double yb = luminance(pb);
        sumYA += ya;
        sumYB += yb;
        sumAbsDY += std::abs(ya - yb);
        for (int c = 0; c < 3; ++c) {
            const double d = double(pa[c]) - double(pb[c]);
            sumSq += d * d;
            sumRel += d * d / (double(pb[c]) * double(pb[c]) + kRelMseEpsilon);
        }
    }
    const double meanYA = sumYA / n;
    const double meanYB = sumYB / n;
    const double mae = sumAbsDY / n;
    constexpr double kInf = std::numeric_limits<double>::infinity();

    ImageMetrics m;
    // A black reference has no energy to be relative to: only an equally black A matches it.
    if (meanYB != 0.0) {
        m.energyRatio = meanYA / meanYB;
        m.maeRel = mae / meanYB;
    } else {
        m.energyRatio = meanYA == 0.0 ? 1.0 : kInf;
        m.maeRel = mae == 0.0 ? 0.0 : kInf;
    }
    m.relMse = sumRel / (3.0 * n);
    m.rmse = std::sqrt(sumSq / (3.0 * n));
    m.ssim = ssim(a, b);
    m.meanA = meanYA;
    m.meanB = meanYB;
    return m;
}

Image subtract(const Image& a, const Image& b) {
    VCT_CHECK_EQ(a.width, b.width);
    VCT_CHECK_EQ(a.height, b.height);
    Image out(a.width, a.height);
    for (size_t i = 0; i < out.pixels.size(); ++i) out.pixels[i] = a.pixels[i] - b.pixels[i];
    return out;
}

Image boxDownsample(const Image& image, int factor) {
    VCT_CHECK_GE(factor, 1);
    VCT_CHECK_LE(factor, std::min(image.width, image.height));
    Image out(image.width / factor, image.height / factor);
    const float scale = 1.0f / float(factor * factor);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            vec3 sum(0.0f);
            for (int dy = 0; dy < factor; ++dy)
                for (int dx = 0; dx < factor; ++dx) sum += image.at(x * factor + dx, y * factor + dy);
            out.at(x, y) = sum * scale;
        }
    return out;
}

namespace {

// box5 residual |v − box5(v)| of a row-major width×height plane, for the pixels at least 2 from
// every border (others: NaN). Summed-area table in double, so sums are exact enough for any size.
std::vector<double> box5Residual(const std::vector<double>& v, int width, int height) {
    const size_t w1 = size_t(width) + 1;
    std::vector<double> sat(w1 * (size_t(height) + 1), 0.0);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            sat[size_t(y + 1) * w1 + size_t(x + 1)] =
                    v[size_t(y) * size_t(width) + size_t(x)] + sat[size_t(y) * w1 + size_t(x + 1)] +
                    sat[size_t(y + 1) * w1 + size_t(x)] - sat[size_t(y) * w1 + size_t(x)];
    std::vector<double> r(v.size(), std::numeric_limits<double>::quiet_NaN());
    for (int y = 2; y + 2 < height; ++y)
        for (int x = 2; x + 2 < width; ++x) {
            const size_t x0 = size_t(x - 2), x1 = size_t(x + 3), y0 = size_t(y - 2), y1 = size_t(y + 3);
            const double sum = sat[y1 * w1 + x1] - sat[y0 * w1 + x1] - sat[y1 * w1 + x0] + sat[y0 * w1 + x0];
            const size_t i = size_t(y) * size_t(width) + size_t(x);
            r[i] = std::abs(v[i] - sum / 25.0);
        }
    return r;
}

std::vector<double> luminancePlane(const Image& image) {
    std::vector<double> v(image.pixels.size());
    for (size_t i = 0; i < v.size(); ++i) v[i] = double(luminance(image.pixels[i]));
    return v;
}

}  // namespace

Grain indirectGrain(const Image& indirect, const Image& direct) {
    VCT_CHECK_EQ(indirect.width, direct.width);
    VCT_CHECK_EQ(indirect.height, direct.height);
    const int w = indirect.width, h = indirect.height;
    const std::vector<double> yi = luminancePlane(indirect), yd = luminancePlane(direct);
    double meanD = 0.0;
    for (double v : yd) meanD += v;
    if (!yd.empty()) meanD /= double(yd.size());
    const double threshold = kGrainEdgeThreshold * meanD;
    const std::vector<double> ri = box5Residual(yi, w, h), rd = box5Residual(yd, w, h);
    double sumResidual = 0.0, sumI = 0.0;
    Grain g;
    for (size_t i = 0; i < ri.size(); ++i) {
        if (!(rd[i] < threshold)) continue;  // an edge, or the border (NaN)
        sumResidual += ri[i];
        sumI += yi[i];
        ++g.pixels;
    }
    if (g.pixels == 0) {
        g.grain = g.meanIndirect = std::numeric_limits<double>::quiet_NaN();
        return g;
    }
    g.meanIndirect = sumI / double(g.pixels);
    if (sumI != 0.0)
        g.grain = sumResidual / sumI;
    else
        g.grain = sumResidual == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
    return g;
}

Image signedDifferenceImage(const Image& diff, double scale) {
    VCT_CHECK(scale > 0.0 && std::isfinite(scale));
    Image out(diff.width, diff.height);
    for (size_t i = 0; i < out.pixels.size(); ++i) {
        const double t = std::clamp(double(luminance(diff.pixels[i])) / scale, -1.0, 1.0);
        out.pixels[i] = vec3(float(std::max(t, 0.0)), 0.0f, float(std::max(-t, 0.0)));
    }
    return out;
}

Image sideBySide(std::span<const Image> images, int gap, vec3 gapColor) {
    VCT_CHECK(!images.empty());
    VCT_CHECK_GE(gap, 0);
    int width = gap * int(images.size() - 1), height = 0;
    for (const Image& im : images) {
        width += im.width;
        height = std::max(height, im.height);
    }
    Image out(width, height, gapColor);
    int x0 = 0;
    for (const Image& im : images) {
        for (int y = 0; y < im.height; ++y)
            for (int x = 0; x < im.width; ++x) out.at(x0 + x, y) = im.at(x, y);
        x0 += im.width + gap;
    }
    return out;
}

}  // namespace vct
