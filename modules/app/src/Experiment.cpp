#include "amm/app/Experiment.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <thread>

#include "amm/app/Plots.h"
#include "amm/app/Statistics.h"
#include "amm/config/InputError.h"
#include "amm/core/Log.h"
#include "amm/config/IniReader.h"
#include "amm/io/OutputDir.h"

namespace amm::app
{
std::vector<motion::VelocityNoise> oracleParams(const sim::SimResult& sim)
{
    std::vector<motion::VelocityNoise> out = sim.true_params;
    for (size_t k = 0; k < out.size(); ++k)
    {
        const auto& d = sim.true_drift[k];
        const auto& u = std::get<motion::VelocityControl>(sim.dataset.steps[k].u);
        out[k].b[0] += u.v * (d.mul_V - 1.0) - d.add_V;
        out[k].b[1] += u.w * (d.mul_W - 1.0) - d.add_W;
    }
    return out;
}

size_t changeStep(const sim::SimConfig& cfg)
{
    size_t s = static_cast<size_t>(cfg.steps) + 1;
    for (const auto& c : cfg.changes) s = std::min(s, static_cast<size_t>(c.step));
    return s;
}

size_t changeStep(const ProjectConfig& cfg)
{
    size_t s = changeStep(cfg.sim);
    if (cfg.sonar && !cfg.sonar->dvl_changes.empty())
        s = std::min(s, static_cast<size_t>(cfg.sonar->dvl_changes[0]));
    return s;
}

RunTrace deadReckoningTrace(const sim::SimResult& sim, const motion::VelocityNoise& params)
{
    const auto poses = motion::VelocityModel::deadReckoning(sim.truth.at(0), data::velocityControls(sim.dataset));
    RunTrace r;
    r.names = motion::VelocityNoise::names();
    r.param_names = motion::namesInUse(params, r.names);
    for (size_t k = 1; k < poses.size(); ++k)
    {
        filter::StepStats st;
        st.estimate = poses[k];
        st.ess = 1;
        r.stats.push_back(st);
        r.t.push_back(sim.dataset.steps[k - 1].t);
        r.params.push_back(params);
    }
    return r;
}

namespace
{
/// Truth of the simulated poses x_1..x_T as optional poses.
std::vector<std::optional<motion::Pose2>> truthOf(const sim::SimResult& s)
{
    std::vector<std::optional<motion::Pose2>> t;
    for (size_t k = 1; k < s.truth.size(); ++k) t.emplace_back(s.truth[k]);
    return t;
}
}  // namespace

namespace
{
/// Per-seed figures gathered over the seeds: [mode][metric] and [parameter].
struct Aggregates
{
    std::map<std::string, std::map<std::string, std::vector<double>>> metric;
    std::map<std::string, std::vector<double>> learned, truth_final, wall_per_step, eff_true, eff_learned;
    /// [em] learn_range_noise / learn_bearing_noise: the learned and true
    /// std at the end, per seed, under "range_std" / "bearing_std".
    std::map<std::string, std::vector<double>> sensor_std_learned, sensor_std_true;
    /// [channel][rise_steps|settled_error|rise_missed] per seed.
    std::map<std::string, std::map<std::string, std::vector<double>>> adaptation;

