#include "amm/sim/Summary.h"

#include <mrpt/version.h>

namespace amm::sim
{
const char* projectVersion() { return AMM_PROJECT_VERSION; }

nlohmann::json summaryJson(const SimConfig& cfg, const SimResult& r, double wall_seconds)
{
    using nlohmann::json;
    json j;
    j["seed"] = r.seed;
    j["steps"] = cfg.steps;
    j["dt"] = cfg.dt;
    json lm = json::array();
    for (const auto& b : r.map.beacons) lm.push_back({{"id", b.id}, {"x", b.x}, {"y", b.y}});
    j["landmarks"] = lm;
    const auto& x0 = r.truth.front();
    j["initial_pose"] = {{"mode", cfg.initial_pose == InitialPose::Fixed ? "fixed" : "uniform"},
                         {"x", x0.x},
                         {"y", x0.y},
                         {"yaw_rad", x0.yaw}};
    json ch = json::array();
    for (const auto& c : cfg.changes) ch.push_back({{"key", c.key}, {"step", c.step}, {"change", c.text()}});
    j["changes"] = ch;
    if (cfg.controls.profile == ControlProfile::Survey && cfg.controls.survey_path)
    {
        const auto& path = *cfg.controls.survey_path;
        json lines = json::array();
        for (const auto& l : path.lines())
            lines.push_back({{"kind", l.kind == SurveyLine::Kind::Tie ? "tie" : "survey"},
                             {"pass", l.pass},
                             {"index", l.index},
                             {"t_start", l.t_start},
                             {"t_end", l.t_end},
                             {"from", {l.from.x, l.from.y}},
                             {"to", {l.to.x, l.to.y}}});
        j["survey"] = {{"steps", path.steps(cfg.dt)},
                       {"duration_s", path.duration()},
                       {"pass_start_steps", path.passStartSteps(cfg.dt)},
                       {"lines", lines}};
    }
    j["outputs"] = {"simulation.rawlog", "ground_truth.tum", "map.ini", "true_params.csv", "config.ini"};
    j["wall_seconds"] = wall_seconds;
    j["versions"] = {{"mrpt", MRPT_version_str}, {"amm", projectVersion()}};
    return j;
}

}  // namespace amm::sim
