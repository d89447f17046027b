#include "amm/app/Calibrate.h"

#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <cstdio>

#include "amm/app/Localize.h"
#include "amm/app/OdometryBaseline.h"
#include "amm/app/Plots.h"
#include "amm/app/StepSensors.h"
#include "amm/config/IniReader.h"
#include "amm/config/InputError.h"
#include "amm/core/Log.h"
#include "amm/em/Em.h"
#include "amm/io/OutputDir.h"
#include "amm/io/Rawlog.h"
#include "amm/motion/MrptNoise.h"

namespace amm::app
{
namespace
{
using Mrpt = mrpt::obs::CActionRobotMovement2D;

nlohmann::json numOrNull(bool ok, double x) { return ok ? nlohmann::json(x) : nlohmann::json(nullptr); }

/// The filter through every step of the rawlog with its sensors.
template <class Motion>
std::vector<filter::StepStats> stepThrough(const RawlogRun& in, filter::ParticleFilter<Motion>& pf)
{
    StepSensors sensors(in.cfg, in.map);
    std::vector<filter::StepStats> stats;
    stats.reserve(in.ds.steps.size());
    for (size_t k = 0; k < in.ds.steps.size(); ++k)
    {
        const auto& s = in.ds.steps[k];
        stats.push_back(pf.step(data::controlOf<typename Motion::Control>(s, k, in.ds.source), sensors.bind(s)));
    }
    return stats;
}

/// em_trace.csv: per iteration the log-evidence, M-step objective, RMSE, the
/// parameters and their standard errors (se_<name>, from that pass's trajectories),
/// and the coefficients held for the conditional ones (held_for_se, space-separated).
template <class Noise>
std::string traceCsv(const em::BatchResult<Noise>& br, const std::vector<std::string>& names)
{
    std::string trace = "iteration,log_evidence,mstep_objective,rmse_xy";
    for (const auto& n : names) trace += "," + n;
    for (const auto& n : names) trace += ",se_" + n;
    trace += ",held_for_se\n";
    for (size_t i = 0; i < br.trace.size(); ++i)
    {
        const auto& it = br.trace[i];
        trace += std::to_string(i) + "," + config::formatDouble(it.log_evidence) + "," +
                 config::formatDouble(it.mstep_objective) + "," + config::formatDouble(it.rmse_xy);
        for (const auto& n : names) trace += "," + config::formatDouble(motion::parameter(it.params, Noise::names(), n));
        const motion::NoiseTable se = it.uncertainty.stdErrors();
        for (const auto& n : names) trace += "," + config::formatDouble(motion::parameter(se, Noise::names(), n));
        std::string held;
        for (const auto& ch : it.uncertainty.channels)
            if (ch && !ch->held.empty()) held += (held.empty() ? "" : " ") + ch->heldList(" ");
        trace += "," + held + "\n";
    }
    return trace;
}

/// MRPT's parameterisations of a learned odometry noise: fits as JSON, and
/// INI sections for learned_motion.ini.
struct MrptHandOff
{
    nlohmann::json fits;
    std::string sections;
    motion::MrptFit gaussian;
};

nlohmann::json fitJson(const motion::MrptFit& f)
{
    const auto& gm = f.options.gaussianModel;
    const auto& th = f.options.thrunModel;
    nlohmann::json j = f.options.modelSelection == Mrpt::mmGaussian
                           ? nlohmann::json{{"a1", gm.a1}, {"a2", gm.a2}, {"a3", gm.a3}, {"a4", gm.a4},
                                            {"minStdXY", gm.minStdXY}, {"minStdPHI", gm.minStdPHI}}
                           : nlohmann::json{{"alfa1_rot_rot", th.alfa1_rot_rot}, {"alfa2_rot_trans", th.alfa2_rot_trans},
                                            {"alfa3_trans_trans", th.alfa3_trans_trans},
                                            {"alfa4_trans_rot", th.alfa4_trans_rot},
                                            {"additional_std_XY", th.additional_std_XY},
                                            {"additional_std_phi", th.additional_std_phi}};
    j["rms_rel_error"] = f.rms_rel_error;
    j["max_rel_error"] = f.max_rel_error;
    return j;
}

MrptHandOff mrptHandOff(const motion::OdometryNoise& learned, const std::vector<motion::OdometryControl>& us)
{
    MrptHandOff h;
    h.gaussian = motion::fitMrpt(learned, us, Mrpt::mmGaussian);
    const auto t = motion::fitMrpt(learned, us, Mrpt::mmThrun);
    const auto d = motion::fitMrptDummyOdometry(learned, us);
    config::IniWriter dummy;
    dummy.set("DummyOdometryParams", "minStdXY", d.options.gaussianModel.minStdXY);
    dummy.set("DummyOdometryParams", "minStdPHI", d.options.gaussianModel.minStdPHI * 180.0 / kPi);
    const std::string dummyFit = motion::mrptFitIni(d, "x");
    h.sections =
        "\n# MRPT's parameterisations of the same noise (fits; errors are per-axis std).\n"
        "# [DummyOdometryParams] is read by pf-localization, and only for observations-only\n"
        "# rawlogs (CObservationOdometry; minStdPHI in degrees, a1..a4 stay at MRPT's\n"
        "# defaults). ro-localization reads no odometry noise from its INI, and neither app\n"
        "# changes the noise stored in the actions of an actions-observations rawlog: for\n"
        "# those, run amm-calibrate --calibrated-rawlog and give them calibrated.rawlog.\n" +
        dummyFit.substr(0, dummyFit.find('\n') + 1) + dummy.str() +
        "\n# CActionRobotMovement2D::TMotionModelOptions::gaussianModel (modelSelection = mmGaussian;\n"
        "# radians), for your own code's computeFromOdometry() (no MRPT app reads this section):\n" +
        motion::mrptFitIni(h.gaussian, "mrpt_mmGaussian") +
        "\n# CActionRobotMovement2D::TMotionModelOptions::thrunModel (modelSelection = mmThrun; radians;\n"
        "# for your own code, no MRPT app reads it):\n" +
        motion::mrptFitIni(t, "mrpt_mmThrun");
    h.fits = {{"mmGaussian", fitJson(h.gaussian)}, {"mmThrun", fitJson(t)}, {"DummyOdometryParams", fitJson(d)}};
    return h;
}

/// calibrated.rawlog: the input with every action's noise recomputed with `g`
/// (MRPT's localisers sample each action's stored noise); returns how many.
size_t writeCalibratedRawlog(const std::string& rawlog, const motion::MrptFit& g, const std::string& path)
{
    size_t recomputed = 0;
    io::RawlogWriter w(path);
    for (const auto& o : io::readRawlog(rawlog))
    {
        if (auto ac = std::dynamic_pointer_cast<mrpt::obs::CActionCollection>(o))
            for (auto& a : *ac)
                if (auto* m = dynamic_cast<Mrpt*>(a.get()))
                {
                    m->computeFromOdometry(m->rawOdometryIncrementReading, g.options);
                    ++recomputed;
                }
        w.write(*o);
    }
    w.close();
    if (recomputed == 0)
        throw InputError(rawlog + ": --calibrated-rawlog: no CActionRobotMovement2D to recompute "
                                  "(observations-only rawlogs: use [DummyOdometryParams])");
    return recomputed;
}

/// Effective variance per channel at the operating point (mean regressor of
/// the moving steps), and the mean over those steps of each step's variance.
template <class Motion>
nlohmann::json effectiveVarianceJson(const std::vector<typename Motion::Control>& us, const motion::NoiseTable& learned,
                                     const motion::NoiseTable& initial, const motion::NoiseNames& names)
{
    motion::Regressor op;
    std::vector<motion::Regressor> moving;
    for (const auto& u : us)
    {
        const motion::Regressor r = Motion::regressor(u);
        op.r1 += r.r1 / static_cast<double>(us.size());
        op.r2 += r.r2 / static_cast<double>(us.size());
        if (r.r1 != 0 || r.r2 != 0) moving.push_back(r);
    }
    nlohmann::json ev;
    for (int c = 0; c < motion::kChannels; ++c)
    {
        if (!learned.learn[c]) continue;
        double sum = 0, sum0 = 0;
        for (const auto& r : moving) sum += learned.variance(c, r), sum0 += initial.variance(c, r);
        const double n = static_cast<double>(moving.size());
        ev[names.channel[c]] = {{names.regressor[0], op.r1},
                                {names.regressor[1], op.r2},
                                {"learned", learned.variance(c, op)},
                                {"initial", initial.variance(c, op)},
                                {"moving_steps", moving.size()},
                                {"learned_mean_over_moving_steps", moving.empty() ? 0.0 : sum / n},
                                {"initial_mean_over_moving_steps", moving.empty() ? 0.0 : sum0 / n}};
    }
    return ev;
}

/// What motion would determine coefficient k of a channel (its regressor r_k,
/// r = (r₁, r₂, 1) of the model: v, w for velocity; d, dphi for odometry).
std::string motionFor(const motion::NoiseNames& n, int k)
{
    if (k == 2) return "steps with little motion (slow, straight, or stopped)";
    const bool velocity = std::string(n.model) == "velocity";
    if (k == 0) return velocity ? "several speeds (v)" : "steps of several lengths (d)";
    return velocity ? "several turn rates (w), turning both ways and driving straight"
                    : "steps with several rotations (dphi), turning both ways and driving straight";
}

/// identifiability.<channel> of summary.json for the kept estimate: per learned
/// coefficient its value, standard error and whether the log determines it;
/// the variance at the operating point; the undetermined coefficients and what
/// motion would determine them. The standard errors come from the observed
/// information (Louis' identity) of the kept iterate's smoothed trajectories;
/// the complete-data ones beside them ignore what the smoothing leaves uncertain.
nlohmann::json identifiabilityJson(const em::Uncertainty& u, const motion::NoiseNames& names)
{
    nlohmann::json out = nlohmann::json::object();
    const auto se = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
    for (int c = 0; c < motion::kChannels; ++c)
    {
        if (!u.channels[c]) continue;
        const auto& id = *u.channels[c];
        const auto& cd = *u.complete_data[c];
        nlohmann::json j;
        std::vector<std::string> undetermined;
        std::string advice;
        for (int k = 0; k < 3; ++k)
        {
            const std::string name = names.coefficientName(c, k);
            j["coefficients"][name] = {{"value", id.a[k]},
                                       {"std_error", se(id.a_std_error[k])},
                                       {"complete_data_std_error", se(cd.a_std_error[k])},
                                       {"determined", id.a_determined[k]},
                                       {"at_floor", id.a_at_floor[k]},
                                       {"std_error_conditional_on",
                                        id.a_conditional[k] ? id.heldNames() : std::vector<std::string>{}}};
            if (!id.a_determined[k])
            {
                undetermined.push_back(name);
                advice += (advice.empty() ? "" : "; ") + name + ": " + motionFor(names, k);
            }
        }
        j["operating_point"] = {{names.regressor[0], id.op.r1}, {names.regressor[1], id.op.r2},
                                {"variance", id.op_variance}, {"std_error", se(id.op_variance_std_error)},
                                {"complete_data_std_error", se(cd.op_variance_std_error)},
                                {"determined", id.op_variance_determined},
                                {"std_error_conditional_on",
                                 id.op_variance_conditional ? id.heldNames() : std::vector<std::string>{}}};
        j["undetermined"] = undetermined;
        j["advice"] = undetermined.empty() ? "every coefficient is determined by this log"
                                           : "not determined by this log; to determine them record " + advice;
        j["standard_errors"] = u.method + " information of " + std::to_string(u.trajectories) +
                               " trajectories smoothed under the learned noise";
        j["information_band_steps"] = u.band_steps[c];
        // The information matrix itself, in (a_c·[, b_c]) (for pooling over logs, e.g. a Cramér–Rao bound).
        nlohmann::json info = nlohmann::json::array();
        for (Eigen::Index r = 0; r < id.fisher.rows(); ++r)
        {
            nlohmann::json row = nlohmann::json::array();
            for (Eigen::Index k = 0; k < id.fisher.cols(); ++k) row.push_back(id.fisher(r, k));
            info.push_back(row);
        }
        j["information"] = info;
        nlohmann::json order = nlohmann::json::array();
        for (int k = 0; k < 3; ++k) order.push_back(names.coefficientName(c, k));
        if (id.has_bias) order.push_back(names.biasName(c));
        j["information_order"] = order;
        out[names.channel[c]] = j;
    }
    return out;
}

/// Comment lines for learned_motion.ini: each learned coefficient ± its standard error,
/// then the variance at the operating point ± its own.
std::string identifiabilityComments(const em::Uncertainty& u, const motion::NoiseNames& names)
{
    std::string s = "# Standard errors (" + u.method + " information of " + std::to_string(u.trajectories) +
                    " trajectories smoothed under this noise;\n"
                    "# summary.json identifiability says what motion would determine the undetermined ones):\n";
    for (int c = 0; c < motion::kChannels; ++c)
    {
        if (!u.channels[c]) continue;
        const auto& id = *u.channels[c];
        const std::string conditional = "  (conditional on " + id.heldList(", ") + " held)";
        for (int k = 0; k < 3; ++k)
        {
            char line[240];
            std::snprintf(line, sizeof line, "#   %s = %.3g ± %.2g%s%s\n", names.coefficientName(c, k).c_str(), id.a[k],
                          id.a_std_error[k], id.a_determined[k] ? "" : "  (not determined by this log)",
                          id.a_conditional[k] ? conditional.c_str() : "");
            s += line;
        }
        char line[240];
        std::snprintf(line, sizeof line, "#   s_%s(%s=%.3g, %s=%.3g) = %.3g ± %.2g%s%s\n", names.channel[c],
                      names.regressor[0], id.op.r1, names.regressor[1], id.op.r2, id.op_variance,
                      id.op_variance_std_error, id.op_variance_determined ? "" : "  (not determined by this log)",
                      id.op_variance_conditional ? conditional.c_str() : "");
        s += line;
    }
    return s;
}

/// learned_motion.ini, em_trace.csv, mstep_report.txt, steps.csv, trajectory.tum.
template <class Motion>
void writeCalibrationFilesImpl(const em::BatchResult<typename Motion::Noise>& br, const std::vector<std::string>& names,
                               const std::string& mrpt_sections, const RunTrace& learned,
                               const std::vector<std::optional<motion::Pose2>>& truth, const std::string& rawlog,
                               io::OutputDir& out)
{
    config::IniWriter pasted;
    pasted.set("motion", "model", Motion::kName);
    br.params.toIni(pasted, "motion");
    const std::string how = "batch EM, " + std::to_string(br.trace.size()) + " filter passes, " +
                            (br.converged ? "converged" : "NOT converged") + ", iterate " +
                            std::to_string(br.best_iteration) + " kept (highest log-evidence)";
    out.write("learned_motion.ini", "# Motion noise learned by amm-calibrate from " + rawlog + " (" + how +
                                        ").\n" + identifiabilityComments(br.uncertainty(), Motion::Noise::names()) +
                                        "# Paste this section into your configuration.\n" + pasted.str() + mrpt_sections);
    out.write("em_trace.csv", traceCsv(br, names));
    std::string kept = "Standard errors of the kept estimate (iterate " + std::to_string(br.best_iteration) + ", " +
                       br.uncertainty().method + " information of " + std::to_string(br.uncertainty().trajectories) +
                       " trajectories smoothed under it):\n";
    for (int c = 0; c < motion::kChannels; ++c)
        if (const auto& id = br.uncertainty().channels[c])
            kept += id->summary() + "\n  (score covariance banded at " + std::to_string(br.uncertainty().band_steps[c]) +
                    " steps)\n";
    out.write("mstep_report.txt", kept + "\nThe last M-step (complete-data information per trajectory):\n" +
                                      br.last_mstep.summary() + "\n");
    out.write("steps.csv", formatStepsCsv(learned, truth));
    out.write("trajectory.tum", formatTrajectory(learned));
}

/// summary.json's run description, parameters, effective variances and errors.
template <class Motion>
nlohmann::json calibrationSummary(const RawlogRun& in, const em::BatchResult<typename Motion::Noise>& br,
                                  const typename Motion::Noise& initial, const RunTrace& learned,
                                  const std::vector<std::optional<motion::Pose2>>& truth)
{
    const auto& ds = in.ds;
    const auto& names = Motion::Noise::names();
    nlohmann::json j;
    j["app"] = "amm-calibrate";
    j["config"] = in.ini;
    j["rawlog"] = in.rawlog;
    j["seed"] = in.seed;
    j["steps"] = ds.steps.size();
    j["particles"] = in.cfg.filter.particles;
    j["model"] = Motion::kName;
    j["iterations"] = br.trace.size();
    j["converged"] = br.converged;
    j["best_iteration"] = br.best_iteration;
    if (!br.converged)
        j["warnings"]["not_converged"] = "batch EM did not converge after " + std::to_string(in.cfg.em.batch_iterations) +
                                         " iterations ([em] batch_iterations, batch_tolerance)";
    for (const auto& n : motion::namesInUse(initial, names))
    {
        j["params"][n] = motion::parameter(br.params, names, n);
        j["params_initial"][n] = motion::parameter(initial, names, n);
    }
    std::vector<typename Motion::Control> us;
    for (size_t k = 0; k < ds.steps.size(); ++k) us.push_back(data::controlOf<typename Motion::Control>(ds.steps[k], k, ds.source));
    j["effective_variance"] = effectiveVarianceJson<Motion>(us, br.params, initial, names);
    j["identifiability"] = identifiabilityJson(br.uncertainty(), names);
    const auto eL = errorFigures(learned, truth);
    j["rmse_xy"] = numOrNull(eL.steps_with_truth > 0, eL.rmse_xy);
    j["rmse_yaw"] = numOrNull(eL.steps_with_truth > 0, eL.rmse_yaw);
    j["steps_with_truth"] = eL.steps_with_truth;
    j["wall_seconds"] = learned.wall_seconds;
    j["versions"] = versionsJson();
    std::string line = std::to_string(br.trace.size()) + " filter passes; iterate " + std::to_string(br.best_iteration) +
                       " kept (highest log-evidence):";
    for (const auto& n : motion::namesInUse(initial, names))
        line += " " + n + "=" + config::formatDouble(motion::parameter(br.params, names, n));
    log::info(line);
    return j;
}

/// One filter run with a named noise, for the comparison in summary.json.
struct NoiseRun
{
    std::string key;          ///< summary.json key: initial, learned, mrpt_default, mrpt_recorded
    std::string noise_short;  ///< a few words for messages
    std::string what;         ///< what the noise is, in full
    RunTrace run;
};

nlohmann::json comparisonJson(const std::vector<NoiseRun>& runs, const std::vector<std::optional<motion::Pose2>>& truth)
{
    nlohmann::json j = nlohmann::json::object();
    for (const auto& r : runs)
    {
        const auto e = errorFigures(r.run, truth);
        j[r.key] = {{"noise", r.what},
                    {"log_evidence", r.run.log_evidence},
                    {"rmse_xy", numOrNull(e.steps_with_truth > 0, e.rmse_xy)},
                    {"rmse_yaw", numOrNull(e.steps_with_truth > 0, e.rmse_yaw)}};
    }
    return j;
}

/// Did calibration help: the learned noise's log-evidence against the starting
/// noise's (what EM maximises; no truth needed) and the RMSE when truth is
/// known; every run's figures as a table on stderr, and a warning when another
/// noise explains the data better than the learned one.
nlohmann::json helpedJson(const std::vector<NoiseRun>& runs, const std::vector<std::optional<motion::Pose2>>& truth)
{
    const RunTrace& initial = runs[0].run;
    const RunTrace& learned = runs[1].run;
    const auto eI = errorFigures(initial, truth), eL = errorFigures(learned, truth);
    char row[160];
    log::info("noise            log-evidence     rmse_xy [m]  rmse_yaw [rad]");
    for (const auto& r : runs)
    {
        const auto e = errorFigures(r.run, truth);
        if (e.steps_with_truth)
            std::snprintf(row, sizeof row, "%-15s  %12.2f  %12.4f  %12.4f", r.key.c_str(), r.run.log_evidence, e.rmse_xy,
                          e.rmse_yaw);
        else
            std::snprintf(row, sizeof row, "%-15s  %12.2f  %12s  %12s", r.key.c_str(), r.run.log_evidence, "-", "-");
        log::info(row);
    }
    const bool evidence = learned.log_evidence > initial.log_evidence;
    nlohmann::json j{{"log_evidence", evidence}, {"log_evidence_gain", learned.log_evidence - initial.log_evidence}};
    std::string line = std::string("calibration ") + (evidence ? "raised" : "did NOT raise") +
                       " the log-evidence over the starting noise (" + config::formatDouble(initial.log_evidence) +
                       " -> " + config::formatDouble(learned.log_evidence) + ")";
    if (eL.steps_with_truth > 0)
    {
        j["rmse_xy"] = eL.rmse_xy < eI.rmse_xy;
        line += std::string("; the RMSE against the ground truth got ") + (eL.rmse_xy < eI.rmse_xy ? "smaller" : "larger") +
                " (" + config::formatDouble(eI.rmse_xy) + " -> " + config::formatDouble(eL.rmse_xy) + " m)";
    }
    (evidence ? log::info : log::warn)(line);
    j["message"] = line;
    for (size_t i = 2; i < runs.size(); ++i)
        if (runs[i].run.log_evidence > learned.log_evidence)
        {
            const std::string better = runs[i].key + " (" + runs[i].noise_short + ") explains the rawlog better than the learned noise (log-evidence " +
                                       config::formatDouble(runs[i].run.log_evidence) + " vs " +
                                       config::formatDouble(learned.log_evidence) + "): EM stopped short of the best noise";
            log::warn(better);
            j["better_than_learned"].push_back(runs[i].key);
        }
    return j;
}
}  // namespace

template <class Motion>
nlohmann::json Calibrate::runModel(const typename Motion::Noise& initial, io::OutputDir& out) const
{
    constexpr bool odometry = std::is_same_v<Motion, motion::OdometryModel>;
    const auto& cfg = in_.cfg;
    const auto& ds = in_.ds;
    const auto truth = in_.truthAtSteps();
    if (opt_.calibrated_rawlog && !odometry) throw InputError(in_.ini + ": --calibrated-rawlog needs [motion] model = odometry");
    log::info(std::to_string(ds.steps.size()) + " steps; batch EM, up to " + std::to_string(cfg.em.batch_iterations) +
              " iterations");
    auto rmseOf = [&](const std::vector<filter::StepStats>& stats) {
        RunTrace r;
        r.stats = stats;
        const auto e = errorFigures(r, truth);
        return e.steps_with_truth ? e.rmse_xy : -1.0;
    };
    const auto br = em::batchEm<Motion>([&](filter::ParticleFilter<Motion>& pf) { return stepThrough(in_, pf); },
                                        cfg.filter, initial, cfg.em, cfg.smoother, cfg.mstep, in_.seed, rmseOf);
    // The noises compared with one estimator: our filter with a bootstrap
    // proposal (as MRPT's sampler is), the same particles and seed, with the
    // starting and the learned noise; for the odometry model also MRPT's own
    // sampler with MRPT's default noise and (when every step has one) the
    // noise recorded in the rawlog's actions. (The defensive mixture proposal
    // adds variance to the log-evidence estimate, which biases it down.)
    ProjectConfig bootstrap = cfg;
    bootstrap.filter.proposal_mixture = 0.0;
    std::vector<NoiseRun> runs{
        {"initial", "starting noise", "the starting [motion] noise of the configuration",
         runFilter<Motion>(bootstrap, ds, in_.map, in_.seed, Mode::Static, initial)},
        {"learned", "learned noise", "the learned noise (batch EM, the iterate with the highest log-evidence)",
         runFilter<Motion>(bootstrap, ds, in_.map, in_.seed, Mode::Static, br.params)}};
    MrptHandOff handoff;
    if constexpr (odometry)
    {
        MrptOdometryModel::seed(in_.seed);
        runs.push_back({"mrpt_default", "MRPT's default noise", "MRPT's default odometry noise (TMotionModelOptions{}: mmGaussian), sampled by MRPT",
                        runFilter<MrptOdometryModel>(bootstrap, ds, in_.map, in_.seed, Mode::Static, MrptOdometryNoise::mrptDefault())});
        if (!ds.steps.empty() && std::all_of(ds.steps.begin() + 1, ds.steps.end(),
                                             [](const data::Step& s) { return s.odometry_action != nullptr; }))
            runs.push_back({"mrpt_recorded", "the rawlog's recorded noise", "the noise recorded in each CActionRobotMovement2D (what MRPT's pf-localization "
                                             "uses), sampled by MRPT",
                            runFilter<MrptOdometryModel>(bootstrap, ds, in_.map, in_.seed, Mode::Static,
                                                         MrptOdometryNoise::recordedInRawlog())});
        handoff = mrptHandOff(br.params, data::odometryControls(ds));
        if (opt_.calibrated_rawlog)
            handoff.fits["calibrated_rawlog_actions"] =
                writeCalibratedRawlog(in_.rawlog, handoff.gaussian, out.stage("calibrated.rawlog"));
    }
    // The filter as configured with the learned noise: steps.csv, trajectory.tum, rmse_*.
    const RunTrace learned = runFilter<Motion>(cfg, ds, in_.map, in_.seed, Mode::Static, br.params);
    const auto names = motion::namesInUse(initial, Motion::Noise::names());
    writeCalibrationFilesImpl<Motion>(br, names, handoff.sections, learned, truth, in_.rawlog, out);
    out.write("config.ini", cfg.effectiveIni(in_.seed));
    if (opt_.plots)
    {
        const std::string title = std::filesystem::path(in_.rawlog).filename().string() + " (learned noise)";
        plotRun(in_, learned, truth, title, out);
        nlohmann::json spec{{"kind", "em_trace"},
                            {"trace", out.stagedPath("em_trace.csv")},
                            {"best_iteration", br.best_iteration},
                            {"a_min", cfg.mstep.a_min},
                            {"title", std::filesystem::path(in_.rawlog).filename().string()}};
        runPlots(spec, {"em_trace.png"}, "", out);
    }
    nlohmann::json j = calibrationSummary<Motion>(in_, br, initial, learned, truth);
    j["noise"] = comparisonJson(runs, truth);
    j["noise_comparison_filter"] = "bootstrap proposal ([filter] proposal_mixture = 0), same particles and seed";
    j["helped"] = helpedJson(runs, truth);
    if (odometry) j["mrpt"] = handoff.fits;
    return j;
}

nlohmann::json Calibrate::run(io::OutputDir& out) const
{
    return withMotionModel(in_.cfg.motion, [&](const auto& noise) {
        using Motion = typename motion::ModelOf<std::decay_t<decltype(noise)>>::type;
        nlohmann::json j = runModel<Motion>(noise, out);
        out.write("summary.json", j.dump(2) + "\n");
        return j;
    });
}

}  // namespace amm::app
