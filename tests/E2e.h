// What the end-to-end tests share: running an app and reading its outputs.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace amm::e2e
{
struct Result
{
    int code = 0;     ///< exit code (−1 if the command did not exit normally)
    std::string err;  ///< what it printed on stderr
};

/// The whole file (binary).
inline std::string read(const std::filesystem::path& p)
{
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

/// Runs `cmd` through the shell with stdout discarded and stderr kept in `errFile`.
inline Result run(const std::string& cmd, const std::filesystem::path& errFile)
{
    const int rc = std::system((cmd + " 2>" + errFile.string() + " >/dev/null").c_str());
    return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, read(errFile)};
}
}  // namespace amm::e2e