    /// Appends `o`'s figures after these (seeds are merged in seed order).
    void append(const Aggregates& o)
    {
        const auto cat = [](std::map<std::string, std::vector<double>>& a,
                            const std::map<std::string, std::vector<double>>& b) {
            for (const auto& [k, v] : b) a[k].insert(a[k].end(), v.begin(), v.end());
        };
        for (const auto& [mode, ms] : o.metric) cat(metric[mode], ms);
        cat(learned, o.learned);
        cat(truth_final, o.truth_final);
        cat(wall_per_step, o.wall_per_step);
        cat(eff_true, o.eff_true);
        cat(eff_learned, o.eff_learned);
        cat(sensor_std_learned, o.sensor_std_learned);
        cat(sensor_std_true, o.sensor_std_true);
        for (const auto& [channel, ms] : o.adaptation) cat(adaptation[channel], ms);
    }
};
// A field added to Aggregates must be appended in append() too, or --jobs
// would drop it: this fails to compile until both are updated.
static_assert(sizeof(Aggregates) == 2 * sizeof(Aggregates::metric) + 7 * sizeof(Aggregates::learned),
              "Aggregates has a field that Aggregates::append does not merge");

/// How fast and how well the adaptive run's effective variance s_c (at the
/// operating point `op`) follows the truth, per channel (docs/em.md#adaptation-metrics):
///   rise_steps     rows k ≥ after_from until |s_learned,k / s_true,k − 1| ≤ 0.25
///                  first holds (the steps left, T − after_from, if it never does);
///   settled_error  median over the rows of the second half (k ≥ T/2) of
///                  |log(s_learned,k / s_true,k)|.
/// truthAt(k) is the true noise of row k (step k + 1).
template <class TruthAt>
void adaptationJson(const RunTrace& adaptive, const TruthAt& truthAt, const motion::NoiseNames& vn,
                    const std::vector<int>& channels, const motion::Regressor& op, size_t after_from, size_t T,
                    nlohmann::json& js, Aggregates& agg)
{
    const size_t rows = std::min(adaptive.params.size(), T);
    for (int c : channels)
    {
        const std::string cn = vn.channel[c];
        size_t rise = rows > after_from ? rows - after_from : 0;
        bool reached = false;
        std::vector<double> err;
        for (size_t k = after_from; k < rows; ++k)
        {
            const double r = adaptive.params[k].variance(c, op) / truthAt(k).variance(c, op);
            if (std::abs(r - 1.0) <= 0.25)
            {
                rise = k - after_from;
                reached = true;
                break;
            }
        }
        for (size_t k = T / 2; k < rows; ++k)
            err.push_back(std::abs(std::log(adaptive.params[k].variance(c, op) / truthAt(k).variance(c, op))));
        const double settled = median(err);
        js["adaptation"][cn] = {{"rise_steps", rise}, {"reached", reached}, {"settled_error", settled}};
        agg.adaptation[cn]["rise_steps"].push_back(static_cast<double>(rise));
        agg.adaptation[cn]["rise_missed"].push_back(reached ? 0.0 : 1.0);
        agg.adaptation[cn]["settled_error"].push_back(settled);
    }
}

/// RMSE over the mission, before and after the change and over the last half, into the
/// seed's JSON and the aggregates.
nlohmann::json errorJson(const RunTrace& r, const std::vector<std::optional<motion::Pose2>>& truth, size_t after_from,
                         size_t T, const std::string& mode, Aggregates& agg)
{
    const auto all = errorFigures(r, truth), after = errorFigures(r, truth, after_from),
               half = errorFigures(r, truth, T / 2), before = errorFigures(r, truth, 0, after_from);
    agg.metric[mode]["rmse_xy"].push_back(all.rmse_xy);
    agg.metric[mode]["rmse_before_change"].push_back(before.rmse_xy);
    agg.metric[mode]["rmse_after_change"].push_back(after.rmse_xy);
    agg.metric[mode]["rmse_last_half"].push_back(half.rmse_xy);
    return {{"rmse_xy", all.rmse_xy},
            {"rmse_before_change", before.rmse_xy},
            {"rmse_after_change", after.rmse_xy},
            {"rmse_last_half", half.rmse_xy}};
}

/// The learned and true parameters at the end, and the effective variances of
/// `channels` at the operating point `op`, into the seed's JSON and the aggregates.
void paramsJson(const RunTrace& adaptive, const motion::NoiseTable& truth_final, const motion::NoiseNames& vn,
                const std::vector<std::string>& names, const std::vector<int>& channels, const motion::Regressor& op,
                nlohmann::json& js, Aggregates& agg)
{
    const motion::NoiseTable& pf = adaptive.params.back();
    for (const auto& n : names)
    {
        agg.learned[n].push_back(motion::parameter(pf, vn, n));
        agg.truth_final[n].push_back(motion::parameter(truth_final, vn, n));
        js["params_final"][n] = motion::parameter(pf, vn, n);
        js["params_true_final"][n] = motion::parameter(truth_final, vn, n);
    }
    for (int c : channels)
    {
        const std::string cn = vn.channel[c];
        const double et = truth_final.variance(c, op), el = pf.variance(c, op);
        agg.eff_true[cn].push_back(et);
        agg.eff_learned[cn].push_back(el);
        js["effective_variance"][cn] = {{"true", et}, {"learned", el}, {"ratio", el / et}};
    }
    js["operating_point"] = {{vn.regressor[0], op.r1}, {vn.regressor[1], op.r2}};
}

/// [em] learn_range_noise / learn_bearing_noise: the range std [m] and bearing
/// std [deg] the adaptive filter weighed the last step with against the
/// simulator's, into the seed's JSON and the aggregates.
void sensorStdJson(const RunTrace& adaptive, const sim::SimResult& sim, nlohmann::json& js, Aggregates& agg)
{
    for (const auto& [name, learned, truth] : {std::tuple{"range_std", &adaptive.range_std, &sim.true_range_std},
                                               std::tuple{"bearing_std", &adaptive.bearing_std, &sim.true_bearing_std}})
    {
        if (learned->empty() || truth->empty()) continue;
        const double l = learned->back(), t = truth->back();
        js[name] = {{"learned", l}, {"true", t}, {"ratio", l / t}};
        agg.sensor_std_learned[name].push_back(l);
        agg.sensor_std_true[name].push_back(t);
    }
}

/// error.png, params_V.png, params_W.png, weights.png, trajectory.png of one
/// seed, from the CSVs just staged.
void plotSeed(const ProjectConfig& cfg, const sim::SimResult& sim, uint64_t seed, size_t change, size_t T,
              const motion::Regressor& op, const std::string& dir, io::OutputDir& out)
{
    const auto& names = cfg.motion.names();
    const std::vector<std::string> channels = cfg.motion.isVelocity() ? std::vector<std::string>{"V", "W"}
                                                                        : std::vector<std::string>{"X", "Y", "P"};
    nlohmann::json spec;
    spec["kind"] = "experiment";
    for (const char* mn : {"static", "adaptive", "oracle"}) spec["steps"][mn] = out.stagedPath(dir + "steps_" + mn + ".csv");
    spec["dead_reckoning"] = out.stagedPath(dir + "steps_dead_reckoning.csv");
    spec["true_params"] = out.stagedPath(dir + "true_params.csv");
    spec["change_step"] = change <= T ? nlohmann::json(change) : nlohmann::json(nullptr);
    spec["a_min"] = cfg.mstep.a_min;
    spec["op"] = {op.r1, op.r2};
    spec["beacons"] = nlohmann::json::array();
    if (!cfg.sonar)  // the sonar mission has no beacons in its rawlog
        for (const auto& b : sim.map.beacons) spec["beacons"].push_back({b.x, b.y});
    spec["title"] = cfg.path + ", seed " + std::to_string(seed);
    spec["channels"] = channels;
    spec["coefficients"] = {names.coefficient[0], names.coefficient[1], names.coefficient[2]};
    std::vector<std::string> pngs = {"error.png", "weights.png", "trajectory.png"};
    for (const auto& ch : channels) pngs.push_back("params_" + ch + ".png");
    if (cfg.sonar_landmarks)
    {
        spec["landmarks"] = out.stagedPath(dir + "landmarks_adaptive.csv");
        spec["revisits"] = out.stagedPath(dir + "revisits_adaptive.csv");
        if (cfg.sonar)
            spec["swath_m"] = std::sqrt(std::max(0.0, cfg.sonar->slant_range_m * cfg.sonar->slant_range_m -
                                                          cfg.sonar->altitude_m * cfg.sonar->altitude_m));
        pngs.push_back("map.png");
    }
    runPlots(spec, pngs, dir, out);
}

/// Simulates one seed, runs every mode on it, writes the seed's folder; returns its summary.
nlohmann::json runSeed(const ProjectConfig& cfg, const ExperimentOptions& opt, uint64_t seed, Aggregates& agg,
                       io::OutputDir& out, Progress& progress, const std::string& label)
{
    const size_t T = static_cast<size_t>(cfg.sim.steps);
    const size_t change = changeStep(cfg);
    const size_t afterFrom = change <= T ? change - 1 : T / 2;  // row index of the first step after the change
    sim::SimResult sim = sim::simulate(cfg.sim, seed);
    std::optional<sonar::SonarSimStats> sonarStats;
    if (cfg.sonar) sonarStats = sonar::addSonar(sim, *cfg.sonar, seed);
    // One SIFT pass per block, shared by the static, adaptive and oracle runs.
    const auto features = cfg.sonar_landmarks ? std::make_shared<sonar::FeatureCache>(cfg.sonar_processing) : nullptr;
    const auto oracle = oracleParams(sim);
    const auto truth = truthOf(sim);
    const sonar::TrueTrack track = cfg.sonar_landmarks ? sonar::TrueTrack::ofSimulation(sim) : sonar::TrueTrack{};
    const auto& start = std::get<motion::VelocityNoise>(cfg.motion.noise);
    const std::string dir = "seed_" + std::to_string(seed) + "/";
    nlohmann::json js;
    js["seed"] = seed;
    std::map<Mode, RunTrace> runs;
    for (Mode m : {Mode::Static, Mode::Adaptive, Mode::Oracle})
    {
        const std::string mn = modeName(m);
        progress.setLabel(label + ", " + mn);
        RunTrace r = runFilter<motion::VelocityModel>(cfg, sim.dataset, RunMaps{sim.map, {}}, seed, m, start, &oracle, features,
                                                      &progress, &track);
        js["modes"][mn] = errorJson(r, truth, afterFrom, T, mn, agg);
        js["modes"][mn]["wall_seconds"] = r.wall_seconds;
        js["modes"][mn]["log_evidence"] = r.log_evidence;
        if (cfg.sonar_landmarks)
        {
            js["modes"][mn]["sonar"] = sonarJson(r);
            auto& m = agg.metric[mn];
            m["sonar_matched"].push_back(static_cast<double>(r.sonar_matched));
            m["sonar_pairs_same_side"].push_back(static_cast<double>(r.sonar_pairs_same_side));
            m["sonar_pairs_opposite_side"].push_back(static_cast<double>(r.sonar_pairs_opposite_side));
            if (!r.sonar_audit.empty())
            {
                const sonar::AuditCounts n = sonar::sum(r.sonar_audit);
                m["sonar_right"].push_back(static_cast<double>(n.right));
                m["sonar_wrong"].push_back(static_cast<double>(n.wrong));
                m["sonar_missed_gate"].push_back(static_cast<double>(n.missed_gate));
            }
        }
        agg.wall_per_step[mn].push_back(r.wall_seconds / static_cast<double>(T));
        out.write(dir + "steps_" + mn + ".csv", formatStepsCsv(r, truth, true));
        if (cfg.sonar_landmarks && m == Mode::Adaptive)
        {
            out.write(dir + "landmarks_adaptive.csv", formatLandmarksCsv(r));
            out.write(dir + "revisits_adaptive.csv", formatRevisitsCsv(r));
            out.write(dir + "associations_adaptive.csv", formatAssociationsCsv(r));
        }
        runs.emplace(m, std::move(r));
    }
    // The controls (the DVL's velocities on a sonar run) integrated from the
    // true start: what the vehicle knows without any observation.
    const RunTrace dr = deadReckoningTrace(sim, start);
    js["modes"]["dead_reckoning"] = errorJson(dr, truth, afterFrom, T, "dead_reckoning", agg);
    out.write(dir + "steps_dead_reckoning.csv", formatStepsCsv(dr, truth));
    if (sonarStats) js["sonar"] = sonarJson(*sonarStats);
    const auto us = data::velocityControls(sim.dataset);
    motion::Regressor op;
    for (const auto& u : us) op.r1 += u.v / static_cast<double>(us.size()), op.r2 += u.w / static_cast<double>(us.size());
    paramsJson(runs.at(Mode::Adaptive), oracle.back(), motion::VelocityNoise::names(), cfg.motion.namesInUse(),
               {motion::VelocityModel::V, motion::VelocityModel::W}, op, js, agg);
    adaptationJson(runs.at(Mode::Adaptive), [&](size_t k) -> const motion::NoiseTable& { return oracle.at(k); },
                   motion::VelocityNoise::names(), {motion::VelocityModel::V, motion::VelocityModel::W}, op,
                   afterFrom, T, js, agg);
    sensorStdJson(runs.at(Mode::Adaptive), sim, js, agg);
    js["em_updates"] = runs.at(Mode::Adaptive).em_updates;
    js["em_uninformed_updates"] = runs.at(Mode::Adaptive).em_uninformed_updates;
    js["em_change_alarms"] = runs.at(Mode::Adaptive).em_change_alarms;
    js["em_change_alarm_channels"] = runs.at(Mode::Adaptive).em_change_alarm_channels;
    out.write(dir + "true_params.csv", sim::formatTrueParamsCsv(sim));
    out.write(dir + "summary.json", js.dump(2) + "\n");
    if (opt.plots) plotSeed(cfg, sim, seed, change, T, op, dir, out);
    out.commitFolder(dir);  // this seed's outputs are final now
    return js;
}

/// Dead reckoning of the laser world: the odometry integrated from the true start.
RunTrace odometryDeadReckoning(const sim::SimResult& sim, const motion::OdometryNoise& params)
{
    RunTrace r;
    r.names = motion::OdometryNoise::names();
    r.param_names = motion::namesInUse(params, r.names);
    motion::Pose2 x = sim.truth.at(0);
    for (const auto& s : sim.dataset.steps)
    {
        const auto& u = std::get<motion::OdometryControl>(s.u);
        x = motion::OdometryModel::compose(x, {u.dx, u.dy, u.dyaw});
        filter::StepStats st;
        st.estimate = x;
        st.ess = 1;
        r.stats.push_back(st);
        r.t.push_back(s.t);
        r.params.push_back(params);
    }
    return r;
}

/// One seed of the laser world: simulate, then the odometry model's filter
/// in every mode on MRPT's grid (the oracle with the true odometry noise of
/// every step); returns the seed's summary.
nlohmann::json runLaserSeed(const ProjectConfig& cfg, const ExperimentOptions& opt, uint64_t seed,
                            const std::shared_ptr<const maps::MetricMap>& map, Aggregates& agg, io::OutputDir& out,
                            Progress& progress, const std::string& label)
{
    const size_t T = static_cast<size_t>(cfg.sim.steps);
    const size_t change = changeStep(cfg);
    const size_t afterFrom = change <= T ? change - 1 : T / 2;
    sim::LaserSimStats st;
    const sim::SimResult sim = sim::simulateLaser(cfg.sim, *cfg.laser, map, seed, &st);
    const auto truth = truthOf(sim);
    const auto& start = std::get<motion::OdometryNoise>(cfg.motion.noise);
    const std::string dir = "seed_" + std::to_string(seed) + "/";
    nlohmann::json js;
    js["seed"] = seed;
    std::map<Mode, RunTrace> runs;
    for (Mode m : {Mode::Static, Mode::Adaptive, Mode::Oracle})
    {
        const std::string mn = modeName(m);
        progress.setLabel(label + ", " + mn);
        RunTrace r = runFilter<motion::OdometryModel>(cfg, sim.dataset, RunMaps{{}, map}, seed, m, start,
                                                      &sim.true_odometry, {}, &progress);
        js["modes"][mn] = errorJson(r, truth, afterFrom, T, mn, agg);
        js["modes"][mn]["wall_seconds"] = r.wall_seconds;
        js["modes"][mn]["log_evidence"] = r.log_evidence;
        agg.wall_per_step[mn].push_back(r.wall_seconds / static_cast<double>(T));
        out.write(dir + "steps_" + mn + ".csv", formatStepsCsv(r, truth, true));
        if (cfg.sonar_landmarks && m == Mode::Adaptive)
        {
            out.write(dir + "landmarks_adaptive.csv", formatLandmarksCsv(r));
            out.write(dir + "revisits_adaptive.csv", formatRevisitsCsv(r));
        }
        runs.emplace(m, std::move(r));
    }
    const RunTrace dr = odometryDeadReckoning(sim, start);
    js["modes"]["dead_reckoning"] = errorJson(dr, truth, afterFrom, T, "dead_reckoning", agg);
    out.write(dir + "steps_dead_reckoning.csv", formatStepsCsv(dr, truth));
    motion::Regressor op;
    const auto us = data::odometryControls(sim.dataset);
    for (const auto& u : us)
    {
        const motion::Regressor r = motion::OdometryModel::regressor(u);
        op.r1 += r.r1 / static_cast<double>(us.size());
        op.r2 += r.r2 / static_cast<double>(us.size());
    }
    paramsJson(runs.at(Mode::Adaptive), sim.true_odometry.back(), motion::OdometryNoise::names(), cfg.motion.namesInUse(),
               {motion::OdometryModel::X, motion::OdometryModel::Y, motion::OdometryModel::P}, op, js, agg);
    adaptationJson(runs.at(Mode::Adaptive),
                   [&](size_t k) -> const motion::NoiseTable& { return sim.true_odometry.at(k); },
                   motion::OdometryNoise::names(),
                   {motion::OdometryModel::X, motion::OdometryModel::Y, motion::OdometryModel::P}, op, afterFrom, T, js,
                   agg);
    js["em_updates"] = runs.at(Mode::Adaptive).em_updates;
    js["em_change_alarms"] = runs.at(Mode::Adaptive).em_change_alarms;
    js["em_change_alarm_channels"] = runs.at(Mode::Adaptive).em_change_alarm_channels;
    js["laser"] = {{"laps", st.laps}, {"off_free_steps", st.off_free}, {"valid_rays", st.valid_rays}, {"rays", st.rays}};
    out.write(dir + "true_params.csv", sim::formatLaserTrueParamsCsv(sim));
    out.write(dir + "summary.json", js.dump(2) + "\n");
    if (opt.plots) plotSeed(cfg, sim, seed, change, T, op, dir, out);
    out.commitFolder(dir);  // this seed's outputs are final now
    return js;
}

/// The top-level summary: medians and quartiles over the seeds.
/// Per seed, each filter's RMSE over the mission ÷ dead reckoning's:
/// ratio_to_dead_reckoning.<mode> {median, quartiles} and the seeds below 0.5.
void deadReckoningRatios(const Aggregates& agg, nlohmann::json& j)
{
    const auto dr = agg.metric.find("dead_reckoning");
    if (dr == agg.metric.end() || !dr->second.count("rmse_xy")) return;
    const auto& base = dr->second.at("rmse_xy");
    for (const auto& [mode, ms] : agg.metric)
    {
        if (mode == "dead_reckoning" || !ms.count("rmse_xy") || ms.at("rmse_xy").size() != base.size()) continue;
        std::vector<double> ratio;
        for (size_t i = 0; i < base.size(); ++i) ratio.push_back(ms.at("rmse_xy")[i] / base[i]);
        const auto below = std::count_if(ratio.begin(), ratio.end(), [](double r) { return r < 0.5; });
        j["ratio_to_dead_reckoning"][mode] = {{"ratio", stat(ratio)}, {"seeds_below_half", static_cast<size_t>(below)}};
    }
}

nlohmann::json summaryJson(const ProjectConfig& cfg, const ExperimentOptions& opt, const Aggregates& agg)
{
    const size_t T = static_cast<size_t>(cfg.sim.steps);
    const size_t change = changeStep(cfg);
    nlohmann::json j;
    j["app"] = "amm-experiment";
    j["config"] = cfg.path;
    j["seeds"] = opt.seeds;
    j["first_seed"] = opt.first_seed;
    j["steps"] = T;
    j["particles"] = cfg.filter.particles;
    j["change_step"] = change <= T ? nlohmann::json(change) : nlohmann::json(nullptr);
    j["sonar"] = cfg.sonar.has_value();
    j["sonar_landmarks"] = cfg.sonar_landmarks.has_value();
    for (const auto& [mode, ms] : agg.metric)
        for (const auto& [name, vals] : ms)
        {
            j["modes"][mode][name] = median(vals);
            j["iqr"][mode][name] = stat(vals);
        }
    for (const auto& n : cfg.motion.namesInUse())
    {
        j["params_final"][n] = median(agg.learned.at(n));
        j["params_true_final"][n] = median(agg.truth_final.at(n));
    }
    for (const auto& [cn, vals] : agg.eff_true)
    {
        std::vector<double> ratio;
        for (size_t i = 0; i < vals.size(); ++i) ratio.push_back(agg.eff_learned.at(cn)[i] / vals[i]);
        j["effective_variance"][cn] = {
            {"true", median(vals)}, {"learned", median(agg.eff_learned.at(cn))}, {"ratio", stat(ratio)}};
    }
    for (const auto& [name, learned] : agg.sensor_std_learned)
    {
        const auto& truth = agg.sensor_std_true.at(name);
        std::vector<double> ratio;
        for (size_t i = 0; i < learned.size(); ++i) ratio.push_back(learned[i] / truth[i]);
        const auto within = std::count_if(ratio.begin(), ratio.end(), [](double r) { return std::abs(r - 1) <= 0.15; });
        j[name] = {{"true", median(truth)},
                   {"learned", median(learned)},
                   {"ratio", stat(ratio)},
                   {"seeds_within_15pct", static_cast<size_t>(within)}};
    }
    for (const auto& [cn, ms] : agg.adaptation)
    {
        const auto& missed = ms.at("rise_missed");
        j["adaptation"][cn] = {{"rise_steps", stat(ms.at("rise_steps"))},
                               {"settled_error", stat(ms.at("settled_error"))},
                               {"seeds_never_within_25pct",
                                static_cast<size_t>(std::count(missed.begin(), missed.end(), 1.0))}};
    }
    for (const auto& [mode, vals] : agg.wall_per_step)
        if (mode != "oracle") j["wall_seconds_per_step"][mode] = median(vals);
    deadReckoningRatios(agg, j);
    return j;
}
}  // namespace

nlohmann::json runExperiment(const ProjectConfig& cfg, const ExperimentOptions& opt, io::OutputDir& out)
{
    if (cfg.laser && !cfg.motion.isOdometry())
        throw InputError(cfg.path + ": [motion] model = " + std::string(cfg.motion.modelName()) +
                         ": the laser world's robot is driven by its odometry ([laser] needs model = odometry)");
    if (!cfg.laser && !cfg.motion.isVelocity())
        throw InputError(cfg.path + ": [motion] model = " + std::string(cfg.motion.modelName()) +
                         ": amm-experiment simulates a robot driven by velocity commands (model = velocity), or the "
                         "laser world with a [laser] section");
    // Seeds run on `jobs` threads, each taking the next seed not yet started.
    // A seed's figures go to its own slot; they are aggregated in seed order
    // afterwards, so nothing depends on which thread ran which seed or when.
    const size_t jobs = std::max<size_t>(1, std::min(opt.jobs, opt.seeds));
    std::vector<Aggregates> seedAgg(opt.seeds);
    std::vector<nlohmann::json> seedJs(opt.seeds);
    std::vector<std::exception_ptr> seedError(opt.seeds);
    std::atomic<size_t> next{0}, finished{0};
    std::atomic<bool> failed{false};
    Progress progress(opt.seeds * 3 * static_cast<size_t>(cfg.sim.steps));
    const auto worker = [&] {
        // The laser world's grid, loaded once per thread for every seed and
        // mode it runs: MRPT's maps keep mutable caches, so threads share none.
        std::shared_ptr<const maps::MetricMap> map;
        while (!failed)
        {
            const size_t i = next++;
            if (i >= opt.seeds) break;
            const uint64_t seed = opt.first_seed + i;
            const std::string label = "seed " + std::to_string(seed) + " (" + std::to_string(i + 1) + "/" +
                                      std::to_string(opt.seeds) + ")";
            try
            {
                const auto t0 = std::chrono::steady_clock::now();
                if (cfg.laser && !map) map = loadLaserWorldMap(cfg);
                seedJs[i] = cfg.laser ? runLaserSeed(cfg, opt, seed, map, seedAgg[i], out, progress, label)
                                      : runSeed(cfg, opt, seed, seedAgg[i], out, progress, label);
                const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                const size_t n = ++finished;
                log::info(label + " done in " + config::formatDouble(std::round(s * 10) / 10) + " s (" +
                          std::to_string(n) + " of " + std::to_string(opt.seeds) + " seeds done, " +
                          config::formatDouble(std::round(progress.elapsedSeconds() * 10) / 10) +
                          " s so far): seed_" + std::to_string(seed) + "/ is final");
            }
            catch (...)
            {
                seedError[i] = std::current_exception();
                failed = true;
            }
        }
        progress.clearLabel();
    };
    if (jobs == 1)
        worker();
    else
    {
        std::vector<std::thread> pool;
        for (size_t t = 0; t < jobs; ++t) pool.emplace_back(worker);
        for (auto& t : pool) t.join();
    }
    // The first failing seed's error (as a serial run would report it).
    for (const auto& e : seedError)
        if (e) std::rethrow_exception(e);
    Aggregates agg;
    nlohmann::json perSeed = nlohmann::json::array();
    for (size_t i = 0; i < opt.seeds; ++i)
    {
        agg.append(seedAgg[i]);
        perSeed.push_back(std::move(seedJs[i]));
    }
    nlohmann::json j = summaryJson(cfg, opt, agg);
    j["laser"] = cfg.laser.has_value();
    j["per_seed"] = perSeed;
    j["versions"] = versionsJson();
    out.write("summary.json", j.dump(2) + "\n");
    return j;
}

std::vector<std::string> closingTable(const nlohmann::json& j)
{
    std::vector<std::string> lines;
    char b[160];
    const std::string after = j["change_step"].is_null() ? std::string("over the second half")
                                                          : "after the change at step " + j["change_step"].dump();
    lines.push_back(j["seeds"].dump() + " seed(s), " + j["steps"].dump() + " steps; RMSE " + after +
                    " [m], median (quartiles):");
    const double st = j["modes"]["static"]["rmse_after_change"];
    for (const char* m : {"static", "adaptive", "oracle", "dead_reckoning"})
    {
        if (!j["modes"].contains(m)) continue;
        const auto& q = j["iqr"][m]["rmse_after_change"];
        const double med = q["median"];
        std::snprintf(b, sizeof b, "  %-15s %9.3f  (%.3f - %.3f)  %6.3f x static", m, med, q["q25"].get<double>(),
                      q["q75"].get<double>(), med / st);
        lines.push_back(b);
    }
    std::string ev = "learned / true effective variance, median (quartiles):";
    for (const auto& [c, v] : j["effective_variance"].items())
    {
        std::snprintf(b, sizeof b, " %s %.2f (%.2f - %.2f)", c.c_str(), v["ratio"]["median"].get<double>(),
                      v["ratio"]["q25"].get<double>(), v["ratio"]["q75"].get<double>());
        ev += b;
    }
    lines.push_back(ev);
    for (const auto& [key, label] : {std::pair{"range_std", "range"}, std::pair{"bearing_std", "bearing"}})
    {
        if (!j.contains(key)) continue;
        const auto& r = j[key]["ratio"];
        std::snprintf(b, sizeof b,
                      "learned / true %s std at the end, median (quartiles): %.3f (%.3f - %.3f), %d seeds within 15 %%",
                      label, r["median"].get<double>(), r["q25"].get<double>(), r["q75"].get<double>(),
                      j[key]["seeds_within_15pct"].get<int>());
        lines.push_back(b);
    }
    if (j.contains("adaptation"))
    {
        std::string ad = "adaptation, median (quartiles): steps to within 25 % of the truth";
        std::string se = "; settled |log(learned / true)| over the second half";
        for (const auto& [c, v] : j["adaptation"].items())
        {
            const auto& r = v["rise_steps"];
            std::snprintf(b, sizeof b, " %s %.0f (%.0f - %.0f, %d never)", c.c_str(), r["median"].get<double>(),
                          r["q25"].get<double>(), r["q75"].get<double>(), v["seeds_never_within_25pct"].get<int>());
            ad += b;
            const auto& e = v["settled_error"];
            std::snprintf(b, sizeof b, " %s %.3f (%.3f - %.3f)", c.c_str(), e["median"].get<double>(),
                          e["q25"].get<double>(), e["q75"].get<double>());
            se += b;
        }
        lines.push_back(ad + se);
    }
    return lines;
}

}  // namespace amm::app
