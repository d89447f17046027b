// amm-xtf2rawlog IN.xtf OUT.rawlog [--pings-per-block K]
// XTF side-scan file → MRPT rawlog of CObservationSideScan blocks (SideScanIo.h).
#include <iostream>

#include "amm/app/Cli.h"
#include "amm/app/SonarApps.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-xtf2rawlog", [&] {
        const amm::app::Cli cli(argc, argv,
                                {{"pings-per-block", true, false,
                                  "pings per CObservationSideScan block (default 64)"}},
                                "amm-xtf2rawlog IN.xtf OUT.rawlog [--pings-per-block K]");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        const auto k = cli.getInt("pings-per-block", static_cast<long long>(amm::app::kDefaultPingsPerBlock), 1, 1000000);
        std::cout << amm::app::convertXtfToRawlog(cli.positional(0, "IN.xtf"), cli.positional(1, "OUT.rawlog"),
                                                  static_cast<size_t>(k))
                  << std::endl;
        return 0;
    });
}
