#include "amm/app/Localize.h"

#include <mrpt/version.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "amm/sim/Summary.h"

namespace amm::app
{
RunTrace runFilter(const ProjectConfig& cfg, const data::Dataset& ds, const io::BeaconMap& map, uint64_t seed,
                   const motion::MotionParams& params, const std::vector<motion::MotionParams>* per_step_params)
{
    const auto t0 = std::chrono::steady_clock::now();
    filter::FilterConfig fc = cfg.filter;
    fc.keep_history = false;  // static and oracle runs need no smoother
    filter::ParticleFilter pf(fc, map, params, seed);
    pf.initialize();
    RunTrace run;
    run.param_names = params.namesInUse();
    for (size_t k = 0; k < ds.steps.size(); ++k)
    {
        if (per_step_params) pf.setParams(per_step_params->at(k));
        run.stats.push_back(pf.step(ds.steps[k]));
        run.t.push_back(ds.steps[k].t);
        run.params.push_back(pf.params());
    }
    run.rejected_observations = pf.rejectedObservations();
    run.unknown_beacon_measurements = pf.unknownBeaconMeasurements();
    run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return run;
}

std::vector<std::optional<motion::Pose2>> alignTruth(const std::vector<io::TimedPose2>& truth,
                                                     const std::vector<double>& t)
{
    std::vector<std::optional<motion::Pose2>> out(t.size());
    if (truth.empty()) return out;
    constexpr double kTol = 1e-3;
    size_t j = 0;
    for (size_t k = 0; k < t.size(); ++k)
    {
        const double tk = t[k];
        if (tk < truth.front().t - kTol || tk > truth.back().t + kTol) continue;
        while (j + 1 < truth.size() && truth[j + 1].t <= tk) ++j;
        if (j + 1 >= truth.size() || std::abs(truth[j].t - tk) <= kTol)
        {
            out[k] = motion::Pose2{truth[j].x, truth[j].y, truth[j].yaw};
            continue;
        }
        const auto& a = truth[j];
        const auto& b = truth[j + 1];
        const double f = (tk - a.t) / (b.t - a.t);
        out[k] = motion::Pose2{a.x + f * (b.x - a.x), a.y + f * (b.y - a.y),
                               motion::wrapToPi(a.yaw + f * motion::wrapToPi(b.yaw - a.yaw))};
    }
    return out;
}

ErrorFigures errorFigures(const RunTrace& run, const std::vector<std::optional<motion::Pose2>>& truth, size_t from,
                          size_t to)
{
    ErrorFigures e;
    double s2 = 0, s1 = 0, sy = 0;
    for (size_t k = from; k < std::min(to, run.stats.size()); ++k)
    {
        if (!truth[k]) continue;
        const auto& est = run.stats[k].estimate;
        const double d = std::hypot(est.x - truth[k]->x, est.y - truth[k]->y);
        const double dy = motion::wrapToPi(est.yaw - truth[k]->yaw);
        s2 += d * d;
        s1 += d;
        sy += dy * dy;
        ++e.steps_with_truth;
    }
    if (e.steps_with_truth)
    {
        const double n = static_cast<double>(e.steps_with_truth);
        e.rmse_xy = std::sqrt(s2 / n);
        e.mean_err_xy = s1 / n;
        e.rmse_yaw = std::sqrt(sy / n);
    }
    return e;
}

std::string formatStepsCsv(const RunTrace& run, const std::vector<std::optional<motion::Pose2>>& truth)
{
    std::string out = "step,true_x,true_y,true_yaw,est_x,est_y,est_yaw,err_xy,ess";
    for (const auto& n : run.param_names) out += "," + n;
    out += "\n";
    char buf[64];
    auto num = [&](double x) {
        std::snprintf(buf, sizeof(buf), "%.9g", x);
        return std::string(buf);
    };
    for (size_t k = 0; k < run.stats.size(); ++k)
    {
        const auto& e = run.stats[k].estimate;
        out += std::to_string(k + 1);
        if (truth[k])
            out += "," + num(truth[k]->x) + "," + num(truth[k]->y) + "," + num(truth[k]->yaw);
        else
            out += ",,,";
        out += "," + num(e.x) + "," + num(e.y) + "," + num(e.yaw);
        out += truth[k] ? "," + num(std::hypot(e.x - truth[k]->x, e.y - truth[k]->y)) : std::string(",");
        out += "," + num(run.stats[k].ess);
        for (const auto& n : run.param_names) out += "," + num(run.params[k].get(n));
        out += "\n";
    }
    return out;
}

std::string formatTrajectory(const RunTrace& run)
{
    std::vector<io::TimedPose2> poses;
    for (size_t k = 0; k < run.stats.size(); ++k)
        poses.push_back({run.t[k], run.stats[k].estimate.x, run.stats[k].estimate.y, run.stats[k].estimate.yaw});
    return io::formatTum(poses);
}

nlohmann::json versionsJson() { return {{"mrpt", MRPT_version_str}, {"amm", sim::projectVersion()}}; }

}  // namespace amm::app
