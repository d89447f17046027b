#include "amm/app/Experiment.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>

#include "amm/em/EffectiveVariance.h"
#include "amm/config/IniReader.h"
#include "amm/io/OutputDir.h"

namespace amm::app
{
std::vector<motion::MotionParams> oracleParams(const sim::SimResult& sim)
{
    std::vector<motion::MotionParams> out = sim.true_params;
    for (size_t k = 0; k < out.size(); ++k)
    {
        const auto& d = sim.true_drift[k];
        const auto& u = sim.dataset.steps[k].u;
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

RunTrace deadReckoningTrace(const sim::SimResult& sim, const motion::MotionParams& params)
{
    std::vector<motion::Control> u;
    for (const auto& st : sim.dataset.steps) u.push_back(st.u);
    const auto poses = sonar::deadReckoning(sim.truth.at(0), u);
    RunTrace r;
    r.param_names = params.namesInUse();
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
double median(std::vector<double> v)
{
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
/// Quantile by linear interpolation (numpy's default).
double quantile(std::vector<double> v, double q)
{
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    const double pos = q * static_cast<double>(v.size() - 1);
    const size_t i = static_cast<size_t>(std::floor(pos));
    const double f = pos - static_cast<double>(i);
    return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}
nlohmann::json stat(const std::vector<double>& v)
{
    return {{"median", median(v)}, {"q25", quantile(v, 0.25)}, {"q75", quantile(v, 0.75)}};
}
/// Truth of the simulated poses x_1..x_T as optional poses.
std::vector<std::optional<motion::Pose2>> truthOf(const sim::SimResult& s)
{
    std::vector<std::optional<motion::Pose2>> t;
    for (size_t k = 1; k < s.truth.size(); ++k) t.emplace_back(s.truth[k]);
    return t;
}
}  // namespace

nlohmann::json runExperiment(const ProjectConfig& cfg, const ExperimentOptions& opt, io::OutputDir& out)
{
    const size_t T = static_cast<size_t>(cfg.sim.steps);
    const size_t change = changeStep(cfg);
    const size_t afterFrom = change <= T ? change - 1 : T / 2;  // row index of the first step after the change
    const Mode modes[3] = {Mode::Static, Mode::Adaptive, Mode::Oracle};
    std::map<std::string, std::map<std::string, std::vector<double>>> metric;  // mode → name → per seed
    std::map<std::string, std::vector<double>> learned, truthFinal, wallPerStep;
    std::map<std::string, std::vector<double>> effTrue, effLearned;
    nlohmann::json perSeed = nlohmann::json::array();
    // Operating point: the mean control of the mission.
    const auto names = cfg.motion.namesInUse();

    for (size_t i = 0; i < opt.seeds; ++i)
    {
        const uint64_t seed = opt.first_seed + i;
        std::cerr << "amm-experiment: seed " << seed << " (" << (i + 1) << "/" << opt.seeds << ")\n";
        sim::SimResult sim = sim::simulate(cfg.sim, seed);
        std::optional<sonar::SonarSimStats> sonarStats;
        if (cfg.sonar) sonarStats = sonar::addSonar(sim, *cfg.sonar, seed);
        // One SIFT pass per block, shared by the static, adaptive and oracle runs.
        const auto features =
            cfg.sonar_landmarks ? std::make_shared<sonar::FeatureCache>(cfg.sonar_processing) : nullptr;
        const auto oracle = oracleParams(sim);
        const auto truth = truthOf(sim);
        double v = 0, w = 0;
        for (const auto& s : sim.dataset.steps)
        {
            v += s.u.v;
            w += s.u.w;
        }
        v /= static_cast<double>(T);
        w /= static_cast<double>(T);
        const std::string dir = "seed_" + std::to_string(seed) + "/";
        nlohmann::json js;
        js["seed"] = seed;
        std::map<Mode, RunTrace> runs;
        for (Mode m : modes)
        {
            RunTrace r = runFilter(cfg, sim.dataset, sim.map, seed, m, cfg.motion, &oracle, {}, features);
            const auto all = errorFigures(r, truth), after = errorFigures(r, truth, afterFrom),
                       half = errorFigures(r, truth, T / 2);
            const std::string mn = modeName(m);
            metric[mn]["rmse_xy"].push_back(all.rmse_xy);
            metric[mn]["rmse_after_change"].push_back(after.rmse_xy);
            metric[mn]["rmse_last_half"].push_back(half.rmse_xy);
            wallPerStep[mn].push_back(r.wall_seconds / static_cast<double>(T));
            js["modes"][mn] = {{"rmse_xy", all.rmse_xy},
                               {"rmse_after_change", after.rmse_xy},
                               {"rmse_last_half", half.rmse_xy},
                               {"wall_seconds", r.wall_seconds},
                               {"log_evidence", r.log_evidence}};
            if (cfg.sonar_landmarks)
                js["modes"][mn]["sonar"] = sonarJson(r);
            out.write(dir + "steps_" + mn + ".csv", formatStepsCsv(r, truth, true));
            runs.emplace(m, std::move(r));
        }
        {
            // The controls (the DVL's velocities on a sonar run) integrated from
            // the true start: what the vehicle knows without any observation.
            const RunTrace dr = deadReckoningTrace(sim, cfg.motion);
            const auto all = errorFigures(dr, truth), after = errorFigures(dr, truth, afterFrom),
                       half = errorFigures(dr, truth, T / 2);
            metric["dead_reckoning"]["rmse_xy"].push_back(all.rmse_xy);
            metric["dead_reckoning"]["rmse_after_change"].push_back(after.rmse_xy);
            metric["dead_reckoning"]["rmse_last_half"].push_back(half.rmse_xy);
            js["modes"]["dead_reckoning"] = {{"rmse_xy", all.rmse_xy},
                                             {"rmse_after_change", after.rmse_xy},
                                             {"rmse_last_half", half.rmse_xy}};
            out.write(dir + "steps_dead_reckoning.csv", formatStepsCsv(dr, truth));
        }
        if (sonarStats)
            js["sonar"] = sonarJson(*sonarStats);
        const auto& ad = runs.at(Mode::Adaptive);
        const motion::MotionParams& pf = ad.params.back();
        const motion::MotionParams& pt = oracle.back();
        for (const auto& n : names)
        {
            learned[n].push_back(pf.get(n));
            truthFinal[n].push_back(pt.get(n));
            js["params_final"][n] = pf.get(n);
            js["params_true_final"][n] = pt.get(n);
        }
        for (auto c : {motion::Channel::V, motion::Channel::W})
        {
            const std::string cn = motion::channelName(c);
            const double et = em::EffectiveVariance::of(pt, c, v, w), el = em::EffectiveVariance::of(pf, c, v, w);
            effTrue[cn].push_back(et);
            effLearned[cn].push_back(el);
            js["effective_variance"][cn] = {{"true", et}, {"learned", el}, {"ratio", el / et}};
        }
        js["operating_point"] = {{"v", v}, {"w", w}};
        js["em_updates"] = ad.em_updates;
        out.write(dir + "true_params.csv", sim::formatTrueParamsCsv(sim));
        out.write(dir + "summary.json", js.dump(2) + "\n");
        if (opt.plots)
        {
            // The plots read the CSVs just staged (under their temporary names).
            const std::string script = std::string(AMM_SOURCE_DIR) + "/modules/app/scripts/plot_experiment.py";
            nlohmann::json spec;
            for (Mode m : modes)
            {
                const std::string mn = modeName(m);
                spec["steps"][mn] = out.stagedPath(dir + "steps_" + mn + ".csv");
            }
            spec["dead_reckoning"] = out.stagedPath(dir + "steps_dead_reckoning.csv");
            spec["true_params"] = out.stagedPath(dir + "true_params.csv");
            spec["change_step"] = change <= T ? nlohmann::json(change) : nlohmann::json(nullptr);
            spec["title"] = cfg.path + ", seed " + std::to_string(seed);
            for (const char* p : {"error.png", "params_V.png", "params_W.png", "weights.png"})
                spec["out"][p] = out.stage(dir + p);
            const std::string specPath = out.stage(dir + ".plot_spec.json");
            std::ofstream(specPath) << spec.dump();
            const std::string cmd = "/usr/bin/python3 " + script + " " + specPath;
            if (std::system(cmd.c_str()) != 0)
                throw std::runtime_error("plotting failed: " + cmd);
            out.discard(dir + ".plot_spec.json");
        }
        perSeed.push_back(js);
    }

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
    for (const auto& [mode, ms] : metric)
        for (const auto& [name, vals] : ms)
        {
            j["modes"][mode][name] = median(vals);
            j["iqr"][mode][name] = stat(vals);
        }
    for (const auto& n : names)
    {
        j["params_final"][n] = median(learned[n]);
        j["params_true_final"][n] = median(truthFinal[n]);
    }
    for (const auto& [cn, vals] : effTrue)
    {
        std::vector<double> ratio;
        for (size_t i = 0; i < vals.size(); ++i) ratio.push_back(effLearned[cn][i] / vals[i]);
        j["effective_variance"][cn] = {{"true", median(vals)}, {"learned", median(effLearned[cn])},
                                       {"ratio", stat(ratio)}};
    }
    for (const auto& [mode, vals] : wallPerStep)
        if (mode != "oracle") j["wall_seconds_per_step"][mode] = median(vals);
    j["per_seed"] = perSeed;
    j["versions"] = versionsJson();
    out.write("summary.json", j.dump(2) + "\n");
    return j;
}

}  // namespace amm::app
