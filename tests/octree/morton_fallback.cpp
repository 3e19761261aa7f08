// Stand-ins for vct::mortonEncode / mortonDecode (voxelize.h), which the octree code calls
// (Octree::findNode). They are compiled into the test only while vct_lib has no voxelize source
// (see CMakeLists.txt), and are weak, so that the library's definitions win whenever they are
// linked. The encoding is the one voxelize.h specifies: bit 3i is x's bit i, 3i+1 y's, 3i+2 z's.
#include "vct/voxelize/voxelize.h"

namespace vct {

[[gnu::weak]] uint32_t mortonEncode(uint32_t x, uint32_t y, uint32_t z) {
    uint32_t code = 0;
    for (uint32_t i = 0; i < 10; ++i)
        code |= (((x >> i) & 1u) << (3 * i)) | (((y >> i) & 1u) << (3 * i + 1)) |
                (((z >> i) & 1u) << (3 * i + 2));
    return code;
}

[[gnu::weak]] ivec3 mortonDecode(uint32_t code) {
    ivec3 c(0);
    for (uint32_t i = 0; i < 10; ++i) {
        c.x |= int((code >> (3 * i)) & 1u) << i;
        c.y |= int((code >> (3 * i + 1)) & 1u) << i;
        c.z |= int((code >> (3 * i + 2)) & 1u) << i;
    }
    return c;
}

}  // namespace vct
