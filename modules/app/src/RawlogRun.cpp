#include "amm/app/RawlogRun.h"

#include <limits>

#include "amm/app/Localize.h"

namespace amm::app
{
std::vector<OptionSpec> rawlogRunOptions()
{
    return {{"rawlog", true, false, "input rawlog (required)"},
            {"out", true, false, "output folder (required)"},
            {"ground-truth", true, false, "TUM trajectory to compare with"},
            {"map", true, false, "beacon map file in MRPT's INI form"},
            {"seed", true, false, "random seed (default: [simulation] seed)"},
            {"set", true, true, "override an INI key: SECTION.KEY=VALUE"}};
}

RawlogRun loadRawlogRun(const Cli& cli)
{
    RawlogRun r;
    r.ini = cli.positional(0, "CONFIG.ini");
    r.cfg = loadProjectConfig(r.ini, cli.all("set"));
    r.rawlog = cli.require("rawlog");
    cli.require("out");
    r.seed = static_cast<uint64_t>(
        cli.getInt("seed", static_cast<long long>(r.cfg.sim.seed), 0, std::numeric_limits<long long>::max()));
    r.map = loadMap(r.cfg, cli.get("map").value_or(""), r.rawlog);
    r.truth_file = cli.get("ground-truth");
    if (r.truth_file) r.truth_poses = io::readTum(*r.truth_file);
    r.ds = data::loadRawlog(r.rawlog);
    return r;
}

std::vector<std::optional<motion::Pose2>> RawlogRun::truthAtSteps() const
{
    std::vector<double> t;
    for (const auto& s : ds.steps) t.push_back(s.t);
    return alignTruth(truth_poses, t);
}

}  // namespace amm::app
