#include "vct/image/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace vct {
namespace {

// A textured image in [0, 0.8] so that SSIM sees structure and stays inside the clamp of its
// display mapping.
Image texture(int w, int h, unsigned seed = 1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> jitter(0.0f, 0.2f);
    Image image(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float s = 0.3f + 0.25f * std::sin(0.3f * float(x)) * std::cos(0.2f * float(y));
            image.at(x, y) = vec3(s + jitter(rng), s, 0.6f - s + jitter(rng));
        }
    return image;
}

Image addNoise(const Image& image, float sigma, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0.0f, sigma);
    Image out = image;
    for (vec3& p : out.pixels) p += vec3(noise(rng), noise(rng), noise(rng));
    return out;
}

ImageMetrics compare(const Image& a, const Image& b) {
    Result<ImageMetrics> m = compareImages(a, b);
    EXPECT_TRUE(m.ok()) << m.error().message;
    return *m;
}

TEST(MetricsTest, IdenticalImagesArePerfect) {
    // Every term of every metric cancels exactly; 1e-6 only allows for the summation order.
    const Image a = texture(40, 30);
    const ImageMetrics m = compare(a, a);
    EXPECT_NEAR(m.energyRatio, 1.0, 1e-6);
    EXPECT_NEAR(m.maeRel, 0.0, 1e-6);
    EXPECT_NEAR(m.relMse, 0.0, 1e-6);
    EXPECT_NEAR(m.rmse, 0.0, 1e-6);
    EXPECT_NEAR(m.ssim, 1.0, 1e-6);
}

TEST(MetricsTest, DoubledImageHasTwiceTheEnergy) {
    // Y is linear, so Y(2B) = 2 Y(B): the ratio is 2 and |Y(A) - Y(B)| = Y(B) gives maeRel 1.
    // Scaling by 2 is exact in float, so only double rounding of the sums remains.
    const Image b = texture(32, 32);
    Image a = b;
    for (vec3& p : a.pixels) p *= 2.0f;
    const ImageMetrics m = compare(a, b);
    EXPECT_NEAR(m.energyRatio, 2.0, 1e-9);
    EXPECT_NEAR(m.maeRel, 1.0, 1e-9);
    EXPECT_LT(m.ssim, 1.0);
}

TEST(MetricsTest, ConstantOffsetGivesAnalyticErrors) {
    // B = 0.5 everywhere, A = B + 0.1: every channel differs by 0.1, so rmse = 0.1,
    // relMse = 0.1² / (0.5² + 0.01), and the luminance weights sum to 1, so maeRel = 0.1 / 0.5.
    // The tolerance covers 0.6f - 0.5f not being exactly 0.1 in float (~1e-8).
    const Image b(20, 20, vec3(0.5f));
    const Image a(20, 20, vec3(0.6f));
    const ImageMetrics m = compare(a, b);
    EXPECT_NEAR(m.rmse, 0.1, 1e-6);
    EXPECT_NEAR(m.relMse, 0.01 / 0.26, 1e-6);
    EXPECT_NEAR(m.maeRel, 0.2, 1e-6);
    EXPECT_NEAR(m.energyRatio, 1.2, 1e-6);
}

TEST(MetricsTest, SsimOfConstantImagesMatchesTheLuminanceTerm) {
    // With no variance the contrast-structure term is c2 / c2 = 1, so SSIM reduces to
    // (2 va vb + c1) / (va² + vb² + c1) on the display values. Those are computed in float, and
    // the compiler may contract linearToSrgb differently here and in the library (FMA), so the
    // tolerance allows a few float ulps (~1e-7) of va and vb.
    const Image a(16, 16, vec3(0.2f));
    const Image b(16, 16, vec3(0.5f));
    const double va = linearToSrgb(luminance(vec3(0.2f)));
    const double vb = linearToSrgb(luminance(vec3(0.5f)));
    const double c1 = 0.01 * 0.01;
    EXPECT_NEAR(compare(a, b).ssim, (2.0 * va * vb + c1) / (va * va + vb * vb + c1), 1e-6);
}

