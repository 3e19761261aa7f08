// PNG/EXR output and image input. Both formats are encoded in memory first, so that every file
// write goes through one path (temporary file + rename) with one way of reporting errors.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <fmt/format.h>
#include <openexr.h>
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#include "vct/core/log.h"
#include "vct/image/image.h"

namespace vct {
namespace {

// The EXR slices and the 8-bit conversion address the three floats of a pixel directly.
static_assert(sizeof(vec3) == 3 * sizeof(float));

using Bytes = std::vector<unsigned char>;

std::string lowercaseExtension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

Error writeError(const std::string& path, const std::string& reason) {
    return Error{fmt::format("cannot write '{}': {}", path, reason)};
}

Error readError(const std::string& path, const std::string& reason) {
    return Error{fmt::format("cannot read '{}': {}", path, reason)};
}

// OpenEXR streams over a byte vector; OpenEXR seeks back to patch the line offset table, so the
// output stream has to support overwriting.
class MemoryOStream final : public Imf::OStream {
  public:
    explicit MemoryOStream(Bytes& bytes) : Imf::OStream("<memory>"), bytes_(bytes) {}

    void write(const char c[], int n) override {
        const size_t end = pos_ + size_t(n);
        if (end > bytes_.size()) bytes_.resize(end);
        std::memcpy(bytes_.data() + pos_, c, size_t(n));
        pos_ = end;
    }
    uint64_t tellp() override { return pos_; }
    void seekp(uint64_t pos) override { pos_ = size_t(pos); }

  private:
    Bytes& bytes_;
    size_t pos_ = 0;
};

class MemoryIStream final : public Imf::IStream {
  public:
    MemoryIStream(const Bytes& bytes, const std::string& name) : Imf::IStream(name.c_str()), bytes_(bytes) {}

    bool read(char c[], int n) override {
        // OpenEXR expects a short read to throw (it is a truncated file, not an end of stream).
        if (n < 0 || pos_ > bytes_.size() || size_t(n) > bytes_.size() - pos_)
            throw std::runtime_error("unexpected end of file");
        std::memcpy(c, bytes_.data() + pos_, size_t(n));
        pos_ += size_t(n);
        return pos_ < bytes_.size();
    }
    uint64_t tellg() override { return pos_; }
    void seekg(uint64_t pos) override { pos_ = size_t(pos); }

