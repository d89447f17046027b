#include "amm/app/Cli.h"

#include "amm/core/Log.h"

#include <iostream>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/motion/registerClasses.h"
#include "amm/sonar/registerClasses.h"

namespace amm::app
{
Cli::Cli(int argc, char** argv, std::vector<OptionSpec> options, std::string usage)
    : program_(argc > 0 ? argv[0] : "amm"), usage_(std::move(usage)), specs_(std::move(options))
{
    for (int i = 1; i < argc; ++i)
    {
        std::string arg = argv[i];
        if (arg == "--help" || arg == "-h")
        {
            help_ = true;
            continue;
        }
        if (arg.rfind("--", 0) != 0 || arg.size() == 2)
        {
            positional_.push_back(arg);
            continue;
        }
        std::string name = arg.substr(2), value;
        bool inlineValue = false;
        if (const auto eq = name.find('='); eq != std::string::npos)
        {
            value = name.substr(eq + 1);
            name = name.substr(0, eq);
            inlineValue = true;
        }
        const OptionSpec* spec = nullptr;
        for (const auto& s : specs_)
            if (s.name == name) spec = &s;
        if (!spec) throw InputError("unknown option --" + name + " (see --help)");
        if (spec->takes_value && !inlineValue)
        {
            if (i + 1 >= argc) throw InputError("option --" + name + " needs a value");
            value = argv[++i];
        }
        if (!spec->takes_value && inlineValue)
            throw InputError("option --" + name + " takes no value");
        if (values_.count(name) && !spec->repeatable)
            throw InputError("option --" + name + " given twice");
        values_[name].push_back(value);
    }
}

const std::string& Cli::positional(size_t i, const std::string& what) const
{
    if (i >= positional_.size()) throw InputError("missing argument " + what + " (see --help)");
    return positional_[i];
}

std::optional<std::string> Cli::get(const std::string& name) const
{
    auto it = values_.find(name);
    if (it == values_.end()) return std::nullopt;
    return it->second.back();
}

std::string Cli::require(const std::string& name) const
{
    auto v = get(name);
    if (!v) throw InputError("missing required option --" + name + " (see --help)");
    return *v;
}

std::vector<std::string> Cli::all(const std::string& name) const
{
    auto it = values_.find(name);
    return it == values_.end() ? std::vector<std::string>{} : it->second;
}

long long Cli::getInt(const std::string& name, long long def, long long lo, long long hi) const
{
    auto v = get(name);
    if (!v) return def;
    long long x = 0;
    if (!config::parseInt(*v, x) || x < lo || x > hi)
        throw InputError("option --" + name + " = " + *v + ": expected an integer in [" +
                             std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return x;
}

std::string Cli::usage() const
{
    std::string u = "usage: " + usage_ + "\noptions:\n";
    for (const auto& s : specs_)
        u += "  --" + s.name + (s.takes_value ? " VALUE" : "") + (s.repeatable ? " (repeatable)" : "") +
             "  " + s.help + "\n";
    return u;
}

void registerAllClasses()
{
    motion::registerClasses();
    sonar::registerClasses();
}

int runApp(const char* app_name, const std::function<int()>& body)
{
    // Library warnings go to stderr under the app's name.
    const std::string name = app_name;
    log::ScopedSink sink([name](log::Level level, const std::string& m) {
        std::cerr << name << (level == log::Level::Warning ? ": warning: " : ": ") << m << "\n";
    });
    try
    {
        registerAllClasses();
        return body();
    }
    catch (const InputError& e)
    {
        std::cerr << app_name << ": error: " << e.what() << std::endl;
        return 2;
    }
    catch (const std::exception& e)
    {
        std::cerr << app_name << ": internal error: " << e.what() << std::endl;
        return 1;
    }
}

}  // namespace amm::app
