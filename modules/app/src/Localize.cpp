#include "amm/app/Localize.h"

#include <mrpt/version.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <type_traits>

#include "amm/app/OdometryBaseline.h"
#include "amm/app/Plots.h"
#include "amm/app/StepSensors.h"
#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/core/Log.h"
#include "amm/io/OutputDir.h"
#include "amm/em/Em.h"
#include "amm/motion/MotionConfig.h"
#include "amm/sim/Summary.h"

namespace amm::app
{
const char* modeName(Mode m)
{
    switch (m)
    {
        case Mode::Static: return "static";
        case Mode::Adaptive: return "adaptive";
        case Mode::Oracle: return "oracle";
    }
    return "?";
}

Mode parseMode(const std::string& s)
{
    for (Mode m : {Mode::Static, Mode::Adaptive, Mode::Oracle})
        if (s == modeName(m)) return m;
    throw InputError("--mode " + s + ": must be one of: static, adaptive, oracle");
}

namespace
{
/// Step k's control for motion model M (app::MrptOdometryModel takes the rawlog's action too).
template <class M, class = void>
struct StepControl
{
    static typename M::Control of(const data::Step& s, size_t k, const std::string& source)
    {
        return data::controlOf<typename M::Control>(s, k, source);
    }
};
template <class M>
struct StepControl<M, std::void_t<decltype(&M::controlOf)>>
{
    static typename M::Control of(const data::Step& s, size_t k, const std::string& source)
    {
        return M::controlOf(s, k, source);
    }
};

/// Models with a transition density can be smoothed, hence learned online.
template <class M, class = void>
struct Learnable : std::false_type
{
};
template <class M>
struct Learnable<M, std::void_t<typename M::Density>> : std::true_type
{
};

/// Online EM for a learnable model (adaptive mode), nothing otherwise.
template <class Motion, bool = Learnable<Motion>::value>
struct Adapter
{
    Adapter(const ProjectConfig&, uint64_t, Mode mode, const data::Dataset&, StepSensors&)
    {
        if (mode == Mode::Adaptive) throw InputError("adaptive mode needs a motion model with a density");
    }
    void afterStep(filter::ParticleFilter<Motion>&, RunTrace&) {}
    void report(RunTrace&) const {}
};
template <class Motion>
struct Adapter<Motion, true>
{
    std::optional<em::OnlineEm<Motion>> online;
    /// learn_range_noise / learn_bearing_noise: the models whose stds EM learns.
    sensors::BeaconRangeSensor* ranges = nullptr;
    sensors::RangeBearingSensor* bearings = nullptr;
    std::optional<size_t> range_k, bearing_k;  ///< their index in OnlineEm's sensor noises
    Adapter(const ProjectConfig& cfg, uint64_t seed, Mode mode, const data::Dataset& ds, StepSensors& sensors)
    {
        if (mode != Mode::Adaptive) return;
        online.emplace(cfg.em, cfg.smoother, cfg.mstep, seed);
        if (!cfg.em.learn_range_noise && !cfg.em.learn_bearing_noise) return;
        ranges = sensors.ranges();
        bearings = sensors.bearings();
        if (!ranges || !bearings)
            throw InputError(cfg.path + ": [em] learn_" + (cfg.em.learn_range_noise ? "range" : "bearing") +
                             "_noise = true, but the map has no beacons or landmarks to range to");
        size_t n_ranges = 0, n_bearings = 0;
        for (const auto& s : ds.steps)
        {
            n_ranges += s.ranges.size();
            n_bearings += s.bearings.size();
        }
        const bool lr = cfg.em.learn_range_noise, lb = cfg.em.learn_bearing_noise;
        if (lr && n_ranges + n_bearings == 0)
            throw InputError(cfg.path + ": [em] learn_range_noise = true, but " + ds.source +
                             " has no range or range-bearing measurements");
        if (lb && n_bearings == 0)
            throw InputError(cfg.path + ": [em] learn_bearing_noise = true, but " + ds.source +
                             " has no range-bearing measurements (CObservationBearingRange)");
        // Beacon ranges and the ranges of range-bearing measurements share [sensors]
        // range_std_m; one pass over a step's measurements gives both stds' residuals.
        std::vector<typename em::OnlineEm<Motion>::SensorNoiseSpec> specs;
        if (lr) specs.push_back({"range", ranges->rangeStd(), cfg.em.range_std_min_m});
        if (lb) specs.push_back({"bearing", bearings->bearingStd(), cfg.em.bearing_std_min_deg});
        const size_t first = online->learnSensorNoises(
            std::move(specs),
            [&ds, r = ranges, b = bearings, lr, lb](size_t t, const motion::Pose2& x, double* ss, size_t* n) {
                if (t < 1 || t > ds.steps.size()) return;  // filter step t observed ds.steps[t − 1]
                const data::Step& s = ds.steps[t - 1];
                if (lr) r->addSquaredResiduals(s.ranges, x.x, x.y, ss[0], n[0]);
                double unused = 0;
                size_t nb = 0;
                b->addSquaredResiduals(s.bearings, x.x, x.y, x.yaw, lr ? ss[0] : unused, lb ? ss[lr ? 1 : 0] : unused,
                                       nb);
                if (lr) n[0] += nb;
                if (lb) n[lr ? 1 : 0] += nb;
            });
        if (lr) range_k = first;
        if (lb) bearing_k = first + (lr ? 1 : 0);
    }
    void afterStep(filter::ParticleFilter<Motion>& pf, RunTrace& run)
    {
        if (!online) return;
        // What this step was weighed with; the new θ (and stds) are used from the next step on.
        if (range_k) run.range_std.push_back(ranges->rangeStd());
        if (bearing_k) run.bearing_std.push_back(bearings->bearingStd());
        online->afterStep(pf);
        if (range_k)
        {
            ranges->setRangeStd(online->sensorStd(*range_k));
            bearings->setRangeStd(online->sensorStd(*range_k));
        }
        if (bearing_k) bearings->setBearingStd(online->sensorStd(*bearing_k));
    }
    void report(RunTrace& run) const
    {
        if (!online) return;
        run.em_updates = online->updates();
        run.em_failed_updates = online->failedUpdates();
        run.em_uninformed_updates = online->uninformedUpdates();
        run.em_change_alarms = online->changeAlarms();
        const auto names = Motion::Noise::names();
        for (const int g : online->changeAlarmChannels())
            run.em_change_alarm_channels.push_back(g < motion::kChannels
                                                       ? std::string(names.channel[static_cast<size_t>(g)])
                                                       : online->sensorNoiseName(static_cast<size_t>(g - motion::kChannels)));
    }
};

/// The noise in use at a step, for the trace (models with a noise table only).
template <class Noise>
void recordParams(RunTrace& run, const Noise& n)
{
    if constexpr (std::is_base_of_v<motion::NoiseTable, Noise>)
    {
        if (run.params.empty())
        {
            run.names = Noise::names();
            run.param_names = motion::namesInUse(n, run.names);
        }
        run.params.push_back(n);
    }
}
}  // namespace

template <class Motion>
RunTrace runFilter(const ProjectConfig& cfg, const data::Dataset& ds, const RunMaps& maps, uint64_t seed,
                   Mode mode, const typename Motion::Noise& noise,
                   const std::vector<typename Motion::Noise>* true_params, std::shared_ptr<sonar::FeatureCache> features,
                   Progress* progress, const sonar::TrueTrack* truth)
{
    const auto t0 = std::chrono::steady_clock::now();
    if (mode == Mode::Oracle && (!true_params || true_params->size() < ds.steps.size()))
        throw InputError(ds.source + ": oracle mode needs the true parameters of every step (" +
                         std::to_string(ds.steps.size()) + " steps)");
    filter::FilterConfig fc = cfg.filter;
    fc.keep_history = mode == Mode::Adaptive;  // only EM needs the smoother's history
    filter::ParticleFilter<Motion> pf(fc, noise, seed);
    StepSensors sensors(cfg, maps, std::move(features));
    Adapter<Motion> adapter(cfg, seed, mode, ds, sensors);
    std::optional<sonar::AssociationAudit> audit;
    if (truth && !truth->empty() && sensors.landmarks() && cfg.sonar_landmarks)
    {
        audit.emplace(*truth, *cfg.sonar_landmarks);
        audit->attach(*sensors.landmarks());
    }
    pf.initialize();
    RunTrace run;
    for (size_t k = 0; k < ds.steps.size(); ++k)
    {
        const data::Step& s = ds.steps[k];
        if (mode == Mode::Oracle) pf.setNoise(true_params->at(k));
        run.stats.push_back(pf.step(StepControl<Motion>::of(s, k, ds.source), sensors.bind(s)));
        run.t.push_back(s.t);
        recordParams(run, pf.noise());
        adapter.afterStep(pf, run);
        if (progress) progress->advance();
    }
    adapter.report(run);
    run.log_evidence = pf.logEvidence();
    run.rejected_observations = pf.rejectedObservations() + sensors.rejected();
    run.unknown_beacon_measurements = sensors.unknownIds();
    run.map_observations = sensors.mapObservations();
    if (const auto* lm = sensors.landmarks())
    {
        run.sonar_keypoints = lm->keypoints();
        run.sonar_matched = lm->matched();
        run.sonar_landmarks = lm->landmarks().size();
        run.sonar_pairs_same_side = lm->pairs().same_side;
        run.sonar_pairs_opposite_side = lm->pairs().opposite_side;
        run.sonar_map = lm->landmarks();
    }
    if (audit)
    {
        run.sonar_audit = audit->perStep();
        run.sonar_audit.resize(ds.steps.size());
        run.sonar_audit_tolerance_m = audit->tolerance();
    }
    if (const auto* rv = sensors.revisits())
    {
        run.sonar_revisit_windows = rv->windows();
        run.sonar_revisit_fits = rv->fits();
        run.sonar_revisit_attempts = rv->attempts();
        run.sonar_revisit_rejected_side = rv->rejectedSide();
        run.sonar_revisit_log = rv->fitLog();
    }
    run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return run;
}

template RunTrace runFilter<motion::VelocityModel>(const ProjectConfig&, const data::Dataset&, const RunMaps&,
                                                   uint64_t, Mode, const motion::VelocityNoise&,
                                                   const std::vector<motion::VelocityNoise>*,
                                                   std::shared_ptr<sonar::FeatureCache>, Progress*,
                                                   const sonar::TrueTrack*);
template RunTrace runFilter<motion::OdometryModel>(const ProjectConfig&, const data::Dataset&, const RunMaps&,
                                                   uint64_t, Mode, const motion::OdometryNoise&,
                                                   const std::vector<motion::OdometryNoise>*,
                                                   std::shared_ptr<sonar::FeatureCache>, Progress*,
                                                   const sonar::TrueTrack*);
template RunTrace runFilter<MrptOdometryModel>(const ProjectConfig&, const data::Dataset&, const RunMaps&,
                                               uint64_t, Mode, const MrptOdometryNoise&,
                                               const std::vector<MrptOdometryNoise>*,
                                               std::shared_ptr<sonar::FeatureCache>, Progress*,
                                               const sonar::TrueTrack*);

namespace
{
/// summary.json of amm-localize.
nlohmann::json localizeSummary(const RawlogRun& in, Mode mode, const RunTrace& run, const ErrorFigures& err)
{
    nlohmann::json j;
    j["app"] = "amm-localize";
    j["config"] = in.ini;
    j["rawlog"] = in.rawlog;
    j["ground_truth"] = in.truth_file ? nlohmann::json(*in.truth_file) : nlohmann::json(nullptr);
    j["mode"] = modeName(mode);
    j["model"] = in.cfg.motion.modelName();
    j["log_evidence"] = run.log_evidence;
    j["em_updates"] = run.em_updates;
    j["em_uninformed_updates"] = run.em_uninformed_updates;
    j["em_change_alarms"] = run.em_change_alarms;
    j["em_change_alarm_channels"] = run.em_change_alarm_channels;
    // [em] learn_range_noise: the range std the last step was weighed with.
    j["range_std_learned"] = run.range_std.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.range_std.back());
    // [em] learn_bearing_noise: the bearing std [deg] the last step was weighed with.
    j["bearing_std_learned"] =
        run.bearing_std.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.bearing_std.back());
    j["seed"] = in.seed;
    j["steps"] = in.ds.steps.size();
    j["particles"] = in.cfg.filter.particles;
    j["wall_seconds"] = run.wall_seconds;
    j["steps_with_truth"] = err.steps_with_truth;
    const bool hasTruth = err.steps_with_truth > 0;
    j["rmse_xy"] = hasTruth ? nlohmann::json(err.rmse_xy) : nlohmann::json(nullptr);
    j["mean_err_xy"] = hasTruth ? nlohmann::json(err.mean_err_xy) : nlohmann::json(nullptr);
    j["rmse_yaw"] = hasTruth ? nlohmann::json(err.rmse_yaw) : nlohmann::json(nullptr);
    nlohmann::json params = nlohmann::json::object();
    for (const auto& n : run.param_names) params[n] = motion::parameter(run.params.back(), run.names, n);
    j["params"] = params;
    j["warnings"] = {{"rejected_observations", run.rejected_observations},
                     {"unknown_beacon_measurements", run.unknown_beacon_measurements},
                     {"em_failed_updates", run.em_failed_updates}};
    if (in.cfg.sonar_landmarks) j["sonar"] = sonarJson(run);
    if (in.map.metric)
        j["metric_map"] = {{"file", in.map.metric->source()},
                           {"maps", in.map.metric->describe()},
                           {"likelihood", in.cfg.metric_map->describe()},
                           {"scored_observations", run.map_observations}};
    j["versions"] = versionsJson();
    return j;
}
}  // namespace