  private:
    const Bytes& bytes_;
    size_t pos_ = 0;
};

Result<Bytes> encodePng(const Image& image, float exposureEv) {
    const float scale = std::exp2(exposureEv);
    std::vector<unsigned char> rgb(image.pixels.size() * 3);
    for (size_t i = 0; i < image.pixels.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
            const float linear = glm::clamp(image.pixels[i][c] * scale, 0.0f, 1.0f);
            // The clamp on the encoded value absorbs pow() rounding just above 1.
            const float encoded = glm::clamp(linearToSrgb(linear), 0.0f, 1.0f);
            rgb[i * 3 + size_t(c)] = static_cast<unsigned char>(std::lround(encoded * 255.0f));
        }
    }
    Bytes bytes;
    const auto append = [](void* context, void* data, int size) {
        auto* out = static_cast<Bytes*>(context);
        const auto* begin = static_cast<const unsigned char*>(data);
        out->insert(out->end(), begin, begin + size);
    };
    if (stbi_write_png_to_func(append, &bytes, image.width, image.height, 3, rgb.data(), image.width * 3) ==
        0)
        return Error{"PNG encoding failed"};
    return bytes;
}

Result<Bytes> encodeExr(const Image& image) {
    try {
        Imf::Header header(image.width, image.height);
        header.channels().insert("R", Imf::Channel(Imf::FLOAT));
        header.channels().insert("G", Imf::Channel(Imf::FLOAT));
        header.channels().insert("B", Imf::Channel(Imf::FLOAT));
        // Slice takes a mutable pointer for both directions; OutputFile only reads through it.
        char* base = const_cast<char*>(reinterpret_cast<const char*>(image.pixels.data()));
        const size_t xStride = sizeof(vec3);
        const size_t yStride = xStride * size_t(image.width);
        Imf::FrameBuffer frameBuffer;
        frameBuffer.insert("R", Imf::Slice(Imf::FLOAT, base + 0 * sizeof(float), xStride, yStride));
        frameBuffer.insert("G", Imf::Slice(Imf::FLOAT, base + 1 * sizeof(float), xStride, yStride));
        frameBuffer.insert("B", Imf::Slice(Imf::FLOAT, base + 2 * sizeof(float), xStride, yStride));
        Bytes bytes;
        {
            MemoryOStream stream(bytes);
            Imf::OutputFile file(stream, header);
            file.setFrameBuffer(frameBuffer);
            file.writePixels(image.height);
        }  // the OutputFile destructor writes the line offset table
        return bytes;
    } catch (const std::exception& e) {
        return Error{fmt::format("EXR encoding failed: {}", e.what())};
    }
}

std::string errnoMessage(int error) {
    return std::strerror(error);
}

Result<Bytes> readFile(const std::string& path) {
    std::error_code ec;
    const std::filesystem::file_status status = std::filesystem::status(path, ec);
    // A FIFO or a device (/dev/zero) would block the read or never end it.
    if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status) &&
        !std::filesystem::is_directory(status))
        return readError(path, "not a regular file");
    std::FILE* file = std::fopen(path.c_str(), "rb");
    if (file == nullptr) return readError(path, errnoMessage(errno));
    Bytes bytes;
    unsigned char chunk[1 << 16];
    size_t n = 0;
    while ((n = std::fread(chunk, 1, sizeof(chunk), file)) > 0) bytes.insert(bytes.end(), chunk, chunk + n);
    const bool failed = std::ferror(file) != 0;  // e.g. EISDIR: fopen accepts a directory
    const int readErrno = errno;
    std::fclose(file);
    if (failed) return readError(path, errnoMessage(readErrno));
    if (bytes.empty()) return readError(path, "file is empty");
    return bytes;
}

Status checkPixelCount(const std::string& path, int64_t width, int64_t height, int64_t maxPixels) {
    if (width > maxPixels / std::max<int64_t>(height, 1))
        return readError(path,
                         fmt::format("{}x{} pixels is more than the {} allowed", width, height, maxPixels));
    return Ok{};
}

bool isExr(const Bytes& bytes) {
    static constexpr unsigned char kMagic[4] = {0x76, 0x2f, 0x31, 0x01};
    return bytes.size() >= 4 && std::memcmp(bytes.data(), kMagic, 4) == 0;
}

