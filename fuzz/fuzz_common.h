// Shared by the fuzz targets: the input as a file (the readers under test take
// paths), and the one rule: InputError is the only acceptable failure.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace amm::fuzz
{
/// A per-process scratch file holding the current input, rewritten each run.
inline const std::string& writeInput(const uint8_t* data, size_t size, const char* suffix)
{
    static const std::string path =
        std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") + "/amm-fuzz-" +
        std::to_string(::getpid()) + suffix;
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    f.close();
    if (!f)
    {
        std::perror(path.c_str());
        std::abort();
    }
    return path;
}

}  // namespace amm::fuzz