RunTrace deadReckoning(const data::Dataset& ds, const motion::Pose2& start)
{
    RunTrace r;
    motion::Pose2 x = start;
    for (size_t k = 0; k < ds.steps.size(); ++k)
    {
        const auto& u = ds.steps[k].u;
        if (k > 0)
        {
            if (const auto* v = std::get_if<motion::VelocityControl>(&u))
                x = motion::VelocityModel::propagate(x, {v->v, v->w, 0.0}, v->dt);
            else if (const auto* o = std::get_if<motion::OdometryControl>(&u))
                x = motion::OdometryModel::compose(x, {o->dx, o->dy, o->dyaw});
        }
        filter::StepStats st;
        st.estimate = x;
        st.ess = 1;
        r.stats.push_back(st);
        r.t.push_back(ds.steps[k].t);
    }
    return r;
}

void plotRun(const RawlogRun& in, const RunTrace& run, const std::vector<std::optional<motion::Pose2>>& truth,
             const std::string& title, io::OutputDir& out)
{
    if (run.stats.empty()) return;
    const motion::Pose2 start = truth.empty() || !truth[0] ? run.stats[0].estimate : *truth[0];
    out.write(".dead_reckoning.csv", formatStepsCsv(deadReckoning(in.ds, start), truth));
    nlohmann::json spec;
    spec["kind"] = "run";
    spec["steps"] = out.stagedPath("steps.csv");
    spec["dead_reckoning"] = out.stagedPath(".dead_reckoning.csv");
    spec["beacons"] = nlohmann::json::array();
    for (const auto& b : in.map.beacons.beacons) spec["beacons"].push_back({b.x, b.y});
    spec["title"] = title;
    const bool withTruth = errorFigures(run, truth).steps_with_truth > 0;
    runPlots(spec, withTruth ? std::vector<std::string>{"trajectory.png", "error.png"} : std::vector<std::string>{"trajectory.png"},
             "", out);
    out.discard(".dead_reckoning.csv");
}