// OpenEXR allocates what the header declares before it reads it: an attribute's size, and a line
// offset table (zero-filled) for every scanline of the data window. A 300-byte file could make it
// allocate and clear gigabytes, so the attribute sizes and data windows are checked against the
// file and the pixel limit first. Only the header's framing is read here; OpenEXR checks the rest.
Status checkExrHeader(const std::string& path, const Bytes& bytes, int64_t maxPixels) {
    const auto int32At = [&](size_t at) {
        int32_t v;
        std::memcpy(&v, bytes.data() + at, sizeof v);
        return v;
    };
    if (bytes.size() < 8) return readError(path, "EXR header is cut off");
    const uint32_t flags = uint32_t(bytes[5]) << 8 | bytes[6] << 16;
    const bool tiled = (flags & 0x200) != 0, deep = (flags & 0x800) != 0, multipart = (flags & 0x1000) != 0;
    size_t p = 8;
    for (;;) {  // one header per part
        while (true) {
            if (p >= bytes.size()) return readError(path, "EXR header is cut off");
            if (bytes[p] == 0) {  // the header's end
                ++p;
                break;
            }
            // name and type: NUL-terminated strings of at most 255 characters
            const size_t nameStart = p;
            for (int field = 0; field < 2; ++field) {
                const auto* end = static_cast<const unsigned char*>(
                        std::memchr(bytes.data() + p, 0, std::min<size_t>(256, bytes.size() - p)));
                if (end == nullptr)
                    return readError(path, "EXR header: an attribute name or type is cut off");
                p = size_t(end - bytes.data()) + 1;
            }
            const std::string name(reinterpret_cast<const char*>(bytes.data() + nameStart));
            if (bytes.size() - p < 4)
                return readError(path, fmt::format("EXR header: attribute '{}' is cut off", name));
            const int32_t size = int32At(p);
            p += 4;
            if (size < 0 || size_t(size) > bytes.size() - p)
                return readError(
                        path, fmt::format("EXR header: attribute '{}' declares {} bytes; {} follow it", name,
                                          size, bytes.size() - p));
            if (name == "dataWindow" && size == 16) {
                const int64_t xMin = int32At(p), yMin = int32At(p + 4), xMax = int32At(p + 8),
                              yMax = int32At(p + 12);
                const int64_t width = xMax - xMin + 1, height = yMax - yMin + 1;
                if (width > 0 && height > 0) {
                    if (Status s = checkPixelCount(path, width, height, maxPixels); !s) return s;
                    // A scanline image has an 8-byte offset per block of at most 256 lines in the file.
                    if (!tiled && !deep && !multipart && (height + 255) / 256 * 8 > int64_t(bytes.size()))
                        return readError(path,
                                         fmt::format("EXR: {} scanlines do not fit {} bytes (truncated?)",
                                                     height, bytes.size()));
                }
            }
            p += size_t(size);
        }
        if (!multipart || (p < bytes.size() && bytes[p] == 0)) return Ok{};  // a NUL ends the list of headers
    }
}

// OpenEXR's C core reads each header attribute within its declared size (the C++ library of 3.1
// follows a channel list past it, into bytes it then takes for a 1.8 GB attribute): a file the core
// rejects, or whose data window is over the limit, never reaches Imf::InputFile.
Status checkExrWithCore(const std::string& path, const Bytes& bytes, int64_t maxPixels) {
    struct Context {
        const Bytes& bytes;
        std::string error;
    } context{bytes, {}};
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.user_data = &context;
    init.read_fn = [](exr_const_context_t, void* user, void* buffer, uint64_t size, uint64_t offset,
                      exr_stream_error_func_ptr_t) -> int64_t {
        const Bytes& b = static_cast<Context*>(user)->bytes;
        if (offset >= b.size()) return 0;
        const uint64_t n = std::min<uint64_t>(size, b.size() - offset);
        std::memcpy(buffer, b.data() + offset, n);
        return int64_t(n);
    };
    init.size_fn = [](exr_const_context_t, void* user) -> int64_t {
        return int64_t(static_cast<Context*>(user)->bytes.size());
    };
    init.error_handler_fn = [](exr_const_context_t exr, exr_result_t, const char* message) {
        void* user = nullptr;
        if (exr_get_user_data(exr, &user) != EXR_ERR_SUCCESS || user == nullptr || message == nullptr) return;
        auto* c = static_cast<Context*>(user);
        if (c->error.empty()) c->error = message;  // the first: the later ones follow from it
    };
    exr_context_t exr = nullptr;
    const exr_result_t started = exr_start_read(&exr, path.c_str(), &init);
    Status status = Ok{};
    if (started != EXR_ERR_SUCCESS) {
        status =
                readError(path, printableReason(context.error.empty() ? exr_get_default_error_message(started)
                                                                      : context.error.c_str()));
    } else {
        int parts = 0;
        exr_get_count(exr, &parts);
        for (int part = 0; part < parts && status.ok(); ++part) {
            exr_attr_box2i_t window{};
            if (exr_get_data_window(exr, part, &window) == EXR_ERR_SUCCESS)
                status = checkPixelCount(path, int64_t(window.max.x) - window.min.x + 1,
                                         int64_t(window.max.y) - window.min.y + 1, maxPixels);
        }
    }
    exr_finish(&exr);
    return status;
}

