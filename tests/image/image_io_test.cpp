#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <gtest/gtest.h>
#include <stb/stb_image_write.h>

#include "vct/image/image.h"

namespace vct {
namespace {

namespace fs = std::filesystem;

// Half a quantization step of an 8-bit code, the most that rounding to nearest can move a value,
// plus slack for the float pow() of the sRGB curve evaluated twice.
constexpr float kHalfStep = 0.5f / 255.0f + 1e-5f;

class ImageIoTest : public ::testing::Test {
  protected:
    void SetUp() override {
        static std::atomic<int> counter{0};
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::temp_directory_path() / ("vct_image_io_" + std::string(info->name()) + "_" +
                                            std::to_string(::getpid()) + "_" + std::to_string(counter++));
        fs::remove_all(dir_);
        ASSERT_TRUE(fs::create_directories(dir_));
    }
    void TearDown() override {
        std::error_code ignored;
        fs::remove_all(dir_, ignored);
    }

    std::string path(const std::string& name) const { return (dir_ / name).string(); }

    std::vector<std::string> entries() const {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
        return names;
    }

    static std::string contents(const std::string& p) {
        std::ifstream in(p, std::ios::binary);
        return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    }

    fs::path dir_;
};

uint32_t bits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof(u));
    return u;
}

Image gradient(int w, int h, float maxValue) {
    Image image(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            image.at(x, y) = maxValue * vec3(float(x) / float(w - 1), float(y) / float(h - 1),
                                             float(x + y) / float(w + h - 2));
    return image;
}

TEST_F(ImageIoTest, ExrRoundTripIsBitExactForFloat32) {
    // EXR stores FLOAT channels losslessly, so every bit must survive, including values far
    // outside half range, denormal-scale ones and negatives (an indirect difference image).
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> mantissa(-1.0f, 1.0f);
    std::uniform_int_distribution<int> exponent(-40, 40);
    Image image(37, 23);
    for (vec3& p : image.pixels)
        for (int c = 0; c < 3; ++c) p[c] = std::ldexp(mantissa(rng), exponent(rng));
    image.at(0, 0) = vec3(0.0f, 1e30f, -0.0f);

    const std::string file = path("round.exr");
    // Exposure applies to PNG only; passing one must not alter EXR data.
    ASSERT_TRUE(writeImage(file, image, {.exposureEv = 3.0f}).ok());
    Result<Image> read = readImage(file);
    ASSERT_TRUE(read.ok()) << read.error().message;
    ASSERT_EQ(read->width, image.width);
    ASSERT_EQ(read->height, image.height);
    for (size_t i = 0; i < image.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c) ASSERT_EQ(bits(read->pixels[i][c]), bits(image.pixels[i][c])) << i;
}

TEST_F(ImageIoTest, PngRoundTripOfGradientIsWithinHalfAStepInEncodedSpace) {
    // The only loss is rounding the sRGB-encoded value to 8 bits, so the encoded values agree
    // within half a code step (kHalfStep).
    const Image image = gradient(64, 16, 1.0f);
    const std::string file = path("gradient.png");
    ASSERT_TRUE(writeImage(file, image).ok());
    Result<Image> read = readImage(file);
    ASSERT_TRUE(read.ok()) << read.error().message;
    ASSERT_EQ(read->width, 64);
    ASSERT_EQ(read->height, 16);
    for (size_t i = 0; i < image.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c)
            ASSERT_NEAR(linearToSrgb(read->pixels[i][c]), linearToSrgb(image.pixels[i][c]), kHalfStep) << i;
}

TEST_F(ImageIoTest, PngClampsOutOfRangeValues) {
    // PNG is a display format: radiance above 1 saturates to white and negative values to black.
    Image image(2, 1);
    image.at(0, 0) = vec3(5.0f, 1.0f, 1e20f);
    image.at(1, 0) = vec3(-1.0f, 0.0f, -1e20f);
    const std::string file = path("clamp.png");
    ASSERT_TRUE(writeImage(file, image).ok());
    Result<Image> read = readImage(file);
    ASSERT_TRUE(read.ok()) << read.error().message;
    // Codes 255 and 0 decode exactly to 1 and 0 (up to the pow() rounding of code 255).
    EXPECT_NEAR(read->at(0, 0).x, 1.0f, 1e-6f);
    EXPECT_NEAR(read->at(0, 0).z, 1.0f, 1e-6f);
    EXPECT_EQ(read->at(1, 0), vec3(0.0f));
}

TEST_F(ImageIoTest, ExposurePlusOneEvDoublesValuesBeforeClamping) {
    // Values up to 0.5 doubled stay below the clamp, so the PNG holds encode(2v) to half a step;
    // values above 0.5 doubled exceed 1 and must saturate.
    const Image image = gradient(32, 8, 0.5f);
    const std::string file = path("exposed.png");
    ASSERT_TRUE(writeImage(file, image, {.exposureEv = 1.0f}).ok());
    Result<Image> read = readImage(file);
    ASSERT_TRUE(read.ok()) << read.error().message;
    for (size_t i = 0; i < image.pixels.size(); ++i)
        for (int c = 0; c < 3; ++c)
            ASSERT_NEAR(linearToSrgb(read->pixels[i][c]), linearToSrgb(2.0f * image.pixels[i][c]), kHalfStep)
                    << i;

    Image bright(1, 1, vec3(0.75f));
    ASSERT_TRUE(writeImage(file, bright, {.exposureEv = 1.0f}).ok());
    Result<Image> saturated = readImage(file);
    ASSERT_TRUE(saturated.ok());
    EXPECT_NEAR(saturated->at(0, 0).x, 1.0f, 1e-6f);  // 1.5 clamped to 1, decoded from code 255
}

TEST_F(ImageIoTest, UppercaseExtensionIsAccepted) {
    // Extensions are matched case-insensitively, as file systems on some platforms are.
    const std::string file = path("LOUD.PNG");
    ASSERT_TRUE(writeImage(file, Image(3, 2, vec3(0.25f))).ok());
    EXPECT_TRUE(fs::exists(file));
}

TEST_F(ImageIoTest, NonFiniteImageIsRejectedAndExistingFileIsUntouched) {
    // The renderer must never publish a NaN image; a failed write must also not damage the
    // previous output.
    for (const std::string name : {"nan.png", "nan.exr"}) {
        const std::string file = path(name);
        ASSERT_TRUE(writeImage(file, Image(4, 3, vec3(0.5f))).ok());
        const std::string before = contents(file);

        Image bad(4, 3, vec3(0.25f));
        bad.at(2, 1).y = std::nanf("");
        bad.at(3, 2).x = INFINITY;  // later in row-major order: not the one reported
        Status status = writeImage(file, bad);
        ASSERT_FALSE(status.ok());
        EXPECT_NE(status.error().message.find(file), std::string::npos) << status.error().message;
        EXPECT_NE(status.error().message.find("(2, 1)"), std::string::npos) << status.error().message;
        EXPECT_EQ(contents(file), before);
        EXPECT_EQ(entries(), std::vector<std::string>{name}) << "a temporary file was left";
        fs::remove(file);
    }
}

TEST_F(ImageIoTest, NonFiniteImageCreatesNoFile) {
    Image bad(2, 2);
    bad.at(1, 1).z = -INFINITY;
    const std::string file = path("inf.exr");
    Status status = writeImage(file, bad);
    ASSERT_FALSE(status.ok());
    EXPECT_NE(status.error().message.find("(1, 1)"), std::string::npos) << status.error().message;
    EXPECT_TRUE(entries().empty());
}

TEST_F(ImageIoTest, WritingIntoMissingDirectoryFailsAndLeavesNoTemporary) {
    for (const std::string name : {"x.png", "x.exr"}) {
        const std::string file = path("missing/" + name);
        Status status = writeImage(file, Image(2, 2, vec3(0.5f)));
        ASSERT_FALSE(status.ok());
        EXPECT_NE(status.error().message.find("'" + file + "'"), std::string::npos) << status.error().message;
        EXPECT_NE(status.error().message.find(std::strerror(ENOENT)), std::string::npos)
                << status.error().message;
        EXPECT_TRUE(entries().empty());
    }
}

TEST_F(ImageIoTest, FailedRenameRemovesTheTemporary) {
    // A directory at the target path lets the temporary be written but not renamed over it, which
    // exercises the cleanup after a late failure.
    const std::string file = path("taken.png");
    ASSERT_TRUE(fs::create_directory(file));
    Status status = writeImage(file, Image(2, 2, vec3(0.5f)));
    ASSERT_FALSE(status.ok());
    EXPECT_NE(status.error().message.find(file), std::string::npos) << status.error().message;
    EXPECT_EQ(entries(), std::vector<std::string>{"taken.png"});
    EXPECT_TRUE(fs::is_empty(file));
}

TEST_F(ImageIoTest, UnknownExtensionIsAnError) {
    for (const std::string name : {"x.jpg", "x"}) {
        const std::string file = path(name);
        Status status = writeImage(file, Image(2, 2));
        ASSERT_FALSE(status.ok());
        const std::string& message = status.error().message;
        EXPECT_NE(message.find(file), std::string::npos) << message;
        EXPECT_NE(message.find(".png"), std::string::npos) << message;
        EXPECT_NE(message.find(".exr"), std::string::npos) << message;
        EXPECT_TRUE(entries().empty());
    }
}

TEST_F(ImageIoTest, EmptyImageIsAnError) {
    Status status = writeImage(path("empty.png"), Image());
    ASSERT_FALSE(status.ok());
    EXPECT_TRUE(entries().empty());
}

TEST_F(ImageIoTest, ReadingMissingFileNamesTheFile) {
    const std::string file = path("absent.exr");
    Result<Image> read = readImage(file);
    ASSERT_FALSE(read.ok());
    EXPECT_NE(read.error().message.find(file), std::string::npos) << read.error().message;
}

TEST_F(ImageIoTest, ReadingEmptyOrCorruptFilesFailsNamingTheFile) {
    const std::string empty = path("empty.png");
    std::ofstream(empty).close();
    const std::string garbage = path("garbage.png");
    std::ofstream(garbage) << "this is not an image";
    // A valid EXR magic number followed by junk must reach OpenEXR and come back as an Error,
    // not an exception.
    const std::string badExr = path("bad.exr");
    std::ofstream(badExr, std::ios::binary) << std::string("\x76\x2f\x31\x01\x02\x00\x00\x00junk", 12);
    for (const std::string& file : {empty, garbage, badExr, dir_.string()}) {
        Result<Image> read = readImage(file);
        ASSERT_FALSE(read.ok()) << file;
        EXPECT_NE(read.error().message.find(file), std::string::npos) << read.error().message;
    }
}

TEST_F(ImageIoTest, GreyPngIsLinearizedFromSrgb) {
    // stb expands one channel to grey RGB; the codes are sRGB, so they decode via srgbToLinear.
    const unsigned char codes[3] = {0, 128, 255};
    const std::string file = path("grey.png");
    ASSERT_NE(stbi_write_png(file.c_str(), 3, 1, 1, codes, 3), 0);
    Result<Image> read = readImage(file);
    ASSERT_TRUE(read.ok()) << read.error().message;
    ASSERT_EQ(read->width, 3);
    for (int x = 0; x < 3; ++x) {
        const float expected = srgbToLinear(float(codes[x]) / 255.0f);
        EXPECT_FLOAT_EQ(read->at(x, 0).x, expected);
        EXPECT_EQ(read->at(x, 0).x, read->at(x, 0).y);
        EXPECT_EQ(read->at(x, 0).x, read->at(x, 0).z);
    }
}

TEST_F(ImageIoTest, HdrIsReadAsLinear) {
    // RGBE shares one 8-bit exponent per pixel, so each channel is exact to 2^-8 of the pixel's
    // largest component; no transfer curve may be applied.
    const float data[6] = {0.5f, 2.0f, 100.0f, 0.01f, 0.02f, 0.03f};
    const std::string file = path("light.hdr");
    ASSERT_NE(stbi_write_hdr(file.c_str(), 2, 1, 3, data), 0);
    Result<Image> read = readImage(file);
    ASSERT_TRUE(read.ok()) << read.error().message;
    for (int x = 0; x < 2; ++x) {
        const float tolerance = std::max({data[x * 3], data[x * 3 + 1], data[x * 3 + 2]}) / 256.0f;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(read->at(x, 0)[c], data[x * 3 + c], tolerance);
    }
}

void writeExrChannels(const std::string& file, int w, int h, const std::vector<std::string>& names,
                      std::vector<float>& plane) {
    Imf::Header header(w, h);
    Imf::FrameBuffer fb;
    for (const std::string& n : names) {
        header.channels().insert(n, Imf::Channel(Imf::FLOAT));
        fb.insert(n, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(plane.data()), sizeof(float),
                                sizeof(float) * size_t(w)));
    }
    Imf::OutputFile out(file.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
}

TEST_F(ImageIoTest, ExrWithOnlyLuminanceIsGrey) {
    // A Y-only EXR is a greyscale image: Y goes to all three channels, exactly.
    std::vector<float> plane = {0.0f, 0.25f, 3.5f, 1e-3f};
    const std::string file = path("grey.exr");
    writeExrChannels(file, 2, 2, {"Y"}, plane);
    Result<Image> read = readImage(file);
    ASSERT_TRUE(read.ok()) << read.error().message;
    for (size_t i = 0; i < plane.size(); ++i) EXPECT_EQ(read->pixels[i], vec3(plane[i])) << i;
}

TEST_F(ImageIoTest, ExrMissingChannelReadsAsZero) {
    std::vector<float> plane = {1.0f, 2.0f, 3.0f};
    const std::string file = path("rg.exr");
    writeExrChannels(file, 3, 1, {"R", "G"}, plane);
    Result<Image> read = readImage(file);
    ASSERT_TRUE(read.ok()) << read.error().message;
    for (int x = 0; x < 3; ++x) EXPECT_EQ(read->at(x, 0), vec3(plane[size_t(x)], plane[size_t(x)], 0.0f));
}

}  // namespace
}  // namespace vct