// Straight from Wang et al. 2004: a 2D circular Gaussian window (not the separable passes the
// library uses), cut to the image where it is shorter than 11 pixels, renormalized.
double directSsim(const Image& a, const Image& b) {
    const auto display = [](vec3 c) { return double(linearToSrgb(glm::clamp(luminance(c), 0.0f, 1.0f))); };
    const int kx = std::min(11, a.width);
    const int ky = std::min(11, a.height);
    const int x0 = (11 - kx) / 2;
    const int y0 = (11 - ky) / 2;
    std::vector<double> w(size_t(kx * ky));
    double total = 0.0;
    for (int j = 0; j < ky; ++j)
        for (int i = 0; i < kx; ++i) {
            const double dx = x0 + i - 5;
            const double dy = y0 + j - 5;
            w[size_t(j * kx + i)] = std::exp(-(dx * dx + dy * dy) / (2.0 * 1.5 * 1.5));
            total += w[size_t(j * kx + i)];
        }
    for (double& v : w) v /= total;
    const double c1 = 0.01 * 0.01;
    const double c2 = 0.03 * 0.03;
    double sum = 0.0;
    int count = 0;
    for (int py = 0; py + ky <= a.height; ++py)
        for (int px = 0; px + kx <= a.width; ++px) {
            double mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
            for (int j = 0; j < ky; ++j)
                for (int i = 0; i < kx; ++i) {
                    const double wt = w[size_t(j * kx + i)];
                    const double x = display(a.at(px + i, py + j));
                    const double y = display(b.at(px + i, py + j));
                    mx += wt * x;
                    my += wt * y;
                    sxx += wt * x * x;
                    syy += wt * y * y;
                    sxy += wt * x * y;
                }
            const double vx = sxx - mx * mx;
            const double vy = syy - my * my;
            const double cxy = sxy - mx * my;
            sum += (2 * mx * my + c1) * (2 * cxy + c2) / ((mx * mx + my * my + c1) * (vx + vy + c2));
            ++count;
        }
    return sum / count;
}

TEST(MetricsTest, SsimMatchesTheDirectWindowedDefinition) {
    // The library filters separably with a rolling row buffer; the definition sums a 2D window at
    // every valid position. Both are double sums of the same terms in a different order, so they
    // agree to rounding (1e-12), for full windows and for windows cut to short axes.
    for (const auto& [w, h] : {std::pair{29, 17}, std::pair{11, 11}, std::pair{7, 23}, std::pair{30, 4}}) {
        const Image b = texture(w, h, 8);
        const Image a = addNoise(b, 0.05f, 9);
        EXPECT_NEAR(compare(a, b).ssim, directSsim(a, b), 1e-12) << w << "x" << h;
    }
}

TEST(MetricsTest, SsimDecreasesAsNoiseGrows) {
    // More noise means less structural similarity; each step of σ is large enough that the
    // ordering is not a sampling accident.
    const Image b = texture(64, 48);
    double previous = 1.0;
    for (const float sigma : {0.01f, 0.03f, 0.1f, 0.3f}) {
        const double s = compare(addNoise(b, sigma, 5), b).ssim;
        EXPECT_LT(s, previous) << "sigma " << sigma;
        previous = s;
    }
    EXPECT_LT(previous, 0.5);  // σ = 0.3 on values around 0.3 leaves little structure
}

TEST(MetricsTest, SsimIsSymmetric) {
    // The SSIM formula is symmetric in its arguments and both images get the same mapping, so
    // swapping them may change nothing but rounding.
    const Image a = texture(30, 25, 1);
    const Image b = addNoise(texture(30, 25, 2), 0.05f, 3);
    EXPECT_NEAR(compare(a, b).ssim, compare(b, a).ssim, 1e-12);
}