Result<Image> decodeExr(const std::string& path, const Bytes& bytes, int64_t maxPixels) {
    if (Status s = checkExrHeader(path, bytes, maxPixels); !s) return s.error();
    if (Status s = checkExrWithCore(path, bytes, maxPixels); !s) return s.error();
    try {
        MemoryIStream stream(bytes, path);
        Imf::InputFile file(stream);
        const Imath::Box2i window = file.header().dataWindow();
        const int64_t width = int64_t(window.max.x) - window.min.x + 1;
        const int64_t height = int64_t(window.max.y) - window.min.y + 1;
        if (width <= 0 || height <= 0) return readError(path, "image has zero size");
        if (Status s = checkPixelCount(path, width, height, maxPixels); !s) return s.error();
        Image image(static_cast<int>(width), static_cast<int>(height));

        const Imf::ChannelList& channels = file.header().channels();
        const bool hasRgb = channels.findChannel("R") != nullptr || channels.findChannel("G") != nullptr ||
                            channels.findChannel("B") != nullptr;
        const bool greyscale = !hasRgb && channels.findChannel("Y") != nullptr;
        char* base = reinterpret_cast<char*>(image.pixels.data());
        const size_t xStride = sizeof(vec3);
        const size_t yStride = xStride * size_t(width);
        const auto slice = [&](int component) {
            // Channels absent from the file are filled with 0 by OpenEXR.
            return Imf::Slice::Make(Imf::FLOAT, base + size_t(component) * sizeof(float), window, xStride,
                                    yStride, 1, 1, 0.0);
        };
        Imf::FrameBuffer frameBuffer;
        if (greyscale) {
            frameBuffer.insert("Y", slice(0));
        } else {
            frameBuffer.insert("R", slice(0));
            frameBuffer.insert("G", slice(1));
            frameBuffer.insert("B", slice(2));
        }
        file.setFrameBuffer(frameBuffer);
        file.readPixels(window.min.y, window.max.y);
        if (greyscale)
            for (vec3& p : image.pixels) p = vec3(p.x);
        return image;
    } catch (const std::exception& e) {
        return readError(path, e.what());
    } catch (...) {
        return readError(path, "unknown OpenEXR error");
    }
}

// stb_image, like OpenEXR, reserves the length a PNG chunk declares before reading it (a 92-byte
// file asked for 1.3 GB, found by fuzz_image): every chunk must fit the file.
Status checkPngChunks(const std::string& path, const Bytes& bytes) {
    static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (bytes.size() < 8 || std::memcmp(bytes.data(), kSignature, 8) != 0) return Ok{};  // not a PNG
    for (size_t p = 8; bytes.size() - p >= 8;) {
        const uint64_t length = uint64_t(bytes[p]) << 24 | uint64_t(bytes[p + 1]) << 16 |
                                uint64_t(bytes[p + 2]) << 8 | uint64_t(bytes[p + 3]);
        const std::string type = printableReason(
                std::string(bytes.begin() + long(p) + 4, bytes.begin() + long(p) + 8).c_str());
        if (length + 12 > bytes.size() - p)
            return readError(path, fmt::format("PNG chunk '{}' at byte {} declares {} bytes; {} follow it",
                                               type, p, length, bytes.size() - p - 8));
        if (type == "IEND") break;
        p += size_t(length) + 12;  // length, type, data, CRC
    }
    return Ok{};
}

