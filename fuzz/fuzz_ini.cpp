// Fuzz target: the project configuration loader (amm::app::loadProjectConfig:
// strict INI parsing, every section's bounds and enums) on arbitrary text.
// Acceptable: a configuration or InputError. And a configuration that
// loads must round-trip: its effective INI (what every run writes as
// config.ini, "itself a valid input") must load again and reproduce itself.
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "amm/app/ProjectConfig.h"
#include "amm/config/InputError.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string& path = amm::fuzz::writeInput(data, size, ".ini");
    amm::app::ProjectConfig cfg;
    try
    {
        cfg = amm::app::loadProjectConfig(path, {});
    }
    catch (const amm::InputError&)
    {
        return 0;
    }
    const std::string eff = cfg.effectiveIni(cfg.sim.seed);
    const std::string& path2 =
        amm::fuzz::writeInput(reinterpret_cast<const uint8_t*>(eff.data()), eff.size(), ".ini");
    try
    {
        const auto again = amm::app::loadProjectConfig(path2, {});
        if (again.effectiveIni(again.sim.seed) != eff)
        {
            std::fprintf(stderr, "effective configuration does not reproduce itself:\n%s\n", eff.c_str());
            std::abort();
        }
    }
    catch (const amm::InputError& e)
    {
        std::fprintf(stderr, "effective configuration does not load again: %s\n%s\n", e.what(), eff.c_str());
        std::abort();
    }
    return 0;
}