nlohmann::json localize(const RawlogRun& in, Mode mode, const std::string& true_params_file, io::OutputDir& out,
                        bool plots)
{
    const auto& cfg = in.cfg;
    log::info(std::to_string(in.ds.steps.size()) + " steps, " +
              (in.map.metric ? "MRPT's maps (" + in.map.metric->describe() + "), "
                             : std::to_string(in.map.beacons.beacons.size()) + " beacons, ") +
              (cfg.sonar_landmarks ? "sonar landmarks, " : "") + std::to_string(cfg.filter.particles) + " particles");
    const std::string trueParamsFile =
        !true_params_file.empty() ? true_params_file
                                  : (std::filesystem::path(in.rawlog).parent_path() / "true_params.csv").string();
    const RunTrace run = withMotionModel(cfg.motion, [&](const auto& noise) {
        using Noise = std::decay_t<decltype(noise)>;
        std::vector<Noise> trueParams;
        if (mode == Mode::Oracle)
        {
            if constexpr (std::is_same_v<Noise, motion::VelocityNoise>)
                trueParams = readTrueParams(trueParamsFile, in.ds);
            else
                trueParams = readTrueOdometryParams(trueParamsFile);  // the laser world's
        }
        Progress progress(in.ds.steps.size());
        progress.setLabel(modeName(mode));
        return runFilter<typename motion::ModelOf<Noise>::type>(cfg, in.ds, in.map, in.seed, mode, noise, &trueParams, {},
                                                                &progress);
    });
    const auto truth = in.truthAtSteps();
    const ErrorFigures err = errorFigures(run, truth);
    out.write("trajectory.tum", formatTrajectory(run));
    out.write("steps.csv", formatStepsCsv(run, truth));
    out.write("config.ini", cfg.effectiveIni(in.seed));
    if (plots) plotRun(in, run, truth, std::filesystem::path(in.rawlog).filename().string() + " (" + modeName(mode) + ")", out);
    const nlohmann::json j = localizeSummary(in, mode, run, err);
    out.write("summary.json", j.dump(2) + "\n");
    log::info("done in " + config::formatDouble(run.wall_seconds) + " s" +
              (err.steps_with_truth ? ", rmse_xy " + config::formatDouble(err.rmse_xy) : std::string()));
    return j;
}