Result<Image> decodeStb(const std::string& path, const Bytes& bytes, int64_t maxPixels) {
    if (Status s = checkPngChunks(path, bytes); !s) return s.error();
    if (bytes.size() > size_t(std::numeric_limits<int>::max())) return readError(path, "file is too large");
    const int length = int(bytes.size());
    int width = 0;
    int height = 0;
    int channelsInFile = 0;
    // The size from the header, before stb allocates for it.
    if (stbi_info_from_memory(bytes.data(), length, &width, &height, &channelsInFile))
        if (Status s = checkPixelCount(path, width, height, maxPixels); !s) return s.error();
    if (stbi_is_hdr_from_memory(bytes.data(), length)) {
        // Radiance HDR is linear already; stbi_loadf applies no transfer curve to it.
        float* data = stbi_loadf_from_memory(bytes.data(), length, &width, &height, &channelsInFile, 3);
        if (data == nullptr)
            return readError(
                    path, fmt::format("not a readable image ({})", printableReason(stbi_failure_reason())));
        if (width <= 0 || height <= 0) {
            stbi_image_free(data);
            return readError(path, "image has zero size");
        }
        Image image(width, height);
        std::memcpy(image.pixels.data(), data, image.pixels.size() * sizeof(vec3));
        stbi_image_free(data);
        return image;
    }
    unsigned char* data = stbi_load_from_memory(bytes.data(), length, &width, &height, &channelsInFile, 3);
    if (data == nullptr)
        return readError(path,
                         fmt::format("not a readable image ({})", printableReason(stbi_failure_reason())));
    if (width <= 0 || height <= 0) {
        stbi_image_free(data);
        return readError(path, "image has zero size");
    }
    // A lookup table: the 256 possible codes cost less than a pow() per channel.
    float toLinear[256];
    for (int i = 0; i < 256; ++i) toLinear[i] = srgbToLinear(float(i) / 255.0f);
    Image image(width, height);
    for (size_t i = 0; i < image.pixels.size(); ++i)
        image.pixels[i] = vec3(toLinear[data[i * 3]], toLinear[data[i * 3 + 1]], toLinear[data[i * 3 + 2]]);
    stbi_image_free(data);
    return image;
}

}  // namespace

Status writeFileAtomically(const std::string& path, std::span<const unsigned char> bytes) {
    const std::string temporary = fmt::format("{}.tmp-{}", path, static_cast<long>(::getpid()));
    const auto fail = [&](const std::string& reason) -> Status {
        std::error_code ignored;
        std::filesystem::remove(temporary, ignored);
        return writeError(path, reason);
    };

    std::FILE* file = std::fopen(temporary.c_str(), "wb");
    if (file == nullptr) return writeError(path, errnoMessage(errno));  // nothing was created
    const size_t written = std::fwrite(bytes.data(), 1, bytes.size(), file);
    const int writeErrno = errno;
    if (written != bytes.size()) {
        std::fclose(file);
        return fail(errnoMessage(writeErrno));
    }
    if (std::fclose(file) != 0) return fail(errnoMessage(errno));  // delayed write errors (ENOSPC)

    std::error_code ec;
    std::filesystem::rename(temporary, path, ec);
    if (ec) return fail(ec.message());
    return Ok{};
}

Status writeImage(const std::string& path, const Image& image, const WriteOptions& options) {
    VCT_CHECK_GE(image.width, 0);
    VCT_CHECK_GE(image.height, 0);
    VCT_CHECK_EQ(image.pixels.size(), size_t(image.width) * size_t(image.height));

    const std::string ext = lowercaseExtension(path);
    if (ext != ".png" && ext != ".exr")
        return writeError(path, fmt::format("unsupported extension '{}' (supported: .png, .exr)", ext));
    if (image.width == 0 || image.height == 0)
        return writeError(path, fmt::format("image is empty ({}x{})", image.width, image.height));
    if (!std::isfinite(options.exposureEv))
        return writeError(path, fmt::format("exposure {} EV is not finite", options.exposureEv));
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            const vec3& p = image.at(x, y);
            if (!isFinite(p))
                return writeError(
                        path, fmt::format("pixel ({}, {}) is not finite ({}, {}, {})", x, y, p.x, p.y, p.z));
        }
    }

    Result<Bytes> encoded = ext == ".png" ? encodePng(image, options.exposureEv) : encodeExr(image);
    if (!encoded) return writeError(path, encoded.error().message);
    return writeFileAtomically(path, *encoded);
}

Result<Image> readImage(const std::string& path, const ReadOptions& options) {
    Result<Bytes> bytes = readFile(path);
    if (!bytes) return bytes.error();
    // The format is chosen by content, so a misnamed file still reads (or fails with a reason).
    // A header that claims more pixels than allowed is refused before they are allocated.
    return isExr(*bytes) ? decodeExr(path, *bytes, options.maxPixels)
                         : decodeStb(path, *bytes, options.maxPixels);
}

}  // namespace vct
