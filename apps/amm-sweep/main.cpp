// amm-sweep SWEEP.ini --out DIR [--jobs J] [--shard K/N] [--plots] [--no-plots]
// amm-sweep --merge DIR... --out OUT [--no-plots]
// amm-experiment over a grid of configuration values × seeds × INIs
// (app/Sweep.h; every key of SWEEP.ini in ini/sweep_example.ini). Locally it
// runs J tasks at once (default: every core) and merges; with --shard K/N it
// runs the K-th of N shards (a Slurm array task: scripts/slurm/sweep.sbatch)
// and --merge combines the shards' folders into sweep.csv, sweep.json and one
// PNG per swept key.
#include <algorithm>
#include <iostream>
#include <thread>

#include "amm/app/Cli.h"
#include "amm/app/Sweep.h"
#include "amm/config/InputError.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-sweep", [&] {
        using namespace amm;
        app::Cli cli(argc, argv,
                     {{"out", true, false, "output folder (required)"},
                      {"jobs", true, false, "tasks run at once (default: every core)"},
                      {"shard", true, false, "run shard K of N only (0 <= K < N), e.g. $SLURM_ARRAY_TASK_ID/4"},
                      {"plots", false, false, "also each task's per-seed PNGs (off by default)"},
                      {"merge", false, false, "merge the sweep folders given as arguments into --out"},
                      {"no-plots", false, false, "skip the sweep_<KEY>.png figures of the merge"}},
                     "amm-sweep SWEEP.ini --out DIR [--jobs J] [--shard K/N] [--plots] [--no-plots]\n"
                     "       amm-sweep --merge DIR... --out OUT [--no-plots]");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        const std::string out = cli.require("out");
        if (cli.has("merge"))
        {
            if (cli.has("shard") || cli.has("jobs") || cli.has("plots"))
                throw InputError("--merge takes sweep folders and --out (and --no-plots) only");
            if (cli.positional().empty()) throw InputError("--merge: expected one or more sweep folders");
            app::mergeSweep(cli.positional(), out, !cli.has("no-plots"));
            return 0;
        }
        if (cli.has("no-plots") && cli.has("shard")) throw InputError("--no-plots: a shard does not merge (give it to --merge)");
        if (cli.positional().size() > 1) throw InputError("expected one SWEEP.ini (did you mean --merge?)");
        const auto plan = app::readSweep(cli.positional(0, "SWEEP.ini"));
        app::SweepOptions opt;
        const long long cores = std::max(1u, std::thread::hardware_concurrency());
        opt.jobs = static_cast<size_t>(cli.getInt("jobs", cores, 1, 4096));
        if (const auto s = cli.get("shard")) std::tie(opt.shard, opt.shards) = app::parseShard(*s);
        opt.plots = cli.has("plots");
        opt.merge_plots = !cli.has("no-plots");
        app::runSweep(plan, opt, out);
        return 0;
    });
}