namespace
{
/// A CSV file of numbers with a header line: the columns and the rows.
struct NumberTable
{
    std::string path;
    std::vector<std::string> cols;
    std::vector<std::vector<double>> rows;
    size_t col(const std::string& name) const
    {
        for (size_t i = 0; i < cols.size(); ++i)
            if (cols[i] == name) return i;
        throw InputError(path + ": line 1: column " + name + " missing");
    }
};

NumberTable readNumberTable(const std::string& path)
{
    NumberTable t;
    t.path = path;
    std::ifstream f(path);
    if (!f) throw InputError(path + ": cannot open true parameters file");
    std::string line;
    std::getline(f, line);
    {
        std::istringstream is(line);
        for (std::string c; std::getline(is, c, ',');) t.cols.push_back(c);
    }
    for (int lineNo = 2; std::getline(f, line); ++lineNo)
    {
        if (line.empty()) continue;
        std::vector<double> v;
        std::istringstream is(line);
        for (std::string c; std::getline(is, c, ',');)
        {
            double x = 0;
            if (!config::parseDouble(c, x))
                throw InputError(path + ": line " + std::to_string(lineNo) + ": field " + std::to_string(v.size() + 1) +
                                 " = " + c + ": expected a finite number");
            v.push_back(x);
        }
        if (v.size() != t.cols.size())
            throw InputError(path + ": line " + std::to_string(lineNo) + ": " + std::to_string(v.size()) +
                             " fields, expected " + std::to_string(t.cols.size()));
        t.rows.push_back(std::move(v));
    }
    return t;
}

template <class Noise>
std::vector<Noise> noiseRows(const NumberTable& t)
{
    const auto names = Noise::names().all();
    std::vector<size_t> idx;
    for (const auto& n : names) idx.push_back(t.col(n));
    std::vector<Noise> out;
    for (const auto& v : t.rows)
    {
        Noise p;
        for (size_t i = 0; i < names.size(); ++i) p.setValue(i, v[idx[i]]);
        out.push_back(p);
    }
    return out;
}
}  // namespace

