// amm-localize CONFIG.ini --rawlog FILE --out DIR [--mode static|adaptive|oracle]
//              [--ground-truth FILE] [--true-params FILE] [--map FILE]
//              [--seed S] [--set SECTION.KEY=VALUE ...]
// Runs the particle filter over a rawlog (GUI-less playback) and writes
// trajectory.tum, steps.csv, summary.json and the effective config.ini.
#include <iostream>

#include "amm/app/Cli.h"
#include "amm/app/Localize.h"
#include "amm/app/RawlogRun.h"
#include "amm/io/OutputDir.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-localize", [&] {
        using namespace amm;
        auto options = app::rawlogRunOptions();
        options.push_back({"mode", true, false, "static (default), adaptive (online EM) or oracle"});
        options.push_back({"true-params", true, false, "true_params.csv for oracle mode (default: beside the rawlog)"});
        options.push_back({"no-plots", false, false, "skip trajectory.png and error.png"});
        app::Cli cli(argc, argv, options, "amm-localize CONFIG.ini --rawlog FILE --out DIR [options]");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        const app::Mode mode = app::parseMode(cli.get("mode").value_or("static"));
        const app::RawlogRun in = app::loadRawlogRun(cli);
        io::OutputDir out(cli.require("out"));
        app::localize(in, mode, cli.get("true-params").value_or(""), out, !cli.has("no-plots"));
        out.commit();
        return 0;
    });
}
