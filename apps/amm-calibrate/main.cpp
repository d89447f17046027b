// amm-calibrate CONFIG.ini --rawlog FILE --out DIR [--ground-truth FILE] [--map FILE]
//               [--seed S] [--set SECTION.KEY=VALUE ...]
// Batch EM over a whole rawlog: learns the motion-noise parameters and writes
// them as an INI section to paste (learned_motion.ini), the EM trace
// (em_trace.csv), the filter run with the learned noise (steps.csv,
// trajectory.tum), summary.json and the effective config.ini.
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <nlohmann/json.hpp>

#include "amm/app/Cli.h"
#include "amm/app/Localize.h"
#include "amm/app/OdometryBaseline.h"
#include "amm/app/ProjectConfig.h"
#include "amm/app/RawlogRun.h"
#include "amm/em/EffectiveVariance.h"
#include "amm/config/IniReader.h"
#include "amm/io/OutputDir.h"
#include "amm/io/Rawlog.h"
#include "amm/motion/MrptNoise.h"
#include "amm/motion/OdometryModel.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-calibrate", [&] {
        using namespace amm;
        auto options = app::rawlogRunOptions();
        options.push_back({"calibrated-rawlog", false, false,
                           "odometry model: also write calibrated.rawlog, the input with every "
                           "CActionRobotMovement2D's noise recomputed with the fitted mmGaussian "
                           "(for MRPT's pf-localization / ro-localization)"});
        app::Cli cli(argc, argv, options, "amm-calibrate CONFIG.ini --rawlog FILE --out DIR [options]");
        if (cli.helpRequested())
        {
            std::cout << cli.usage();
            return 0;
        }
        const app::RawlogRun in = app::loadRawlogRun(cli);
        const auto& cfg = in.cfg;
        const auto& ds = in.ds;
        const auto& map = in.map;
        const auto& rawlog = in.rawlog;
        const auto& ini = in.ini;
        const uint64_t seed = in.seed;
        const auto truth = in.truthAtSteps();
        io::OutputDir out(cli.require("out"));

        std::cerr << "amm-calibrate: " << ds.steps.size() << " steps; batch EM, up to " << cfg.em.batch_iterations
                  << " iterations\n";

        // RMSE of a filter pass, for the trace (when truth is known).
        auto rmseOf = [&](const std::vector<filter::StepStats>& stats) {
            app::RunTrace r;
            r.stats = stats;
            const auto e = app::errorFigures(r, truth);
            return e.steps_with_truth ? e.rmse_xy : -1.0;
        };
        const em::BatchResult br =
            em::batchEm(ds, map, cfg.filter, cfg.motion, cfg.em, cfg.smoother, cfg.mstep, seed, rmseOf);

        // The filter with the learned noise and, as the baseline, with the
        // initial one — for the odometry model MRPT's default noise, sampled
        // by MRPT itself (and the noise recorded in the rawlog, when present).
        const bool odometry = cfg.motion.model == motion::MotionModel::Odometry;
        const app::RunTrace learned = app::runFilter(cfg, ds, map, seed, app::Mode::Static, br.params);
        const motion::MrptMotionOptions mrpt_default;
        const app::RunTrace baseline =
            odometry ? app::runFilter(cfg, ds, map, seed, app::Mode::Static, cfg.motion, nullptr,
                                      app::mrptPropagator(mrpt_default, seed))
                     : app::runFilter(cfg, ds, map, seed, app::Mode::Static, cfg.motion);
        std::optional<app::RunTrace> recorded;
        if (odometry && !ds.steps.empty() &&
            std::all_of(ds.steps.begin() + 1, ds.steps.end(), [](const data::Step& s) { return s.odometry_action != nullptr; }))
        {
            data::Dataset moving = ds;  // step 0 (observations before the first action) has no action
            if (!moving.steps.front().odometry_action)
                moving.steps.front().odometry_action = std::make_shared<mrpt::obs::CActionRobotMovement2D>();
            recorded = app::runFilter(cfg, moving, map, seed, app::Mode::Static, cfg.motion, nullptr,
                                      app::rawlogPropagator(seed));
        }
        const auto eL = app::errorFigures(learned, truth), eB = app::errorFigures(baseline, truth);

        std::string trace = "iteration,log_evidence,mstep_objective,rmse_xy";
        for (const auto& n : cfg.motion.namesInUse()) trace += "," + n;
        trace += "\n";
        for (size_t i = 0; i < br.trace.size(); ++i)
        {
            const auto& it = br.trace[i];
            trace += std::to_string(i) + "," + amm::config::formatDouble(it.log_evidence) + "," +
                     amm::config::formatDouble(it.mstep_objective) + "," + amm::config::formatDouble(it.rmse_xy);
            for (const auto& n : cfg.motion.namesInUse()) trace += "," + amm::config::formatDouble(it.params.get(n));
            trace += "\n";
        }
        amm::config::IniWriter pasted;
        br.params.toIni(pasted, "motion");
        motion::Control op = ds.steps.empty() ? motion::Control{} : ds.steps.front().u;
        std::string mrpt_sections;
        nlohmann::json mrpt_fit;
        if (odometry)
        {
            // The operating point of the odometry model: mean (d, |Δφ|) of the increments.
            const auto us = app::odometryControls(ds);
            op = {0, 0, 1};
            for (const auto& u : us)
                op.v += motion::OdometryModel::translation(u) / us.size(), op.w += motion::OdometryModel::rotation(u) / us.size();
            using Mrpt = mrpt::obs::CActionRobotMovement2D;
            const auto g = motion::fitMrpt(br.params, us, Mrpt::mmGaussian);
            const auto t = motion::fitMrpt(br.params, us, Mrpt::mmThrun);
            const auto d = motion::fitMrptDummyOdometry(br.params, us);
            amm::config::IniWriter dummy;
            dummy.set("DummyOdometryParams", "minStdXY", d.options.gaussianModel.minStdXY);
            dummy.set("DummyOdometryParams", "minStdPHI", d.options.gaussianModel.minStdPHI * 180.0 / M_PI);
            mrpt_sections =
                "\n# MRPT's parameterisations of the same noise (fits; errors are per-axis std).\n"
                "# pf-localization / ro-localization, observations-only rawlogs (minStdPHI in degrees,\n"
                "# a1..a4 at MRPT's defaults):\n" +
                motion::mrptFitIni(d, "x").substr(0, motion::mrptFitIni(d, "x").find('\n') + 1) + dummy.str() +
                "\n# CActionRobotMovement2D::TMotionModelOptions::gaussianModel (modelSelection = mmGaussian;\n"
                "# radians), for computeFromOdometry():\n" +
                motion::mrptFitIni(g, "mrpt_mmGaussian") +
                "\n# CActionRobotMovement2D::TMotionModelOptions::thrunModel (modelSelection = mmThrun; radians):\n" +
                motion::mrptFitIni(t, "mrpt_mmThrun");
            auto fitJson = [](const motion::MrptFit& f) {
                const auto& gm = f.options.gaussianModel;
                const auto& th = f.options.thrunModel;
                nlohmann::json j = f.options.modelSelection == Mrpt::mmGaussian
                                       ? nlohmann::json{{"a1", gm.a1}, {"a2", gm.a2}, {"a3", gm.a3}, {"a4", gm.a4},
                                                        {"minStdXY", gm.minStdXY}, {"minStdPHI", gm.minStdPHI}}
                                       : nlohmann::json{{"alfa1_rot_rot", th.alfa1_rot_rot},
                                                        {"alfa2_rot_trans", th.alfa2_rot_trans},
                                                        {"alfa3_trans_trans", th.alfa3_trans_trans},
                                                        {"alfa4_trans_rot", th.alfa4_trans_rot},
                                                        {"additional_std_XY", th.additional_std_XY},
                                                        {"additional_std_phi", th.additional_std_phi}};
                j["rms_rel_error"] = f.rms_rel_error;
                j["max_rel_error"] = f.max_rel_error;
                return j;
            };
            mrpt_fit = {{"mmGaussian", fitJson(g)}, {"mmThrun", fitJson(t)}, {"DummyOdometryParams", fitJson(d)}};
            if (cli.has("calibrated-rawlog"))
            {
                // MRPT's localisers sample each action's stored noise: store the learned one.
                size_t recomputed = 0;
                io::RawlogWriter w(out.stage("calibrated.rawlog"));
                for (const auto& o : io::readRawlog(rawlog))
                {
                    if (auto ac = std::dynamic_pointer_cast<mrpt::obs::CActionCollection>(o))
                        for (auto& a : *ac)
                            if (auto* m = dynamic_cast<mrpt::obs::CActionRobotMovement2D*>(a.get()))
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
                mrpt_fit["calibrated_rawlog_actions"] = recomputed;
            }
        }
        else if (cli.has("calibrated-rawlog"))
            throw InputError(ini + ": --calibrated-rawlog needs [motion] model = odometry");
        out.write("learned_motion.ini",
                  "# Motion noise learned by amm-calibrate from " + rawlog + " (batch EM, " +
                      std::to_string(br.trace.size()) + " iterations" + (br.converged ? ", converged" : "") +
                      ").\n# Paste this section into your configuration.\n" + pasted.str() + mrpt_sections);
        out.write("em_trace.csv", trace);
        out.write("mstep_report.txt", br.last_mstep.summary() + "\n");
        out.write("steps.csv", app::formatStepsCsv(learned, truth));
        out.write("trajectory.tum", app::formatTrajectory(learned));
        out.write("config.ini", cfg.effectiveIni(seed));

        nlohmann::json j;
        j["app"] = "amm-calibrate";
        j["config"] = ini;
        j["rawlog"] = rawlog;
        j["seed"] = seed;
        j["steps"] = ds.steps.size();
        j["particles"] = cfg.filter.particles;
        j["iterations"] = br.trace.size();
        j["converged"] = br.converged;
        nlohmann::json params = nlohmann::json::object(), initial = nlohmann::json::object();
        for (const auto& n : cfg.motion.namesInUse())
        {
            params[n] = br.params.get(n);
            initial[n] = cfg.motion.get(n);
        }
        j["params"] = params;
        j["params_initial"] = initial;
        nlohmann::json ev;
        if (odometry)
            for (auto c : {motion::Channel::V, motion::Channel::W, motion::Channel::G})
            {
                // Also the mean over the moving steps (d > 0 or Δφ ≠ 0) of each
                // step's variance: the noise per step of this robot on this log.
                double sum = 0, sum0 = 0;
                size_t n = 0;
                for (const auto& u : app::odometryControls(ds))
                {
                    const double d = motion::OdometryModel::translation(u), r = motion::OdometryModel::rotation(u);
                    if (d == 0 && r == 0) continue;
                    sum += br.params.variance(c, d, r), sum0 += cfg.motion.variance(c, d, r), ++n;
                }
                ev[motion::channelName(cfg.motion.model, c)] = {
                    {"d", op.v}, {"dphi", op.w}, {"learned", br.params.variance(c, op.v, op.w)},
                    {"initial", cfg.motion.variance(c, op.v, op.w)},
                    {"moving_steps", n},
                    {"learned_mean_over_moving_steps", n ? sum / n : 0.0},
                    {"initial_mean_over_moving_steps", n ? sum0 / n : 0.0}};
            }
        else
            for (auto c : {motion::Channel::V, motion::Channel::W})
                ev[motion::channelName(c)] = {{"v", op.v}, {"w", op.w}, {"learned", em::EffectiveVariance::of(br.params, c, op.v, op.w)}};
        j["effective_variance"] = ev;
        j["model"] = motion::motionModelName(cfg.motion.model);
        if (odometry) j["mrpt"] = mrpt_fit;
        auto num = [](bool ok, double x) { return ok ? nlohmann::json(x) : nlohmann::json(nullptr); };
        j["rmse_xy"] = num(eL.steps_with_truth > 0, eL.rmse_xy);
        j["rmse_yaw"] = num(eL.steps_with_truth > 0, eL.rmse_yaw);
        j["baseline"] = {{"params", odometry ? "MRPT's default odometry noise (TMotionModelOptions{}: mmGaussian, "
                                               "sampled by CActionRobotMovement2D)"
                                             : "initial [motion] section"},
                         {"rmse_xy", num(eB.steps_with_truth > 0, eB.rmse_xy)},
                         {"rmse_yaw", num(eB.steps_with_truth > 0, eB.rmse_yaw)}};
        if (recorded)
        {
            const auto eR = app::errorFigures(*recorded, truth);
            j["baseline_rawlog"] = {{"params", "the noise recorded in each CActionRobotMovement2D of the rawlog "
                                               "(what MRPT's pf-localization uses)"},
                                    {"rmse_xy", num(eR.steps_with_truth > 0, eR.rmse_xy)},
                                    {"rmse_yaw", num(eR.steps_with_truth > 0, eR.rmse_yaw)}};
        }
        j["steps_with_truth"] = eL.steps_with_truth;
        j["log_evidence"] = {{"learned", learned.log_evidence}, {"baseline", baseline.log_evidence}};
        j["wall_seconds"] = learned.wall_seconds;
        j["versions"] = app::versionsJson();
        out.write("summary.json", j.dump(2) + "\n");
        out.commit();
        std::cerr << "amm-calibrate: " << br.trace.size() << " iterations; learned:";
        for (const auto& n : cfg.motion.namesInUse()) std::cerr << " " << n << "=" << br.params.get(n);
        std::cerr << "\n";
        return 0;
    });
}
