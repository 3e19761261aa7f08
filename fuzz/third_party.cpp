// The implementations of the header-only parsers vct uses, compiled into the fuzz library so that
// libFuzzer and the sanitizers instrument them (vct_lib links Debian's shared builds instead).
// As Debian builds them: tinygltf with nlohmann::json and its default stb_image loader and writer
// (vct replaces the image loader, but the TinyGLTF class refers to both defaults); tinygltf
// includes stb_image.h and stb_image_write.h itself, and so brings their implementations.
#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>

#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
