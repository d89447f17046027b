#include "amm/app/RawlogRun.h"

#include <cmath>
#include <limits>

#include "amm/app/Localize.h"
#include "amm/app/StepSensors.h"
#include "amm/config/InputError.h"
#include "amm/io/MrptText.h"
#include "amm/core/Math.h"

namespace amm::app
{
std::vector<OptionSpec> rawlogRunOptions()
{
    return {{"rawlog", true, false, "input rawlog (required)"},
            {"out", true, false, "output folder (required)"},
            {"ground-truth", true, false, "trajectory to compare with: TUM or an MRPT ground-truth text file"},
            {"map", true, false, "map: beacons (MRPT INI .ini or landmark text file), or with [MetricMap] a .simplemap(.gz), .gridmap(.gz), ROS .yaml or image"},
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
    // The data first: a laser rawlog without MRPT's map sections is named as such.
    r.ds = data::loadRawlog(r.rawlog);
    try
    {
        r.map = loadMap(r.cfg, cli.get("map").value_or(""), r.rawlog);
    }
    catch (const InputError&)
    {
        // No map at all: a laser rawlog is named as such.
        if (!r.cfg.metric_map) StepSensors::checkCoverage(r.cfg, {}, r.ds);
        throw;
    }
    StepSensors::checkCoverage(r.cfg, r.map, r.ds);
    requireUsableObservations(r.cfg, r.map, r.ds);
    r.truth_file = cli.get("ground-truth");
    if (r.truth_file)
    {
        io::PathForm form;
        r.truth_poses = io::readGroundTruthPath(*r.truth_file, &form);
        // Indexed by frame: the 3/6-column forms, or a first column of integers.
        r.truth_by_frame = form == io::PathForm::XYPhi || form == io::PathForm::XYZYawPitchRoll;
        if (form == io::PathForm::TimeXYPhi || form == io::PathForm::TimeXYZYawPitchRoll)
        {
            r.truth_by_frame = true;
            for (const auto& p : r.truth_poses)
                if (p.t != std::floor(p.t)) r.truth_by_frame = false;
        }
        const auto& L = r.cfg.localize;
        const double c = std::cos(L.truth_origin_yaw_deg * kDegToRad), s = std::sin(L.truth_origin_yaw_deg * kDegToRad);
        for (auto& p : r.truth_poses)
        {
            const double x = p.x, y = p.y;
            p.x = L.truth_origin_x_m + c * x - s * y;
            p.y = L.truth_origin_y_m + s * x + c * y;
            p.yaw = motion::wrapToPi(p.yaw + L.truth_origin_yaw_deg * kDegToRad);
        }
    }
    return r;
}

std::vector<std::optional<motion::Pose2>> RawlogRun::truthAtSteps() const
{
    if (truth_by_frame)
    {
        std::vector<std::optional<motion::Pose2>> out(ds.steps.size());
        for (size_t i = 0; i < truth_poses.size(); ++i)
        {
            const long long k = static_cast<long long>(truth_poses[i].t) + cfg.localize.truth_frame_offset;
            if (k >= 0 && k < static_cast<long long>(out.size()))
                out[static_cast<size_t>(k)] = motion::Pose2{truth_poses[i].x, truth_poses[i].y, truth_poses[i].yaw};
        }
        return out;
    }
    std::vector<double> t;
    for (const auto& s : ds.steps) t.push_back(s.t);
    return alignTruth(truth_poses, t);
}

}  // namespace amm::app
