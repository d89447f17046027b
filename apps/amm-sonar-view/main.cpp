// amm-sonar-view IN --out DIR [--pings-per-block K] [--ini FILE] [--set SECTION.KEY=VALUE]
// Waterfalls (raw, processed with landmarks), pings.csv, landmarks.csv, summary.json.
#include <iostream>

#include "amm/app/Cli.h"
#include "amm/app/ProjectConfig.h"
#include "amm/app/SonarApps.h"
#include "amm/sonar/BlockMotion.h"
#include "amm/config/IniReader.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-sonar-view", [&] {
        const amm::app::Cli cli(
            argc, argv,
            {{"out", true, false, "output folder"},
             {"pings-per-block", true, false, "pings per block for XTF input (default 64)"},
             {"ini", true, false, "INI file with a [sonar_processing] section"},
             {"set", true, true, "override SECTION.KEY=VALUE"}},
            "amm-sonar-view IN(.xtf|.rawlog) --out DIR");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        amm::app::SonarViewOptions o;
        o.input = cli.positional(0, "IN");
        o.out_dir = cli.require("out");
        o.pings_per_block = static_cast<size_t>(
            cli.getInt("pings-per-block", static_cast<long long>(o.pings_per_block), 1, 1000000));
        // The whole project configuration: any of the project's INI files will do.
        o.processing = amm::app::loadProjectConfig(cli.get("ini").value_or(""), cli.all("set")).sonar_processing;
        amm::config::IniWriter w;
        o.processing.toIni(w);
        o.effective_ini = w.str();
        std::cout << amm::app::runSonarView(o) << std::endl;
        return 0;
    });
}