std::vector<motion::VelocityNoise> readTrueParams(const std::string& path, const data::Dataset& ds)
{
    const NumberTable t = readNumberTable(path);
    std::vector<motion::VelocityNoise> out = noiseRows<motion::VelocityNoise>(t);
    const size_t iaV = t.col("drift_add_V"), iaW = t.col("drift_add_W"), imV = t.col("drift_mul_V"), imW = t.col("drift_mul_W");
    for (size_t k = 0; k < out.size(); ++k)
    {
        // Drift as the filter's biases: V ~ N(v·m − a, …) ⇒ b_V = v·(m − 1) − a.
        const auto& v = t.rows[k];
        const auto* u = k < ds.steps.size() ? std::get_if<motion::VelocityControl>(&ds.steps[k].u) : nullptr;
        const double cv = u ? u->v : 0.0, cw = u ? u->w : 0.0;
        out[k].b[0] += cv * (v[imV] - 1.0) - v[iaV];
        out[k].b[1] += cw * (v[imW] - 1.0) - v[iaW];
    }
    return out;
}

std::vector<motion::OdometryNoise> readTrueOdometryParams(const std::string& path)
{
    return noiseRows<motion::OdometryNoise>(readNumberTable(path));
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

std::string formatStepsCsv(const RunTrace& run, const std::vector<std::optional<motion::Pose2>>& truth,
                           bool weights)
{
    std::string out = "step,true_x,true_y,true_yaw,est_x,est_y,est_yaw,err_xy,ess";
    for (const auto& n : run.param_names) out += "," + n;
    // [em] learn_range_noise / learn_bearing_noise: the stds each step was weighed with.
    const bool ranges = run.range_std.size() == run.stats.size() && !run.range_std.empty();
    const bool bearings = run.bearing_std.size() == run.stats.size() && !run.bearing_std.empty();
    if (ranges) out += ",range_std";
    if (bearings) out += ",bearing_std";
    if (weights) out += ",max_minus_mean_w";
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
        for (const auto& n : run.param_names) out += "," + num(motion::parameter(run.params[k], run.names, n));
        if (ranges) out += "," + num(run.range_std[k]);
        if (bearings) out += "," + num(run.bearing_std[k]);
        if (weights) out += "," + num(run.stats[k].max_minus_mean_w);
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

nlohmann::json laserSimSummary(const ProjectConfig& project, const sim::SimConfig& cfg, const sim::SimResult& r,
                               const sim::LaserSimStats& st, const maps::MetricMap& map, double wall_seconds)
{
    nlohmann::json j = sim::summaryJson(cfg, r, wall_seconds);
    j.erase("landmarks");
    j["outputs"] = {"simulation.rawlog", "ground_truth.tum", "map.gridmap.gz", "true_params.csv", "config.ini"};
    j["true_motion"] = {{"model", "odometry"}};
    for (const auto& n : motion::OdometryNoise::names().all())
        j["true_motion"][n] = motion::parameter(cfg.true_odometry, motion::OdometryNoise::names(), n);
    j["laser"] = {{"scans", st.scans},
                  {"rays", st.rays},
                  {"valid_rays", st.valid_rays},
                  {"laps", st.laps},
                  {"off_free_steps", st.off_free},
                  {"map", map.describe()},
                  {"sensor_label", project.laser->sensor_label}};
    return j;
}

std::string formatLandmarksCsv(const RunTrace& run)
{
    std::string s = "x,y,var,created_step,observations\n";
    for (const auto& L : run.sonar_map)
        s += config::formatDouble(L.x) + "," + config::formatDouble(L.y) + "," + config::formatDouble(L.var) + "," +
             std::to_string(L.created_step) + "," + std::to_string(L.observations) + "\n";
    return s;
}

std::string formatRevisitsCsv(const RunTrace& run)
{
    std::string s = "step,earlier_step,inliers\n";
    for (const auto& f : run.sonar_revisit_log)
        s += std::to_string(f[0]) + "," + std::to_string(f[1]) + "," + std::to_string(f[2]) + "\n";
    return s;
}

std::string formatAssociationsCsv(const RunTrace& run)
{
    std::string s = "step,keypoints,right,wrong,soft_right,soft_wrong,missed_descriptor,missed_gate,unseen,missed_gate_sigma_only\n";
    for (size_t k = 0; k < run.sonar_audit.size(); ++k)
    {
        const auto& c = run.sonar_audit[k];
        s += std::to_string(k + 1);
        for (const size_t v : {c.keypoints, c.right, c.wrong, c.soft_right, c.soft_wrong, c.missed_descriptor,
                               c.missed_gate, c.unseen, c.missed_gate_sigma_only})
            s += "," + std::to_string(v);
        s += "\n";
    }
    return s;
}

nlohmann::json sonarJson(const RunTrace& run)
{
    nlohmann::json j = {{"keypoints", run.sonar_keypoints},
            {"matched", run.sonar_matched},
            {"landmarks", run.sonar_landmarks},
            {"pairs", {{"same_side", run.sonar_pairs_same_side}, {"opposite_side", run.sonar_pairs_opposite_side}}},
            {"revisit",
             {{"windows", run.sonar_revisit_windows},
              {"fits", run.sonar_revisit_fits},
              {"attempts", run.sonar_revisit_attempts},
              {"rejected_side", run.sonar_revisit_rejected_side}}}};
    if (!run.sonar_audit.empty())
    {
        const sonar::AuditCounts n = sonar::sum(run.sonar_audit);
        j["associations"] = {{"tolerance_m", run.sonar_audit_tolerance_m},
                             {"keypoints", n.keypoints},
                             {"right", n.right},
                             {"wrong", n.wrong},
                             {"soft_right", n.soft_right},
                             {"soft_wrong", n.soft_wrong},
                             {"missed_descriptor", n.missed_descriptor},
                             {"missed_gate", n.missed_gate},
                             {"missed_gate_sigma_only", n.missed_gate_sigma_only},
                             {"unseen", n.unseen}};
    }
    return j;
}

nlohmann::json sonarJson(const sonar::SonarSimStats& st)
{
    return {{"blocks", st.blocks}, {"pings", st.pings}, {"noise_lines", st.noise_lines}, {"seabed_features", st.features}};
}

}  // namespace amm::app
