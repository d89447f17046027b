// amm-experiment CONFIG.ini --out DIR [--seed S] [--seeds K] [--jobs J] [--no-plots] [--set SECTION.KEY=VALUE ...]
// The thesis experiment (chapter 4): simulate, then run the static, adaptive and
// oracle filters on the same data and seed, for seeds S, S+1, …, S+K−1; writes
// one folder per seed (CSV, PNG plots, summary.json), the medians and
// interquartile ranges over seeds in summary.json, and the effective config.ini.
// --jobs J runs J seeds at once (default: every core); the outputs are the same
// whatever J.
#include <algorithm>
#include <iostream>
#include <thread>

#include "amm/app/Cli.h"
#include "amm/app/Experiment.h"
#include "amm/app/ProjectConfig.h"
#include "amm/core/Log.h"
#include "amm/io/OutputDir.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-experiment", [&] {
        using namespace amm;
        app::Cli cli(argc, argv,
                     {{"out", true, false, "output folder (required)"},
                      {"seed", true, false, "first seed (default: [simulation] seed)"},
                      {"seeds", true, false, "number of seeds K (default 1)"},
                      {"jobs", true, false, "seeds run at once (default: every core); outputs do not depend on it"},
                      {"no-plots", false, false, "skip the PNG plots"},
                      {"set", true, true, "override an INI key: SECTION.KEY=VALUE"}},
                     "amm-experiment CONFIG.ini --out DIR [--seed S] [--seeds K] [--jobs J] [--no-plots] [--set SECTION.KEY=VALUE ...]");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        const std::string ini = cli.positional(0, "CONFIG.ini");
        const auto cfg = app::loadProjectConfig(ini, cli.all("set"));
        app::ExperimentOptions opt;
        opt.first_seed = static_cast<uint64_t>(
            cli.getInt("seed", static_cast<long long>(cfg.sim.seed), 0, std::numeric_limits<long long>::max()));
        opt.seeds = static_cast<size_t>(cli.getInt("seeds", 1, 1, 100000));
        opt.plots = !cli.has("no-plots");
        const long long cores = std::max(1u, std::thread::hardware_concurrency());
        opt.jobs = static_cast<size_t>(cli.getInt("jobs", cores, 1, 4096));
        io::OutputDir out(cli.require("out"));
        out.write("config.ini", cfg.effectiveIni(opt.first_seed));
        const auto j = app::runExperiment(cfg, opt, out);
        out.commit();
        for (const auto& line : app::closingTable(j)) log::info(line);
        return 0;
    });
}
