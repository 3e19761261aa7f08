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

// Grey m + a·(−1)^(x+y): a checkerboard of amplitude a about m.
Image checkerboard(int w, int h, float m, float a) {
    Image image(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) image.at(x, y) = vec3((x + y) % 2 == 0 ? m + a : m - a);
    return image;
}

// The smooth pixels of a w×h image with no edge: those at least 2 from every border.
size_t interior(int w, int h) {
    return size_t(w - 4) * size_t(h - 4);
}

TEST(GrainTest, ConstantIndirectLightHasNoGrain) {
    // box5 of a constant is the constant: every residual is 0 up to the rounding of 25 equal
    // summands (1e-12 relative), and every pixel with a full window is smooth (D is constant).
    const Grain g = indirectGrain(Image(20, 16, vec3(0.3f)), Image(20, 16, vec3(0.5f)));
    EXPECT_EQ(g.pixels, interior(20, 16));
    EXPECT_NEAR(g.grain, 0.0, 1e-12);
    EXPECT_NEAR(g.meanIndirect, double(luminance(vec3(0.3f))), 1e-9);
}

TEST(GrainTest, CheckerboardHasTheClosedFormGrain) {
    // A 5×5 window of a checkerboard holds 13 pixels of the centre's sign and 12 of the other, so
    // box5 = m ± a/25 and |I − box5(I)| = (24/25)·a at every pixel; over an even number of smooth
    // pixels the mean of I is m. Grain = (24/25)·a/m. Grey pixels: Y = v to float rounding of the
    // Rec.709 weights (~1e-7), hence the 1e-6 tolerance.
    for (const auto& [m, a] : {std::pair{0.5f, 0.1f}, std::pair{2.0f, 1.5f}, std::pair{0.01f, 0.001f}}) {
        const Grain g = indirectGrain(checkerboard(24, 18, m, a), Image(24, 18, vec3(1.0f)));
        EXPECT_EQ(g.pixels, interior(24, 18));
        EXPECT_NEAR(g.grain, 24.0 / 25.0 * double(a) / double(m), 1e-6 * (1.0 + double(a / m)))
                << m << " " << a;
    }
}

TEST(GrainTest, GrainScalesWithTheNoiseAmplitude) {
    // Relative to the mean: doubling the amplitude doubles the grain, scaling the whole image
    // leaves it (both exact up to float rounding of the pixel values).
    const Image d(16, 16, vec3(1.0f));
    const double g1 = indirectGrain(checkerboard(16, 16, 0.4f, 0.05f), d).grain;
    EXPECT_NEAR(indirectGrain(checkerboard(16, 16, 0.4f, 0.1f), d).grain, 2.0 * g1, 1e-6);
    EXPECT_NEAR(indirectGrain(checkerboard(16, 16, 4.0f, 0.5f), d).grain, g1, 1e-6);
}

TEST(GrainTest, PixelsNearAnEdgeOfTheDirectImageAreLeftOut) {
    // D steps from 0.2 to 1.0 between columns 15 and 16, and so does I (0.1 to 0.4): an edge,
    // structure rather than grain. The windows of columns 14..17 straddle it, so their direct
    // residual is at least 0.8/5 = 0.16, far over 1 % of D's mean (~0.006): those 4 columns are
    // left out, and every pixel left sees a constant I: grain 0 (to rounding).
    const int w = 32, h = 20;
    Image d(w, h), i(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            d.at(x, y) = vec3(x < 16 ? 0.2f : 1.0f);
            i.at(x, y) = vec3(x < 16 ? 0.1f : 0.4f);
        }
    const Grain g = indirectGrain(i, d);
    EXPECT_EQ(g.pixels, size_t(w - 4 - 4) * size_t(h - 4));
    EXPECT_NEAR(g.grain, 0.0, 1e-9);
    // The same I over a direct image without the edge counts the step's residual as grain: the
    // four columns have residuals of 0.3·(1, 2, 2, 1)/5 (one-sided: well over 0.01).
    EXPECT_GT(indirectGrain(i, Image(w, h, vec3(0.6f))).grain, 0.01);
}

