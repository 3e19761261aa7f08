// libFuzzer target: the image reader (EXR through OpenEXR, PNG/JPEG/TGA/BMP/HDR through stb_image),
// which reads environment maps and the images `vct compare` is given.
#include "fuzz.h"
#include "vct/image/image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = vct::fuzz::writeInput("fuzz.img", data, size);
    // 2^20 pixels instead of 2^28: the code is the same for any size, and a mutated header that
    // claims 16384² would otherwise spend a second clearing 3 GiB on each run.
    (void)vct::readImage(path, vct::ReadOptions{.maxPixels = int64_t(1) << 20});
    return 0;
}
