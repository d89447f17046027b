// amm-calibrate CONFIG.ini --rawlog FILE --out DIR [--ground-truth FILE] [--map FILE]
//               [--seed S] [--set SECTION.KEY=VALUE ...]
// Batch EM over a whole rawlog: learns the motion-noise parameters and writes
// them as an INI section to paste (learned_motion.ini), the EM trace
// (em_trace.csv), the filter run with the learned noise (steps.csv,
// trajectory.tum), summary.json and the effective config.ini.
#include <iostream>
#include <nlohmann/json.hpp>

#include "amm/app/Cli.h"
#include "amm/app/Localize.h"
#include "amm/app/ProjectConfig.h"
#include "amm/app/RawlogRun.h"
#include "amm/em/EffectiveVariance.h"
#include "amm/io/IniReader.h"
#include "amm/io/OutputDir.h"

int main(int argc, char** argv)
{
    return amm::app::runApp("amm-calibrate", [&] {
        using namespace amm;
        app::Cli cli(argc, argv, app::rawlogRunOptions(), "amm-calibrate CONFIG.ini --rawlog FILE --out DIR [options]");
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

        // The filter with the learned noise and, as the baseline, with the initial one.
        const app::RunTrace learned = app::runFilter(cfg, ds, map, seed, app::Mode::Static, br.params);
        const app::RunTrace baseline = app::runFilter(cfg, ds, map, seed, app::Mode::Static, cfg.motion);
        const auto eL = app::errorFigures(learned, truth), eB = app::errorFigures(baseline, truth);

        std::string trace = "iteration,log_evidence,mstep_objective,rmse_xy";
        for (const auto& n : cfg.motion.namesInUse()) trace += "," + n;
        trace += "\n";
        for (size_t i = 0; i < br.trace.size(); ++i)
        {
            const auto& it = br.trace[i];
            trace += std::to_string(i) + "," + io::formatDouble(it.log_evidence) + "," +
                     io::formatDouble(it.mstep_objective) + "," + io::formatDouble(it.rmse_xy);
            for (const auto& n : cfg.motion.namesInUse()) trace += "," + io::formatDouble(it.params.get(n));
            trace += "\n";
        }
        io::IniWriter pasted;
        br.params.toIni(pasted, "motion");
        const motion::Control op = ds.steps.empty() ? motion::Control{} : ds.steps.front().u;
        out.write("learned_motion.ini",
                  "# Motion noise learned by amm-calibrate from " + rawlog + " (batch EM, " +
                      std::to_string(br.trace.size()) + " iterations" + (br.converged ? ", converged" : "") +
                      ").\n# Paste this section into your configuration.\n" + pasted.str());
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
        for (auto c : {motion::Channel::V, motion::Channel::W})
            ev[motion::channelName(c)] = {{"v", op.v}, {"w", op.w}, {"learned", em::EffectiveVariance::of(br.params, c, op.v, op.w)}};
        j["effective_variance"] = ev;
        auto num = [](bool ok, double x) { return ok ? nlohmann::json(x) : nlohmann::json(nullptr); };
        j["rmse_xy"] = num(eL.steps_with_truth > 0, eL.rmse_xy);
        j["rmse_yaw"] = num(eL.steps_with_truth > 0, eL.rmse_yaw);
        j["baseline"] = {{"params", "initial [motion] section"},
                         {"rmse_xy", num(eB.steps_with_truth > 0, eB.rmse_xy)},
                         {"rmse_yaw", num(eB.steps_with_truth > 0, eB.rmse_yaw)}};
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