TEST(MetricsTest, SsimWorksOnImagesSmallerThanTheWindow) {
    // The window is cut to the image along short axes, so tiny images still give 1 for identical
    // inputs and less than 1 for noisy ones.
    for (const auto& [w, h] : {std::pair{5, 5}, std::pair{1, 20}, std::pair{20, 3}, std::pair{1, 1}}) {
        const Image a = texture(w, h);
        EXPECT_NEAR(compare(a, a).ssim, 1.0, 1e-6) << w << "x" << h;
        if (w * h > 1) {
            EXPECT_LT(compare(addNoise(a, 0.1f, 4), a).ssim, 1.0) << w << "x" << h;
        }
    }
}

TEST(MetricsTest, SizeMismatchIsAnErrorNamingBothSizes) {
    Result<ImageMetrics> m = compareImages(Image(64, 48), Image(32, 32));
    ASSERT_FALSE(m.ok());
    EXPECT_NE(m.error().message.find("64x48"), std::string::npos) << m.error().message;
    EXPECT_NE(m.error().message.find("32x32"), std::string::npos) << m.error().message;
}

TEST(MetricsTest, EmptyImagesAreAnError) {
    EXPECT_FALSE(compareImages(Image(), Image()).ok());
}

TEST(MetricsTest, BlackReferenceIsDefined) {
    // A black reference has no energy to divide by: black matches it (ratio 1, no error), any
    // light does not (infinite ratio), as documented in metrics.h.
    const Image black(8, 8);
    const ImageMetrics same = compare(black, black);
    EXPECT_EQ(same.energyRatio, 1.0);
    EXPECT_EQ(same.maeRel, 0.0);
    const ImageMetrics lit = compare(Image(8, 8, vec3(0.1f)), black);
    EXPECT_EQ(lit.energyRatio, std::numeric_limits<double>::infinity());
    EXPECT_EQ(lit.maeRel, std::numeric_limits<double>::infinity());
}

TEST(MetricsTest, SubtractIsPerPixel) {
    // Float subtraction of these values is exact, so the difference is compared exactly.
    Image a(2, 1);
    a.at(0, 0) = vec3(1.0f, 2.0f, 3.0f);
    a.at(1, 0) = vec3(0.5f);
    Image b(2, 1);
    b.at(0, 0) = vec3(0.25f, 2.0f, 4.0f);
    b.at(1, 0) = vec3(0.0f);
    const Image d = subtract(a, b);
    ASSERT_EQ(d.width, 2);
    ASSERT_EQ(d.height, 1);
    EXPECT_EQ(d.at(0, 0), vec3(0.75f, 0.0f, -1.0f));
    EXPECT_EQ(d.at(1, 0), vec3(0.5f));
}

TEST(MetricsDeathTest, SubtractChecksSizes) {
    // Mismatched sizes here are a bug in the caller, so they abort rather than return an Error.
    EXPECT_DEATH(subtract(Image(2, 2), Image(3, 2)), "CHECK");
}

TEST(MetricsTest, BoxDownsampleAveragesBlocksAndDropsPartialOnes) {
    // 10×7 by 3: 3×2 blocks; the last column and row do not fill a block and are dropped.
    Image image(10, 7);
    for (int y = 0; y < 7; ++y)
        for (int x = 0; x < 10; ++x) image.at(x, y) = vec3(float(x), float(y), float(x * y));
    const Image d = boxDownsample(image, 3);
    ASSERT_EQ(d.width, 3);
    ASSERT_EQ(d.height, 2);
    for (int by = 0; by < 2; ++by)
        for (int bx = 0; bx < 3; ++bx) {
            // The mean of x over 3 columns is the middle one; of x·y, the product of the middles.
            const float mx = float(3 * bx + 1), my = float(3 * by + 1);
            EXPECT_FLOAT_EQ(d.at(bx, by).x, mx);
            EXPECT_FLOAT_EQ(d.at(bx, by).y, my);
            EXPECT_FLOAT_EQ(d.at(bx, by).z, mx * my);
        }
    // Factor 1 is the identity.
    const Image same = boxDownsample(image, 1);
    EXPECT_EQ(same.pixels, image.pixels);
}

}  // namespace
}  // namespace vct
