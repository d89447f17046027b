// amm-sonar-motion IN --out DIR [--pings-per-block K] [--step S] [--ini FILE] [--set SECTION.KEY=VALUE]
// Landmark matching and rigid motion between overlapping blocks (BlockMotion.h).
#include <iostream>

#include "amm/app/Cli.h"
#include "amm/io/IniReader.h"
#include "amm/sonar/SonarApps.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-sonar-motion", [&] {
        const amm::app::Cli cli(
            argc, argv,
            {{"out", true, false, "output folder"},
             {"pings-per-block", true, false, "pings per block (default 64)"},
             {"step", true, false, "a block starts every STEP pings (default 32: half overlap)"},
             {"ini", true, false, "INI file with [sonar_processing] and [sonar_motion]"},
             {"set", true, true, "override SECTION.KEY=VALUE"}},
            "amm-sonar-motion IN(.xtf|.rawlog) --out DIR");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        amm::sonar::SonarMotionOptions o;
        o.input = cli.positional(0, "IN");
        o.out_dir = cli.require("out");
        o.pings_per_block = static_cast<size_t>(
            cli.getInt("pings-per-block", static_cast<long long>(o.pings_per_block), 1, 1000000));
        o.step_pings = static_cast<size_t>(cli.getInt("step", static_cast<long long>(o.pings_per_block / 2 > 0 ? o.pings_per_block / 2 : 1), 1, 1000000));
        auto ini = cli.get("ini") ? amm::io::IniReader(*cli.get("ini"))
                                  : amm::io::IniReader::fromText("", "(defaults)");
        for (const auto& s : cli.all("set")) ini.applyOverride(s);
        o.processing.fromIni(ini);
        o.matching.fromIni(ini);
        ini.checkUnknown();
        amm::io::IniWriter w;
        o.processing.toIni(w);
        o.matching.toIni(w);
        o.effective_ini = w.str();
        std::cout << amm::sonar::runSonarMotion(o) << std::endl;
        return 0;
    });
}
