// Data files of the tests. Their paths come from the compile definitions
// (AMM_DATASETS_DIR, AMM_SOURCE_DIR), never from the working directory, and a
// file that cannot be read is a test failure that names it, never a crash on
// an empty buffer. Used by the sonar tests and the app module's SonarApps tests.
#pragma once

#include <gtest/gtest.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace amm::test
{
/// The Iver2 side-scan file (datasets/sidescan/README.md).
inline const std::string kIver2Xtf = std::string(AMM_DATASETS_DIR) + "/sidescan/scotsman-iver2.xtf";

/// Reads the whole file into `bytes`. If it cannot be opened or read, or is
/// empty, a fatal failure "PATH: cannot open data file (REASON)" (or "cannot
/// read", "is empty") and `bytes` empty. Call it as
/// ASSERT_NO_FATAL_FAILURE(amm::test::readDataFile(path, bytes)) so that the
/// test stops there.
inline void readDataFile(const std::string& path, std::vector<uint8_t>& bytes)
{
    bytes.clear();
    errno = 0;
    std::ifstream f(path, std::ios::binary);
    if (!f) FAIL() << path << ": cannot open data file (" << std::strerror(errno) << ")";
    bytes.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    if (f.bad())
    {
        bytes.clear();
        FAIL() << path << ": cannot read data file";
    }
    if (bytes.empty()) FAIL() << path << ": data file is empty";
}
}  // namespace amm::test
