// Shared by the fuzz targets. The readers take file names, not bytes, so each input is written to
// a file in a private directory of the process (under /dev/shm when there is one, to keep the
// disk out of the loop), removed at exit.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace vct::fuzz {

inline const std::filesystem::path& workDir() {
    static const std::filesystem::path dir = [] {
        std::error_code ec;
        const std::filesystem::path base = std::filesystem::is_directory("/dev/shm", ec)
                                                   ? "/dev/shm"
                                                   : std::filesystem::temp_directory_path();
        const std::filesystem::path d = base / ("vct-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        std::atexit([] {
            std::error_code ignored;
            std::filesystem::remove_all(workDir(), ignored);
        });
        return d;
    }();
    return dir;
}

inline std::string writeInput(const std::string& name, const uint8_t* data, size_t size) {
    const std::string path = (workDir() / name).string();
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f != nullptr) {
        if (size > 0) std::fwrite(data, 1, size, f);
        std::fclose(f);
    }
    return path;
}

}  // namespace vct::fuzz
