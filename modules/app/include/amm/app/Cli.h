// Command-line handling shared by every amm-* app.
//
// Contract: positional arguments first-come, options `--name value` or
// `--name=value`, repeatable `--set SECTION.KEY=VALUE`, `--help`. Bad usage is an
// InputError; `runApp` prints it as one line "APP: error: MESSAGE" and
// returns exit code 2 (1 for unexpected failures).
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace amm::app
{
struct OptionSpec
{
    std::string name;         ///< without the leading "--"
    bool takes_value = true;  ///< false for flags
    bool repeatable = false;
    std::string help;
};

class Cli
{
   public:
    /// Parses argv; throws InputError for unknown options or missing values.
    Cli(int argc, char** argv, std::vector<OptionSpec> options, std::string usage);

    const std::string& program() const { return program_; }
    const std::vector<std::string>& positional() const { return positional_; }
    /// The positional argument at `i`, or an InputError naming `what`.
    const std::string& positional(size_t i, const std::string& what) const;
    bool has(const std::string& name) const { return values_.count(name) > 0; }
    std::optional<std::string> get(const std::string& name) const;
    /// Value of a required option (InputError if absent).
    std::string require(const std::string& name) const;
    std::vector<std::string> all(const std::string& name) const;
    /// Integer value of an option (strict), or `def` when absent.
    long long getInt(const std::string& name, long long def, long long lo, long long hi) const;
    bool helpRequested() const { return help_; }
    std::string usage() const;

   private:
    std::string program_, usage_;
    std::vector<OptionSpec> specs_;
    std::vector<std::string> positional_;
    std::map<std::string, std::vector<std::string>> values_;
    bool help_ = false;
};

/// Registers every rawlog class of the project with MRPT (idempotent). Call it
/// from every app and test that reads or writes rawlogs.
void registerAllClasses();

/// Runs `body` with uniform error handling; returns the process exit code.
int runApp(const char* app_name, const std::function<int()>& body);

}  // namespace amm::app
