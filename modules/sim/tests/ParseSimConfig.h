// Reading a SimConfig from INI text, shared by the sim tests.
#pragma once

#include <string>

#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/sim/SimConfig.h"

namespace amm::sim::test
{
/// The configuration of `text` (read strictly, as the apps do).
inline SimConfig parse(const std::string& text)
{
    auto ini = config::IniReader::fromText(text, "test.ini");
    SimConfig c;
    c.fromIni(ini);
    ini.checkUnknown();
    return c;
}

/// The InputError message of parsing `text`, or "" if it parses.
inline std::string errorOf(const std::string& text)
{
    try
    {
        parse(text);
    }
    catch (const InputError& e)
    {
        return e.what();
    }
    return "";
}
}  // namespace amm::sim::test