TEST(GrainTest, AnEdgeIsADirectResidualOfOnePercentOfTheMeanOrMore) {
    // D = 1 left of column 16 and 1 + δ from it on. The straddling columns 14..17 have residuals
    // δ·(1, 2, 2, 1)/5 and the threshold is 1 % of D's mean (1 + δ/2). δ = 0.02: at most 0.008,
    // under 0.0101, so nothing is an edge; δ = 0.1: at least 0.02, over 0.0105, so the four
    // columns are edges. Far from the equality either way.
    const int w = 32, h = 12;
    for (const auto& [delta, edgeColumns] : {std::pair{0.02f, 0}, std::pair{0.1f, 4}}) {
        Image d(w, h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) d.at(x, y) = vec3(x < 16 ? 1.0f : 1.0f + delta);
        EXPECT_EQ(indirectGrain(Image(w, h, vec3(0.5f)), d).pixels,
                  size_t(w - 4 - edgeColumns) * size_t(h - 4))
                << delta;
    }
}

TEST(GrainTest, ALinearGradientOfTheDirectImageIsNoEdge) {
    // The box mean of a linear function is its centre value: a smoothly shaded surface is smooth.
    // D = 0.1 + 0.03·x + 0.02·y has a residual of float rounding only (< 1e-6 ≪ 1 % of its mean),
    // so every interior pixel counts and the checkerboard's grain is the closed form.
    const int w = 22, h = 14;
    Image d(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) d.at(x, y) = vec3(0.1f + 0.03f * float(x) + 0.02f * float(y));
    const Grain g = indirectGrain(checkerboard(w, h, 0.5f, 0.05f), d);
    EXPECT_EQ(g.pixels, interior(w, h));
    EXPECT_NEAR(g.grain, 24.0 / 25.0 * 0.1, 1e-6);
}

TEST(GrainTest, UndefinedCasesAreDocumentedValues) {
    // No smooth pixel (a black D, whose threshold is 0; an image under 5×5): NaN. A zero mean over
    // the smooth pixels: +inf when there is any residual (a checkerboard about 0), 0 when there is none.
    EXPECT_TRUE(std::isnan(indirectGrain(checkerboard(16, 16, 0.5f, 0.1f), Image(16, 16)).grain));
    EXPECT_EQ(indirectGrain(checkerboard(16, 16, 0.5f, 0.1f), Image(16, 16)).pixels, 0u);
    EXPECT_TRUE(std::isnan(indirectGrain(Image(4, 9, vec3(1.0f)), Image(4, 9, vec3(1.0f))).grain));
    const Image d(16, 16, vec3(1.0f));
    EXPECT_EQ(indirectGrain(checkerboard(16, 16, 0.0f, 0.1f), d).grain,
              std::numeric_limits<double>::infinity());
    EXPECT_EQ(indirectGrain(Image(16, 16), d).grain, 0.0);
}

TEST(SignedDifferenceTest, RedWhereABrighterBlueWhereDarkerSaturatedAtTheScale) {
    // The channel is |Y(d)| / scale clamped to 1; grey differences have Y = d to float rounding.
    Image diff(4, 1);
    diff.at(0, 0) = vec3(0.25f);
    diff.at(1, 0) = vec3(-0.125f);
    diff.at(2, 0) = vec3(3.0f);  // beyond the scale: saturated
    diff.at(3, 0) = vec3(0.0f);
    const Image s = signedDifferenceImage(diff, 0.5);
    EXPECT_NEAR(s.at(0, 0).x, 0.5f, 1e-6f);
    EXPECT_EQ(s.at(0, 0).z, 0.0f);
    EXPECT_EQ(s.at(1, 0).x, 0.0f);
    EXPECT_NEAR(s.at(1, 0).z, 0.25f, 1e-6f);
    EXPECT_EQ(s.at(2, 0), vec3(1.0f, 0.0f, 0.0f));
    EXPECT_EQ(s.at(3, 0), vec3(0.0f));
    for (const vec3& p : s.pixels) EXPECT_EQ(p.y, 0.0f);
}

TEST(SideBySideTest, PlacesImagesLeftToRightWithGaps) {
    const Image a(3, 2, vec3(1.0f, 0.0f, 0.0f)), b(2, 4, vec3(0.0f, 1.0f, 0.0f));
    const Image images[] = {a, b};
    const Image s = sideBySide(images, 1, vec3(0.5f));
    ASSERT_EQ(s.width, 3 + 1 + 2);
    ASSERT_EQ(s.height, 4);
    EXPECT_EQ(s.at(2, 1), a.at(2, 1));
    EXPECT_EQ(s.at(3, 0), vec3(0.5f));  // the gap
    EXPECT_EQ(s.at(4, 3), b.at(0, 3));
    EXPECT_EQ(s.at(0, 3), vec3(0.5f));  // below the shorter image
}

}  // namespace
}  // namespace vct
